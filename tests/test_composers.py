"""Composers: the memoryless one keeps no record of the past; the oracle solves the tasks."""

import ast
import textwrap
import inspect

import numpy as np
import pytest

from simplearm_gym.control.composers import CurrentViewComposer
from simplearm_gym.envs.registration import task_class

from .conftest import run_episode, tiered


@pytest.mark.parametrize("task", tiered())
def test_fresh_current_view_composer_mid_episode_proposes_the_same(env_factory, task):
    env = env_factory(task, composer="current_view", composer_seed=5)
    base = env.unwrapped
    obs, info = env.reset(seed=77)
    checked = 0
    for _ in range(6):
        fresh = CurrentViewComposer(seed=5)  # created now, knowing nothing of the episode so far
        assert fresh.propose(obs, base, base._last_frame).text() == obs["subgoal"]
        checked += 1
        obs, _, term, trunc, info = env.step(obs["subgoal"])
        if term or trunc:
            break
    assert checked >= 1


@pytest.mark.parametrize("task", tiered())
def test_current_view_proposal_is_a_function_of_instruction_view_and_draw(env_factory, task):
    """``propose_from_view`` is a static function: it receives no environment, and the same
    (instruction, view, seed) always gives the same subgoal."""
    cls = task_class(task)
    assert isinstance(inspect.getattr_static(cls, "propose_from_view"), staticmethod)
    src = textwrap.dedent(inspect.getsource(cls.propose_from_view))
    names = {n.id for n in ast.walk(ast.parse(src.strip())) if isinstance(n, ast.Name)}
    assert not names & {"self", "env", "task"}
    env = env_factory(task, composer="current_view")
    obs, _ = env.reset(seed=9)
    view = env.unwrapped.current_view()
    a = cls.propose_from_view(obs["instruction"], view, np.random.default_rng(3))
    b = cls.propose_from_view(obs["instruction"], view, np.random.default_rng(3))
    assert a == b


def test_current_view_hides_identity(env_factory):
    env = env_factory("ButtonUnmaskSwap", composer="current_view")
    env.reset(seed=13)
    view = env.unwrapped.current_view()
    fields = set(vars(view.objects[0]))
    assert fields == {"kind", "pixel", "color", "area"}  # no names, no ids
    assert [o.pixel for o in view.of_kind("container")] == sorted(o.pixel for o in view.of_kind("container"))


@pytest.mark.parametrize("task", tiered())
def test_oracle_solves_the_first_val_episodes(env_factory, task):
    env = env_factory(task, composer="oracle", split="val", frame_interval=0)  # it reads no frames between decisions
    for k in (0, 3):  # an easy and a hard episode
        infos, _ = run_episode(env, options={"episode": k})
        assert infos[-1]["status"] == "success", infos[-1]["oracle"]


def test_user_composer_callable(env_factory):
    calls = []

    def composer(obs):
        calls.append(obs["instruction"])
        return "remain static"

    env = env_factory("SwingXtimes", composer=composer)
    obs, _ = env.reset(seed=1)
    assert obs["subgoal"] == "remain static" and obs["subgoal_verb"] == 1
    obs, *_ = env.step(obs["subgoal"])
    assert len(calls) == 2


@pytest.mark.slow
def test_memoryless_is_worse_than_oracle_on_buttonunmaskswap(env_factory):
    env = env_factory("ButtonUnmaskSwap", composer="current_view", split="val", frame_interval=0)
    statuses = [run_episode(env, options={"episode": k})[0][-1]["status"] for k in range(4)]
    assert statuses.count("success") < 4


@pytest.mark.slow
@pytest.mark.parametrize("task", ["ButtonUnmaskSwap"])
def test_decision_frames_only_change_nothing_for_the_builtin_composers(env_factory, task):
    """Sweeps render only decision frames for the oracle and the memoryless composer; the episode
    (proposals, steps, outcome) must be the one played with every frame recorded."""
    for composer in ("current_view", "oracle"):
        runs = []
        for every in (None, 0):
            infos, proposals = run_episode(
                env_factory(task, composer=composer, split="val", frame_interval=every), options={"episode": 1}
            )
            runs.append((proposals, [i["elapsed_steps"] for i in infos], infos[-1]["status"]))
        assert runs[0] == runs[1]
