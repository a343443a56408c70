"""What the two stick tasks share: the stick robot, its tip's touches of the targets, and the
return to the start pose after the demonstration.

:class:`StickTask` keeps which targets the tip touches (in order, each touch counted once until the
tip leaves), flashes a touched target and draws the tip's fading trail; ``PatternLock`` and
``RouteStick`` subclass it once and say which targets can be touched and what a step asks.
"""

from __future__ import annotations

import numpy as np

from ..base import SimpleARMTask
from ...control.skills import STICK_Z

TOUCH_RADIUS, TOUCH_Z = 0.01, 0.1  # the tip this near a target's centre, and this low, touches it


class StickTask(SimpleARMTask):
    """The base of the stick tasks (not registered itself)."""

    suite = "Imitation"
    robot_uid = "simplearm_panda_stick"

    def touchable(self) -> list[str]:
        """The names of the targets the tip may touch."""
        raise NotImplementedError

    def _tip_to(self, executor, point):
        """Put the tip straight above ``point`` at the stick's working height (an unrecorded set-up)."""
        tip = self.tcp_pose()
        goal = np.concatenate([[point[0], point[1], STICK_Z], tip[3:]])
        q = executor.ik(goal, self.qpos())
        if q is not None:
            self.reset_robot(q[:7])
        self.swing_qpos = self.qpos()[:7].copy()

    def after_demonstration(self):
        # unrecorded: 30 steps home and 30 back to the start pose; flashes and trail fade meanwhile
        self.reset_robot()
        for _ in range(30):
            self.tick(physics=False)
        self.reset_robot(self.swing_qpos)
        for _ in range(30):
            self.tick(physics=False)
        self.touches = []
        self._touching = set()
        self._update_touches()
        self.stage = 0

    def _update_touches(self) -> set:
        tip = self.tcp_pose()[:3]
        now = set()
        if tip[2] < TOUCH_Z:
            now = {n for n in self.touchable() if np.linalg.norm(self.position(n)[:2] - tip[:2]) < TOUCH_RADIUS}
        for n in sorted(now - self._touching):
            self.touches.append(n)
        self._touching = now
        return now

    def on_tick(self, t):
        if not hasattr(self, "flashes"):
            return
        now = self._update_touches()
        for n, fl in self.flashes.items():
            fl.update(self, t, n in now)
        self.trail.update(self, t, self.tcp_pose()[:3])
