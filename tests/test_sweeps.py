"""Slow tier: the oracle over 30 val episodes per task (``pytest -m slow``)."""

import pytest

from .conftest import TASKS, run_episode


@pytest.mark.slow
@pytest.mark.parametrize("executor", ["fast", "motion_planning"])
@pytest.mark.parametrize("task", TASKS)
def test_oracle_success_over_30_val_episodes(env_factory, task, executor):
    env = env_factory(task, composer="oracle", executor=executor, split="val")
    statuses = [run_episode(env, options={"episode": k})[0][-1]["status"] for k in range(30)]
    assert statuses.count("success") >= 29, statuses
