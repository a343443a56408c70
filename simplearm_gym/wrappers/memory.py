"""MemoryWrapper: the SimpleARM memory layer as a drop-in Gymnasium wrapper."""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Callable

import gymnasium as gym
import numpy as np

from ..memory.agent import VECTOR_SIZE, SimpleARMMemory, memory_vector
from ..memory.episode import save_episode
from ..memory.spec import compile_instruction
from ..memory.syntax import reader_name
from ..subgoal import VERB_IDS, Subgoal, coerce_subgoal, parse_subgoal
from .robomme import ForeignEnv, make_adapter

#: Observation keys copied into the frame the memory reads when an environment gives no ``info["frames"]``.
FRAME_KEYS = (
    "front_rgb",
    "front_depth",
    "wrist_rgb",
    "wrist_depth",
    "ee_pose",
    "joint_pos",
    "gripper",
    "wrist_extrinsic",
)


class InstructionNotUnderstood(ValueError):
    """The instruction compiled to no specification, or one with a slot left unfilled."""


class MemoryWrapper(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Rewrite the proposed subgoal in ``obs["subgoal"]`` when it depends on history.

    The wrapped environment emits the SimpleARM observation format (or RoboMME's, with
    ``adapter="robomme"``, in which case the observations returned are converted to ours and the
    proposal comes from ``composer``).  At every observation the memory sees the frames recorded since the last
    step (``info["frames"]``) and the subgoal that was executed, maintains its typed state, and, when
    structured access finds a field of the proposal that history determines, rewrites
    ``obs["subgoal"]`` and its structured fields in place.  On an adapted environment a subgoal given
    to :meth:`step` is turned into the environment's own command (RoboMME: the offered multi-choice
    command that matches it), and the environment's commands are read back as the subgoals they
    execute.  An environment that gives no ``info["frames"]`` is read one observation per step, with
    a warning.  ``info["memory"]`` keeps the proposal and
    what the memory did.  A policy that executes ``obs["subgoal"]`` is unchanged.

    Args:
        env: the environment to wrap.
        disable: mechanisms to switch off for ablations (see ``MECHANISMS``).
        access: ``"structured"`` (read memory only for fields history determines) or ``"always"``.
        compiler: instruction -> state specification (default: the grammar).
        adapter: ``None`` (SimpleARM observations), ``"robomme"``, or an object with
            ``convert(obs, info, reset=...)`` returning SimpleARM ``(obs, info)``.
        composer: a callable ``obs -> Subgoal | str`` for environments with no built-in composer.
        memory_vector: add ``obs["memory"]``, a fixed-size summary of the state for RL agents; an int
            keeps its first that many slots (the layout is append-only: ``memory_vector=24`` is the
            vector the published RL results were trained on, and loads a policy saved with it).
        record_episode: keep what the memory saw, for :meth:`save_episode` and offline replay.
        strict: raise :class:`InstructionNotUnderstood` at ``reset`` when the instruction does not
            compile to a full specification, instead of warning once for the episode and passing
            every proposal through unchanged.

    Example:
        >>> import gymnasium as gym
        >>> import simplearm_gym
        >>> from simplearm_gym import MemoryWrapper
        >>> env = MemoryWrapper(gym.make("SimpleARM/SwingXtimes-v0"))
        >>> obs, info = env.reset(seed=0)
        >>> obs, *_ , info = env.step(obs["subgoal"])
        >>> "proposal" in info["memory"]
        True
    """

    def __init__(
        self,
        env: gym.Env,
        *,
        disable=(),
        access: str = "structured",
        compiler: Callable = compile_instruction,
        adapter=None,
        composer: Callable | None = None,
        memory_vector: bool | int = False,
        record_episode: bool = False,
        strict: bool = False,
    ):
        gym.utils.RecordConstructorArgs.__init__(
            self, disable=tuple(disable), access=access, memory_vector=memory_vector
        )
        self.adapter = make_adapter(adapter)
        if not isinstance(env, gym.Env):  # e.g. RoboMME's gymnasium 0.29 environments
            env = ForeignEnv(env)
        gym.Wrapper.__init__(self, env)
        if self.adapter is not None and composer is None:
            raise ValueError("an adapted environment proposes no subgoal: pass composer=, a callable obs -> subgoal")
        if memory_vector is True:
            memory_vector = VECTOR_SIZE
        elif memory_vector is not False and not (isinstance(memory_vector, int) and 1 <= memory_vector <= VECTOR_SIZE):
            raise ValueError(
                f"memory_vector={memory_vector!r}; accepted: True, False, or a number of slots from 1 to {VECTOR_SIZE}"
            )
        self.memory_vector = int(memory_vector)
        if memory_vector:
            self.observation_space = gym.spaces.Dict(
                {**env.observation_space.spaces, "memory": gym.spaces.Box(0.0, 1.0, (self.memory_vector,), np.float32)}
            )
        self.memory = SimpleARMMemory(disable=disable, access=access, compiler=compiler)
        self.composer = composer
        self.records: list[dict] = []
        self.record_episode = record_episode
        self.strict = strict
        self.episode: list[dict] = []
        self._emitted: Subgoal | None = None
        self._warned_no_frames = False
        self._clock = 0

    def _image_shape(self, obs):
        return tuple(np.asarray(obs["front_rgb"]).shape[:2])

    def _proposal(self, obs) -> Subgoal:
        if self.composer is not None:
            out = self.composer(obs)
            return out if isinstance(out, Subgoal) else parse_subgoal(str(out))
        return parse_subgoal(str(obs["subgoal"]))

    def _adapt(self, obs, info, reset: bool):
        if self.adapter is not None:
            new_obs, new_info = self.adapter.convert(obs, info, reset=reset)
            return new_obs, {**info, **new_info}
        if "frames" not in info:
            # an environment that records nothing between decisions: the memory reads each observation
            # as the one frame of its step, and says once that it sees no more than that
            if not self._warned_no_frames:
                warnings.warn(
                    "the environment gives no info['frames']; the memory reads one observation per "
                    "step and misses whatever happened between steps",
                    stacklevel=3,
                )
                self._warned_no_frames = True
            frame = {k: obs[k] for k in FRAME_KEYS if k in obs}
            self._clock = 0 if reset else self._clock + 1
            frame["elapsed_steps"] = int(info.get("elapsed_steps", self._clock))
            frame["demonstration"] = False
            info = {**info, "frames": [] if reset else [frame]}
        return obs, info

    def _apply(self, obs, info, executed: Subgoal | None = None):
        proposal = self._proposal(obs)
        if self.record_episode:
            self.episode.append(
                {
                    "obs": dict(obs),
                    "frames": list(info.get("frames", [])),
                    "proposal": proposal.text(),
                    "executed": executed.text() if executed else None,
                }
            )
        sg, record = self.memory.rewrite(proposal, obs)
        obs = dict(obs)
        obs["subgoal"] = sg.text()
        obs["subgoal_verb"] = VERB_IDS[sg.verb]
        obs["subgoal_point"] = np.array(sg.point if sg.point else (0, 0), dtype=np.int64)
        obs["subgoal_has_point"] = int(sg.point is not None)
        if self.memory_vector:
            obs["memory"] = memory_vector(self.memory, record)[: self.memory_vector]
        record["trace"] = self.memory.trace.since(self._trace_mark)
        self._trace_mark = len(self.memory.trace.events)
        info = dict(info)
        record["spec"] = dict(self._spec_info)  # a new object per call: callers keep what they get
        info["memory"] = record
        self.records.append({k: v for k, v in record.items() if k != "trace"})
        self._emitted = sg
        return obs, info

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        obs, info = self._adapt(obs, info, reset=True)
        self.records = []
        self.episode = []
        self.memory.reset(obs, info.get("frames", []))
        spec = self.memory.spec
        self._spec_info = {
            "family": spec.family,
            "summary": spec.summary(),
            "understood": spec.understood,
            "missing": spec.problem(),
            "reader": reader_name(),  # "syntax" (spaCy's parse) or "lexical" (the lexicon alone)
        }
        if not spec.understood:
            said = f"the instruction {str(obs.get('instruction', ''))!r} was not understood ({spec.problem()})"
            if self.strict:
                raise InstructionNotUnderstood(
                    f"MemoryWrapper(strict=True): {said}; the memory cannot tell which history to keep"
                )
            consequence = (
                "every proposal passes through unchanged this episode"
                if spec.empty
                else f"the memory keeps {spec.summary()} without it, and may rewrite less or wrongly"
            )
            warnings.warn(f"MemoryWrapper: {said}: {consequence} (strict=True raises instead)", stacklevel=2)
        self._trace_mark = 0
        obs, info = self._apply(obs, info)
        self._last_obs = obs
        return obs, info

    def _executed(self, action) -> Subgoal | None:
        """The subgoal an action carries out: itself when it is one; a RoboMME command read back through
        the choices it picks; else (a low-level action) the subgoal this wrapper last emitted."""
        if not hasattr(self, "_last_obs"):
            return None
        if self.adapter is not None and hasattr(self.adapter, "read_command"):
            read = self.adapter.read_command(action)
            if read is not None:
                return read
        try:
            return coerce_subgoal(action, self._image_shape(self._last_obs))
        except (ValueError, TypeError):
            return self._emitted if self.adapter is not None else None

    def _command(self, action):
        """What the wrapped environment is given: on an adapted environment (RoboMME), a subgoal is
        turned into the environment's own command; everything else passes unchanged."""
        if self.adapter is None or not hasattr(self.adapter, "to_command"):
            return action
        if isinstance(action, (Subgoal, str)):
            return self.adapter.to_command(action)
        return action

    def step(self, action):
        executed = self._executed(action)
        command = self._command(action)
        obs, reward, terminated, truncated, info = self.env.step(command)
        obs, info = self._adapt(obs, info, reset=False)
        self.memory.observe(executed, info.get("frames", []))
        obs, info = self._apply(obs, info, executed)
        self._last_obs = obs
        return obs, reward, terminated, truncated, info

    def save_episode(self, path: str | Path) -> Path:
        """Write what the memory saw this episode (needs ``record_episode=True``) as ``.npz``; replay it
        with :func:`simplearm_gym.memory.episode.replay_episode`, no simulator needed."""
        if not self.record_episode:
            raise RuntimeError("MemoryWrapper(record_episode=True) is needed to save an episode")
        return save_episode(path, self.episode)

    def export_trace(self, path: str | Path) -> Path:
        """Write the episode's memory trace as JSON lines."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w") as f:
            for ev in self.memory.trace.events:
                f.write(json.dumps(ev) + "\n")
        return path
