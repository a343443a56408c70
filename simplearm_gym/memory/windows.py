"""History baselines: the memory's tools on a bounded selection of frames, with no state kept.

The paper compares structured memory with agents that see more of the past but maintain nothing.
:class:`FrameSelectionMemory` is that agent built from the same parts as :class:`SimpleARMMemory`:
the same compiled specification, perception tools and modules, but at every decision it starts from
empty stores and replays only the frames its selector kept (and the executed subgoals that ended on
them) before it resolves the proposal.  Whatever happened outside the selection is gone.

- :class:`RecentFrames` keeps the last ``window`` frames (a recent-frame window).
- :class:`Keyframes` keeps at most ``budget`` frames chosen by visual change: the frames where the
  view changed most since the keyframe before them.
"""

from __future__ import annotations

import copy
from collections import deque
from dataclasses import dataclass, field

import cv2
import numpy as np

from ..subgoal import Subgoal
from .agent import SimpleARMMemory
from .stores import Trace

#: Keys of a frame the modules read; the rest (wrist images) is dropped to bound what is kept.
KEPT_KEYS = ("front_rgb", "front_depth", "ee_pose", "joint_pos", "gripper", "elapsed_steps", "demonstration")


@dataclass
class SeenFrame:
    index: int
    frame: dict
    blobs: list
    executed: list = field(default_factory=list)  # (subgoal, indices of that step's frames) ending here
    change: float = float("inf")  # mean absolute grey-level change from the previous keyframe


class FrameSelector:
    """Which of the frames seen so far the agent may look back on."""

    def reset(self) -> None:
        raise NotImplementedError

    def add(self, seen: SeenFrame) -> None:
        raise NotImplementedError

    def selected(self) -> list[SeenFrame]:
        """The kept frames, oldest first."""
        raise NotImplementedError


class RecentFrames(FrameSelector):
    def __init__(self, window: int):
        if not isinstance(window, (int, np.integer)) or window < 1:
            raise ValueError(f"window={window!r} not accepted; accepted: a positive number of frames")
        self.window = int(window)
        self.reset()

    def reset(self) -> None:
        self.frames: deque[SeenFrame] = deque(maxlen=self.window)

    def add(self, seen: SeenFrame) -> None:
        self.frames.append(seen)

    def selected(self) -> list[SeenFrame]:
        return list(self.frames)


def thumbnail(rgb: np.ndarray, size: int = 32) -> np.ndarray:
    grey = cv2.cvtColor(np.ascontiguousarray(rgb, dtype=np.uint8), cv2.COLOR_RGB2GRAY)
    return cv2.resize(grey, (size, size), interpolation=cv2.INTER_AREA).astype(np.float32)


class Keyframes(FrameSelector):
    """At most ``budget`` keyframes, those at the largest visual changes.

    Every frame that differs from the last keyframe by more than ``threshold`` grey levels (mean
    absolute difference of 32x32 grey thumbnails; the default only drops frames where nothing
    moved) becomes a keyframe, scored by that difference.  Over budget, the keyframe with the
    smallest score (never the first) is dropped, and the one after it is rescored against its new
    predecessor: what is kept are the frames where the view changed most, spread over the episode."""

    def __init__(self, budget: int, threshold: float = 0.5):
        if not isinstance(budget, (int, np.integer)) or budget < 2:
            raise ValueError(f"budget={budget!r} not accepted; accepted: an int >= 2 keyframes")
        self.budget, self.threshold = int(budget), float(threshold)
        self.reset()

    def reset(self) -> None:
        self.frames: list[SeenFrame] = []
        self._thumbs: list[np.ndarray] = []

    def add(self, seen: SeenFrame) -> None:
        thumb = thumbnail(seen.frame["front_rgb"])
        if self._thumbs:
            seen.change = float(np.abs(thumb - self._thumbs[-1]).mean())
            if seen.change <= self.threshold:
                return
        self.frames.append(seen)
        self._thumbs.append(thumb)
        if len(self.frames) > self.budget:
            drop = min(range(1, len(self.frames)), key=lambda i: self.frames[i].change)
            del self.frames[drop], self._thumbs[drop]
            if drop < len(self.frames):
                self.frames[drop].change = float(np.abs(self._thumbs[drop] - self._thumbs[drop - 1]).mean())

    def selected(self) -> list[SeenFrame]:
        return list(self.frames)


class FrameSelectionMemory(SimpleARMMemory):
    """A :class:`SimpleARMMemory` that keeps no state between decisions: each :meth:`rewrite`
    rebuilds it from the frames ``selector`` kept.  ``disable`` and ``access`` are as for the memory."""

    def __init__(self, selector: FrameSelector, **kwargs):
        super().__init__(**kwargs)
        self.selector = selector

    def reset(self, obs: dict, frames: list) -> None:
        super().reset(obs, [])
        self.selector.reset()
        self._count = 0
        self._last: SeenFrame | None = None
        for f in frames:
            self._see(f)

    def _see(self, frame: dict) -> None:
        slim = {k: frame[k] for k in KEPT_KEYS if k in frame}
        denoised, blobs = self._perceive(slim) if self.modules else (slim, [])
        self._last = SeenFrame(self._count, denoised, blobs)
        self._count += 1
        self.selector.add(self._last)

    def observe(self, executed: Subgoal | None, frames: list) -> None:
        self.trace.step += 1
        first = self._count
        for f in frames:
            self._see(f)
        if executed is not None and self._last is not None:
            self._last.executed.append((executed, range(first, self._count)))

    def _replay(self) -> None:
        kept = self.selector.selected()
        self._fresh_state(Trace())  # the replay's writes are rebuilt every decision: not traced
        by_index = {s.index: s for s in kept}
        for s in kept:
            self._feed(s.frame, [copy.copy(b) for b in s.blobs])
            for subgoal, indices in s.executed:
                step_frames = [by_index[i].frame for i in indices if i in by_index]
                for m in self.modules:
                    m.executed(subgoal, step_frames)
        self.trace.log("replay", frames=[s.index for s in kept], of=self._count)

    def rewrite(self, proposal: Subgoal, obs: dict):
        if not self.spec.empty:
            self._replay()
        return super().rewrite(proposal, obs)
