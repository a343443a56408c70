"""History baselines as wrappers: the memory's tools on recent frames or keyframes, no kept state."""

from __future__ import annotations

import gymnasium as gym

from ..memory.windows import FrameSelectionMemory, Keyframes, RecentFrames
from .memory import MemoryWrapper


class RecentFramesWrapper(MemoryWrapper):
    """Resolve history-dependent subgoal fields from the last ``window`` frames only.

    A recent-frame-window baseline: the same specification, perception tools and modules as
    :class:`~simplearm_gym.wrappers.memory.MemoryWrapper`, but at every decision the state is rebuilt
    from scratch from the last ``window`` recorded frames (``info["frames"]`` of the steps so far,
    the demonstration's included) and the executed subgoals that ended on them.

    Args:
        env: the environment to wrap.
        window: how many recent frames the agent may look back on.
        **kwargs: as for :class:`MemoryWrapper` (``disable``, ``access``, ``compiler``, ...).

    Example:
        >>> import gymnasium as gym
        >>> import simplearm_gym
        >>> from simplearm_gym.wrappers.baselines import RecentFramesWrapper
        >>> env = RecentFramesWrapper(gym.make("SimpleARM/SwingXtimes-v0"), window=16)
        >>> obs, info = env.reset(seed=0)
        >>> info["memory"]["proposal"] == info["memory"]["subgoal"] or info["memory"]["rewritten"]
        True
    """

    def __init__(self, env: gym.Env, *, window: int = 16, **kwargs):
        super().__init__(env, **kwargs)
        gym.utils.RecordConstructorArgs.__init__(self, window=window, **kwargs)
        self.memory = FrameSelectionMemory(
            RecentFrames(window), disable=self.memory.disabled, access=self.memory.access, compiler=self.memory.compiler
        )


class KeyframeWrapper(MemoryWrapper):
    """Resolve history-dependent subgoal fields from at most ``budget`` keyframes.

    A keyframe baseline: like :class:`RecentFramesWrapper`, but the frames kept are chosen by visual
    change: each frame that differs from the last keyframe (mean absolute difference of 32x32 grey
    thumbnails above ``threshold`` grey levels) becomes one, and over budget the keyframe that
    changed least since its predecessor is dropped (the first never), so the ``budget`` frames of
    largest change are kept.

    Example:
        >>> import gymnasium as gym
        >>> import simplearm_gym
        >>> from simplearm_gym.wrappers.baselines import KeyframeWrapper
        >>> env = KeyframeWrapper(gym.make("SimpleARM/SwingXtimes-v0"), budget=16)
        >>> obs, info = env.reset(seed=0)
        >>> len(env.memory.selector.selected()) <= 16
        True
    """

    def __init__(self, env: gym.Env, *, budget: int = 16, threshold: float = 0.5, **kwargs):
        super().__init__(env, **kwargs)
        gym.utils.RecordConstructorArgs.__init__(self, budget=budget, threshold=threshold, **kwargs)
        self.memory = FrameSelectionMemory(
            Keyframes(budget, threshold),
            disable=self.memory.disabled,
            access=self.memory.access,
            compiler=self.memory.compiler,
        )
