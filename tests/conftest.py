import os

import gymnasium as gym
import pytest

import simplearm_gym  # noqa: F401

os.environ.setdefault("MPLBACKEND", "Agg")
TASKS = tuple(simplearm_gym.IMPLEMENTED_TASKS)
#: tasks whose per-task contract tests (check_env, same-seed frames, composer purity, the oracle's
#: first episodes) run in the default tier: one per suite, each with a different kind of state
#: (counter, binding through swaps, marks, route).  The other twelve, each reset of which renders a
#: demonstration or a long scene on two cores, run with ``-m slow``.  Every task
#: keeps a memory test in the default tier or the slow one (test_memory.py).
DEFAULT_TIER_TASKS = ("SwingXtimes", "ButtonUnmaskSwap", "PickHighlight", "PatternLock")


def tiered(tasks=TASKS):
    """Pytest params of the tasks: those outside DEFAULT_TIER_TASKS marked slow."""
    return [t if t in DEFAULT_TIER_TASKS else pytest.param(t, marks=pytest.mark.slow) for t in tasks]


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


#: test modules that need no simulator (``make test-fast`` runs them alone); every test elsewhere,
#: and any test marked ``sim`` here, is marked ``sim``
SIMULATOR_FREE = {
    "test_language",
    "test_registry",
    "test_layers",
    "test_spec",
    "test_rewordings",
    "test_subgoal",
    "test_llm_compiler",
    "test_eval_accuracy",
    "test_robomme_live",
    "test_robomme_replay",
    "test_robomme_adapter",
    "test_episodes",
    "test_module_registry",
    "test_manifest",
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.module.__name__.rsplit(".", 1)[-1] not in SIMULATOR_FREE:
            item.add_marker(pytest.mark.sim)
