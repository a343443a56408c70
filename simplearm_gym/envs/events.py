"""Timed scene events on the task's step clock.

Events set poses directly: they are scripted, not simulated.  Each event is active on a window
``[start, end)`` of ``elapsed_steps``; ``blocking`` events are ones the robot waits out before it is
asked for its next decision (a swap of containers is not a moment to start a grasp).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from ..actors import set_actor_pose


def smoothstep(a: float) -> float:
    a = min(max(a, 0.0), 1.0)
    return a * a * (3 - 2 * a)


def actor_pq(actor) -> tuple[np.ndarray, np.ndarray]:
    pose = actor.pose
    return pose.p[0].cpu().numpy().astype(np.float64), pose.q[0].cpu().numpy().astype(np.float64)


@dataclass
class SceneEvent:
    start: int
    end: int
    blocking: bool = False

    def active(self, t: int) -> bool:
        return self.start <= t < self.end

    def apply(self, task, t: int) -> None:  # pragma: no cover - interface
        raise NotImplementedError


@dataclass
class HideObjects(SceneEvent):
    """Park objects off the table during [start, end) and put them back where they were
    (RoboMME's ``lift_and_drop_objects_back_to_original`` with the drop at ``end``)."""

    objects: Sequence = ()
    _saved: dict = field(default_factory=dict)

    def apply(self, task, t: int) -> None:
        if t == self.start or (self.active(t) and not self._saved):
            for obj in self.objects:
                if id(obj) not in self._saved:
                    self._saved[id(obj)] = actor_pq(obj)
        if self.active(t):
            for obj in self.objects:
                task.park(obj)
        elif t == self.end and self._saved:
            for obj in self.objects:
                p, q = self._saved[id(obj)]
                set_actor_pose(obj, p, q)
            self._saved.clear()


@dataclass
class SwapObjects(SceneEvent):
    """Exchange two objects along a two-lane path (``swap_flat_two_lane``).

    ``choose_pair(task)`` is called when the swap starts and returns the two objects; each moves on a
    smoothstep schedule and is pushed sideways by ``lane_offset * sin(pi * alpha)`` in opposite
    directions, so that the two pass each other.
    """

    choose_pair: Callable = None
    lane_offset: float = 0.07
    pair: tuple = None
    _from: tuple = None

    def apply(self, task, t: int) -> None:
        if not self.active(t) and t != self.end:
            return
        if self.pair is None:
            self.pair = tuple(self.choose_pair(task))
            self._from = tuple(actor_pq(o) for o in self.pair)
        (pa, qa), (pb, qb) = self._from
        alpha = smoothstep((t - self.start) / max(1, self.end - self.start))
        chord = pb[:2] - pa[:2]
        normal = np.array([-chord[1], chord[0]]) / max(1e-9, np.linalg.norm(chord))
        lateral = self.lane_offset * np.sin(np.pi * alpha)
        for obj, p0, p1, q, sign in ((self.pair[0], pa, pb, qa, 1.0), (self.pair[1], pb, pa, qb, -1.0)):
            if task.entity_grasped(obj):  # the robot holds it: the script cannot take it away
                continue
            p = p0 + alpha * (p1 - p0)
            p[:2] += sign * lateral * normal
            set_actor_pose(obj, p, q)


@dataclass
class HighlightObject(SceneEvent):
    """Show ``marker`` just under ``target`` during [start, end) and follow it."""

    marker: object = None
    target: object = None
    z: float = 0.001

    def apply(self, task, t: int) -> None:
        if self.active(t):
            p, _ = actor_pq(self.target)
            set_actor_pose(self.marker, [p[0], p[1], self.z])
        elif t == self.end:
            task.park(self.marker)


class Flash:
    """A marker shown over an anchor while a condition holds and for ``hold`` steps after it."""

    def __init__(self, marker, anchor, hold: int, z_offset: float = 0.0005):
        self.marker, self.anchor, self.hold, self.z_offset = marker, anchor, hold, z_offset
        self.until = -1
        self.shown = False

    def reset(self) -> None:
        self.until, self.shown = -1, False

    def update(self, task, t: int, triggered: bool) -> None:
        if triggered:
            self.until = t + self.hold
        show = t <= self.until
        if show:
            p, q = actor_pq(self.anchor)
            set_actor_pose(self.marker, [p[0], p[1], p[2] + self.z_offset], q)
        elif self.shown:
            task.park(self.marker)
        self.shown = show


class Trail:
    """Faint spheres left behind a moving point while it is low (``highlight_position``)."""

    def __init__(self, spheres: Sequence, lifetime: int = 40, every: int = 2, below_z: float = 0.1):
        self.spheres, self.lifetime, self.every, self.below_z = list(spheres), lifetime, every, below_z
        self.born: list[int] = [-(10**9)] * len(self.spheres)
        self.next = 0

    def reset(self) -> None:
        self.born = [-(10**9)] * len(self.spheres)
        self.next = 0

    def update(self, task, t: int, point: np.ndarray) -> None:
        if point[2] < self.below_z and t % self.every == 0:
            i = self.next
            self.next = (self.next + 1) % len(self.spheres)
            self.born[i] = t
            set_actor_pose(self.spheres[i], point)
        for i, b in enumerate(self.born):
            if 0 <= t - b == self.lifetime:
                task.park(self.spheres[i])
