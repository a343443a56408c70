"""Refactors leave behaviour alone: the oracle's and the memory's decisions and clocks on the first
val episode of every task match the fixture recorded by ``python -m tests.decisions``."""

import json

import pytest

from .decisions import FIXTURE, decisions

EXPECTED = json.loads(FIXTURE.read_text()) if FIXTURE.exists() else {}


@pytest.mark.slow
@pytest.mark.parametrize("key", sorted(EXPECTED))
def test_refactors_leave_the_decisions_unchanged(key):
    task, agent = key.split("/")
    assert decisions(task, agent) == EXPECTED[key]


def test_the_fixture_covers_every_task_and_both_agents():
    from simplearm_gym.envs.registration import TASK_TABLE

    assert set(EXPECTED) == {f"{t.name}/{a}" for t in TASK_TABLE for a in ("oracle", "memory")}
    assert all(EXPECTED[k]["status"] == "success" for k in EXPECTED if k.endswith("/oracle"))
