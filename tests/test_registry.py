"""The one table of tasks (no simulator): names, suites and seed order come from it, append-only."""

import pytest

from simplearm_gym.envs import registration as reg
from simplearm_gym.envs.splits import SEED_ORDER, split_base

#: the seed order of the first sixteen tasks: fixed forever (every published episode depends on it)
FIRST_SIXTEEN = (
    "PickXtimes",
    "StopCube",
    "SwingXtimes",
    "BinFill",
    "VideoUnmaskSwap",
    "VideoUnmask",
    "ButtonUnmaskSwap",
    "ButtonUnmask",
    "VideoRepick",
    "VideoPlaceButton",
    "VideoPlaceOrder",
    "PickHighlight",
    "InsertPeg",
    "MoveCube",
    "PatternLock",
    "RouteStick",
)


def test_the_seed_order_is_append_only():
    assert SEED_ORDER[:16] == FIRST_SIXTEEN
    assert sorted(t.seed_index for t in reg.TASK_TABLE) == list(range(1, len(reg.TASK_TABLE) + 1))
    assert split_base("PickXtimes", "val") == 1010000 and split_base("RouteStick", "test") == 660000


def test_names_suites_and_modules_all_come_from_the_table():
    names = [t.name for t in reg.TASK_TABLE]
    assert len(set(names)) == len(names)
    assert set(reg.TASK_MODULES) == set(names) == set(SEED_ORDER)
    benchmark = [t.name for t in reg.TASK_TABLE if t.benchmark]
    assert sorted(t for s in reg.SUITES.values() for t in s) == sorted(benchmark) and len(benchmark) == 16
    assert reg.EXTRA_TASKS == tuple(n for n in names if n not in benchmark)
    assert set(t.suite for t in reg.TASK_TABLE) <= set(reg.SUITE_ORDER)
    assert all(reg.suite_of(t.name) == (t.suite if t.benchmark else "extra") for t in reg.TASK_TABLE)


def test_expand_tasks_takes_suites_and_all_and_names_what_it_accepts():
    assert reg.expand_tasks(["Counting", "BinFill"]) == list(reg.SUITES["Counting"])
    assert len(reg.expand_tasks(["all"])) == 16  # the benchmark's tasks; ours beyond them are "extra"
    assert reg.expand_tasks(["extra"]) == list(reg.EXTRA_TASKS) and "PickTally" in reg.EXTRA_TASKS
    assert reg.expand_tasks(["PickTally", "Counting"]) == ["PickTally", *reg.SUITES["Counting"]]
    with pytest.raises(ValueError, match="accepted: 'all', 'extra', Counting"):
        reg.expand_tasks(["Nope"])
