import os

import gymnasium as gym
import pytest

import simplearm_gym  # noqa: F401

os.environ.setdefault("MPLBACKEND", "Agg")
TASKS = tuple(simplearm_gym.IMPLEMENTED_TASKS)
_CACHE = {}


def make_env(task, **kwargs):
    """A cached environment per (task, options): building a scene and its planner takes seconds."""
    key = (task, tuple(sorted(kwargs.items(), key=lambda kv: kv[0])))
    if key not in _CACHE:
        _CACHE[key] = gym.make(f"SimpleARM/{task}-v0", **kwargs)
    return _CACHE[key]


@pytest.fixture
def env_factory():
    return make_env


def run_episode(env, **reset_kwargs):
    obs, info = env.reset(**reset_kwargs)
    infos = [info]
    proposals = [obs["subgoal"]]
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(obs["subgoal"])
        infos.append(info)
        proposals.append(obs["subgoal"])
        done = term or trunc
    return infos, proposals
