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
