"""The rewording benchmark's data and filler (no simulator): every entry fills with its task's slots,
and every canonical instruction it is compared with compiles to a full specification."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import rewording_accuracy as ra  # noqa: E402

from simplearm_gym.memory.spec import compile_instruction  # noqa: E402


def test_every_rewording_fills_and_both_halves_cover_every_task():
    entries = ra.load()
    fmt = ra.SlotFormatter()
    for e in entries:
        filled = [fmt.format(e["template"], **v) for v in ra.VALUE_SETS if ra._applies(e["applies"], v)]
        assert filled and all("{" not in f and "}" not in f for f in filled), e["id"]
    for task in ra.CANONICAL:
        halves = [e["half"] for e in entries if e["task"] == task]
        assert halves.count("dev") >= 10 and halves.count("test") >= 10, task


def test_the_canonical_instructions_are_understood():
    fmt = ra.SlotFormatter()
    for task, conds in ra.CANONICAL.items():
        for cond, template in conds.items():
            for values in ra.VALUE_SETS:
                if cond and not ra._applies({cond[0]: cond[1]}, values):
                    continue
                assert compile_instruction(fmt.format(template, **values)).understood, (task, cond)


def test_slots_render_as_the_readme_says():
    fmt = ra.SlotFormatter()
    assert fmt.format("{n:times} {n:word} {n:times_digit}", n=2) == "twice two 2 times"
    assert fmt.format("{k:ordinal} {k:ordinal_digit} {k:digit}", k=3) == "third 3rd 3"
    cubes = (("red", 2), ("blue", 1))
    assert fmt.format("{cubes:words}", cubes=cubes) == "two red cubes and one blue cube"
    assert fmt.format("{cubes:digits_short}", cubes=cubes) == "2 red and 1 blue"
    assert fmt.format("{cubes:words_list}", cubes=cubes) == "two red cubes, one blue cube"
    with pytest.raises(ValueError, match="not known"):
        fmt.format("{n:roman}", n=2)


def _filled(task):
    """(condition, canonical text, alternate texts) for every value set of the task."""
    fmt = ra.SlotFormatter()
    for values in ra.VALUE_SETS:
        for cond, template in ra.CANONICAL[task].items():
            if cond and not ra._applies({cond[0]: cond[1]}, values):
                continue
            alternates = ra.ALTERNATES.get(task, {}).get(cond, ())
            yield cond, fmt.format(template, **values), [fmt.format(t, **values) for t in alternates]


@pytest.mark.parametrize("task", sorted(ra.CANONICAL))
def test_every_phrasing_of_a_task_compiles_to_the_same_specification(task):
    """The tasks' (RoboMME's) other phrasings of one instruction mean the same, so compile the same."""
    for cond, canonical, alternates in _filled(task):
        first = compile_instruction(canonical)
        assert first.understood, (task, canonical)
        for text in alternates:
            assert compile_instruction(text) == first, (task, text)


def test_the_development_halves_stay_understood():
    """A guard on the development material (never the test half): every development rewording."""
    from pathlib import Path as P

    entries = [e for e in ra.load() if e["half"] == "dev"]
    extra = P(ra.HERE) / "rewordings" / "rewordings_dev2.jsonl"
    entries += [dict(e, half="dev") for e in ra.load(extra)]
    acc = ra.accuracy(entries, compile_instruction)
    right, total = (sum(v[i] for v in acc.values()) for i in (0, 1))
    assert right / total >= 0.98, {k: v for k, v in acc.items() if v[0] < v[1]}


def _robomme_task_goal():
    """RoboMME's own phrasing generator (robomme_env/utils/task_goal.py), loaded by path: it imports
    nothing, so no simulator is needed; None when RoboMME is not installed."""
    import importlib.util

    found = importlib.util.find_spec("robomme")
    if found is None or not found.submodule_search_locations:
        return None
    path = Path(list(found.submodule_search_locations)[0]) / "robomme_env" / "utils" / "task_goal.py"
    if not path.exists():
        return None
    spec = importlib.util.spec_from_file_location("robomme_task_goal", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _robomme_goals(module, task, **values):
    class Stub:
        pass

    env = Stub()
    env.env, env.env.unwrapped = Stub(), Stub()
    for k, v in values.items():
        setattr(env.env.unwrapped, k, v)
        setattr(env, k, v)
    env.difficulty = "d"
    env.env.unwrapped.configs = {"d": {"pick": values.get("pick", 1)}}
    return module.get_language_goal(env, task)


def _robomme_phrasing_groups():
    """RoboMME's phrasings of each task, one list per set of slot values."""
    module = _robomme_task_goal()
    if module is None:
        pytest.skip("RoboMME is not installed here (scripts/setup_robomme.sh installs it in .venv-robomme)")
    groups = []
    for c, other in (("red", "blue"), ("green", "red"), ("blue", "green")):
        for n in (1, 2, 3, 5):
            groups += [
                _robomme_goals(module, "PickXtimes", num_repeats=n, target_color_name=c),
                _robomme_goals(module, "SwingXtimes", num_repeats=n, target_color_name=c),
                _robomme_goals(module, "VideoRepick", num_repeats=n),
                _robomme_goals(module, "StopCube", stop_time=n),
                _robomme_goals(module, "VideoPlaceOrder", target_color_name=c, which_in_subset=n),
            ]
        groups += [
            _robomme_goals(module, "VideoPlaceButton", target_color_name=c, target_target_language=w)
            for w in ("before", "after")
        ]
        for p in (1, 2):
            groups += [
                _robomme_goals(module, t, color_names=[c, other, "green"], pick=p)
                for t in ("VideoUnmask", "ButtonUnmask")
            ]
            groups += [
                _robomme_goals(module, t, color_names=[c, other, "green"], pick_times=p)
                for t in ("VideoUnmaskSwap", "ButtonUnmaskSwap")
            ]
    for r, g, b in ((1, 0, 0), (2, 1, 0), (0, 3, 2), (1, 1, 1)):
        groups.append(
            _robomme_goals(
                module, "BinFill", red_cubes_target_number=r, green_cubes_target_number=g, blue_cubes_target_number=b
            )
        )
    groups += [
        _robomme_goals(module, t) for t in ("PickHighlight", "InsertPeg", "MoveCube", "PatternLock", "RouteStick")
    ]
    return groups


def test_every_robomme_phrasing_compiles_to_the_same_specification_as_the_first():
    for phrasings in _robomme_phrasing_groups():
        first = compile_instruction(phrasings[0])
        assert first.understood, phrasings[0]
        for text in phrasings[1:]:
            assert compile_instruction(text) == first, (phrasings[0], text)


def test_both_readers_compile_every_robomme_phrasing_alike():
    from simplearm_gym.memory import syntax
    from simplearm_gym.memory.language import lexical_reading

    if syntax.pipeline() is None:
        pytest.skip("spaCy's English pipeline is not installed: only the lexical reader runs here")
    texts = sorted({t for phrasings in _robomme_phrasing_groups() for t in phrasings})
    parsed = [compile_instruction(t) for t in texts]
    with lexical_reading():
        lexical = [compile_instruction(t) for t in texts]
    assert [t for t, a, b in zip(texts, parsed, lexical) if a != b] == []
