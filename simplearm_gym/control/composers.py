"""Composers: who proposes the next grounded subgoal.

* :class:`CurrentViewComposer` (memoryless): a function of the instruction, the current view and a
  seeded draw.  It keeps no record of the past; where the right value depends on history it guesses
  among what is visible now.  Its random draw is seeded by ``(composer seed, time stamp, current
  front image)``, so a composer created fresh at any moment proposes exactly what a long-lived one
  does.
* :class:`OracleComposer`: the task's privileged current subgoal (the ceiling).
* :class:`CallableComposer`: a user's ``obs -> Subgoal | str``.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..subgoal import Subgoal, parse_subgoal

COMPOSERS = ("current_view", "oracle")


class Composer:
    def reset(self, seed: int | None = None) -> None:
        self.seed = 0 if seed is None else int(seed)

    def propose(self, obs: dict, env, frame: dict) -> Subgoal:  # pragma: no cover - interface
        raise NotImplementedError


class CurrentViewComposer(Composer):
    """Memoryless: what a well-trained composer proposes from the present moment alone."""

    name = "current_view"

    def __init__(self, seed: int | None = None):
        self.reset(seed)

    def propose(self, obs: dict, env, frame: dict) -> Subgoal:
        view = env.current_view(frame)
        rng = np.random.default_rng(env.view_seed(self.seed, frame))
        return env.task_cls.propose_from_view(obs["instruction"], view, rng)


class OracleComposer(Composer):
    """The privileged current subgoal of the task's oracle sequence."""

    name = "oracle"

    def __init__(self):
        self.reset()

    def propose(self, obs: dict, env, frame: dict) -> Subgoal:
        return env.task.oracle_subgoal(frame)


class CallableComposer(Composer):
    """Wraps a user's function ``obs -> Subgoal | str``."""

    name = "callable"

    def __init__(self, fn: Callable):
        self.fn = fn
        self.reset()

    def propose(self, obs: dict, env, frame: dict) -> Subgoal:
        out = self.fn(obs)
        if isinstance(out, Subgoal):
            return out
        if isinstance(out, str):
            return parse_subgoal(out)
        raise ValueError(f"composer returned {type(out).__name__}; accepted: a Subgoal or its text")


def make_composer(spec) -> Composer | None:
    if spec is None:
        return None
    if isinstance(spec, Composer):
        return spec
    if spec == "current_view":
        return CurrentViewComposer()
    if spec == "oracle":
        return OracleComposer()
    if callable(spec):
        return CallableComposer(spec)
    raise ValueError(f"composer={spec!r} is not known; accepted: 'current_view', 'oracle', None, or a callable")
