"""The motion-planning executor (mplib, physics at every step) on one episode of each task."""

import pytest

from .conftest import TASKS, run_episode


#: one task in the default tier (the stick robot's episode is the shortest with physics at every step);
#: the gripper tasks, containers and the timed press among them, with ``-m slow``
DEFAULT_TIER = ("PatternLock",)


@pytest.mark.motion_planning
@pytest.mark.parametrize("task", [t if t in DEFAULT_TIER else pytest.param(t, marks=pytest.mark.slow) for t in TASKS])
def test_oracle_with_motion_planning_succeeds(env_factory, task):
    env = env_factory(task, composer="oracle", executor="motion_planning", split="val")
    infos, _ = run_episode(env, options={"episode": 0})
    assert infos[-1]["status"] == "success", infos[-1]["oracle"]
    # real physics: the frames come every second control step
    steps = [f["elapsed_steps"] for i in infos for f in i["frames"]]
    assert len(steps) > 20
