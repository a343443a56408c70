"""The language-model compiler's vote, with scripted readings (no model is loaded)."""

import itertools
import json

from simplearm_gym.memory.llm import LanguageModelCompiler, parse_reading, vote
from simplearm_gym.memory.spec import EMPTY_SPEC

UNMASK = json.dumps(
    {
        "relations": [{"relation": "hidden_under", "colors": ["red"], "source": "live", "track_motion": True}],
        "counters": [{"event": "button_press", "target": 2}],
        "readers": [{"field": "object", "record": "relation"}],
    }
)
OTHER = json.dumps({"counters": [{"event": "swing", "target": 3}], "readers": [{"field": "stop", "record": "counter"}]})


def scripted(*answers):
    it = itertools.cycle(answers)
    return lambda prompt: next(it)


def test_two_agreeing_readings_are_adopted():
    spec = LanguageModelCompiler(scripted(UNMASK, OTHER, "Sure! " + UNMASK))("first press both buttons ...")
    assert spec.relations[0].colors == ("red",) and spec.counters[0].target == 2


def test_three_different_readings_give_the_empty_spec():
    third = json.dumps(
        {"procedures": [{"kind": "grid_route"}], "readers": [{"field": "waypoint", "record": "procedure"}]}
    )
    assert LanguageModelCompiler(scripted(UNMASK, OTHER, third))("anything") == EMPTY_SPEC


def test_invalid_readings_and_failing_generators_count_as_missing():
    assert parse_reading("no json here") is None
    assert parse_reading('{"relations": [{"colors": ["red"]}]}') is None  # no relation name
    assert LanguageModelCompiler(scripted("garbage", UNMASK, "{"))("x") == EMPTY_SPEC

    def boom(prompt):
        raise RuntimeError("model crashed")

    assert LanguageModelCompiler(boom)("x") == EMPTY_SPEC
    assert vote([None, None, None]) == EMPTY_SPEC


def test_the_prompt_carries_the_instruction():
    seen = []
    LanguageModelCompiler(lambda p: seen.append(p) or UNMASK)("pick up the container hiding the blue cube")
    assert len(seen) == 3 and all("hiding the blue cube" in p for p in seen)
