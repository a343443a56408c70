"""PickTally: pick and place the cube as many times as red discs were shown at the start, then press.

**Task Description:**
Like PickXtimes, but the instruction does not say how many times: at the start of the episode N red
discs lie on the table, and the robot must pick up the cube of the instructed colour and place it on
the purple target N times in all, then press the button to stop.  The discs go away after the first
steps (before the first cube can be on the target), so once the cycles begin the count is history:
the current view shows neither the discs nor how many cycles are done.

**Randomizations:**
- button at (-0.2 +- 0.05, 0 +- 0.2)
- cubes: one per colour for the first 1 (easy) or 3 (medium, hard) colours of a shuffled red, blue,
  green list, in x in [-0.28, 0.08], y in [-0.18, 0.18], random yaw, 2 cm apart
- one purple target (radius 4 cm) in the same region, at least 4 cm from the cubes
- N red discs (radius 2 cm) in the same region, at least 2 cm from each other and from a 3 cm
  circle around each cube's, the target's and the button's centre: N easy 1-2, medium 1-3, hard
  3-5; they show during steps [0, 30)
- the target cube

**Success Conditions:**
- the button is pressed after exactly N placements (cube dropped within 5 cm of the target)
- fails when a non-target cube is picked or the button is pressed during the cycles (too few),
  or when any cube is picked once the cycles are done (too many)

**Memory:**
a tally (how many discs were shown) and a progress counter (how many cycles are done).

**RoboMME differences:**
no RoboMME counterpart: this task is ours, written by following ``docs/extending.md`` (a counting
task whose count is shown rather than told).  It is not one of the sixteen benchmark tasks: ``all``
and the suite names do not include it; name it, or ``extra``.
"""

from __future__ import annotations

import numpy as np

from ..events import HideObjects, set_actor_pose
from ..sampling import Footprint, sample_placements
from ..scene import build_disc
from .pick_xtimes import N_CUBES, PickXtimesEnv

TALLY = {"easy": (1, 2), "medium": (1, 3), "hard": (3, 5)}
MAX_TALLY = 5
DISC_RADIUS = 0.02
SHOWN_UNTIL = 30  # steps: gone before the first placement can be done
INSTRUCTION = (
    "pick up the {color} cube and place it on the target as many times as there were red discs on "
    "the table at the start, then press the button to stop"
)


class PickTallyEnv(PickXtimesEnv):
    task_name = "PickTally"
    suite = "Counting"
    memory = "a tally (discs shown at the start) and a progress counter (cycles done)"

    def build_scene(self):
        super().build_scene()
        for i in range(MAX_TALLY):
            self.add_object(f"disc_{i}", "marker", build_disc(self.scene, f"disc_{i}", DISC_RADIUS, color="red"))

    def initialize_task(self, rng, difficulty):
        # the same cubes, target and button as PickXtimes (its repeat count is drawn and then replaced)
        super().initialize_task(rng, difficulty)
        lo, hi = TALLY[difficulty]
        self.n_repeats = int(rng.integers(lo, hi + 1))
        placed = [Footprint(self.position(name)[:2], radius=0.03) for name in self.cubes + ["target", "button"]]
        feet = sample_placements(rng, [self._disc_proposal] * self.n_repeats, placed=placed, min_gap=0.02)
        self.discs = [f"disc_{i}" for i in range(self.n_repeats)]
        for name, fp in zip(self.discs, feet):
            set_actor_pose(self.objects[name].entity, [fp.xy[0], fp.xy[1], 0.0])
        for i in range(self.n_repeats, MAX_TALLY):
            self.park(self.objects[f"disc_{i}"].entity)
        self.instruction = INSTRUCTION.format(color=self.target_color)
        self.params = dict(n_repeats=self.n_repeats, target_color=self.target_color, n_cubes=N_CUBES[difficulty])

    @staticmethod
    def _disc_proposal(rng):
        return Footprint(np.array([-0.1, 0.0]) + rng.uniform([-0.18, -0.18], [0.18, 0.18]), radius=DISC_RADIUS)

    def build_events(self):
        return [HideObjects(SHOWN_UNTIL, 10**9, objects=[self.objects[n].entity for n in self.discs])]
