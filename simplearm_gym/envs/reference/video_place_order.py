"""VideoPlaceOrder: put the cube on the k-th target it was placed on in the video.

**Task Description:**
A video plays at reset: the robot drops the cube onto two to four of four identical purple targets
in turn, presses the button at some point along the way, and sets the cube back on the table away
from the targets; in hard two targets then swap places while the arm holds still.  The robot must
place the cube of the instructed colour on the k-th target of that sequence.

**Randomizations:**
- a hidden goal site of radius 10 cm at (-0.1, 0) (its radius equals its sampling half-width, so it
  never moves): the video sets the cube down there, and cubes and targets keep out of it
- button at (0.1 +- 0.025, 0 +- 0.15)
- cubes: one (easy) or three (medium, hard), one per colour, in [-0.18, 0.18]^2; four targets of
  radius 4 cm in [-0.16, 0.16]^2; 1 cm apart
- the cube; the sequence: n in {2, 3, 4} distinct targets in order; the ordinal asked for, in
  1..n; the press after the (j+1)-th placement, j in 0..n-1 (the instruction does not refer to it);
  in hard, the two targets that swap (50 steps, lanes 10 cm apart); one of two templates

**Success Conditions:**
- the instructed cube dropped within 5 cm of the k-th target of the sequence
- fails when another cube is picked, or when the cube is dropped onto any other target

**Memory:**
an ordinal reference: the ordered sequence of targets the cube visited in the video, with the
targets followed through the swap.

**RoboMME differences:**
- the goal site always sits at (-0.1, 0) and under the table, as there; it is not drawn here;
- cubes and targets are kept within 0.76 m of the robot's base, as in VideoPlaceButton.
"""

from __future__ import annotations

from ..language import ordinal
from .video_place_button import PlacementVideoTask


class VideoPlaceOrderEnv(PlacementVideoTask):
    task_name = "VideoPlaceOrder"
    memory = "ordinal reference: the k-th target of the placement sequence"
    goal_spread = (0.0, 0.0)
    goal_radius = 0.10
    n_targets = {"easy": 4, "medium": 4, "hard": 4}

    def initialize_task(self, rng, difficulty):
        self._place_scene(rng, difficulty)
        n = int(rng.integers(2, 5))
        self.order = [self.targets[k] for k in rng.permutation(len(self.targets))[:n]]
        self.asked = int(rng.integers(1, n + 1))
        self.press_slot = int(rng.integers(0, n))  # the press comes after placement press_slot + 1
        c, k = self.color, ordinal(self.asked)
        templates = [
            f"watch the video carefully, then place the {c} cube on the {k} target it was previously placed on",
            f"watch the video carefully and place the {c} cube on the {k} target where it was placed",
        ]
        self.instruction = templates[int(rng.integers(len(templates)))]
        self.params = dict(
            color=c,
            sequence_length=n,
            asked=self.asked,
            press_after=self.press_slot + 1,
            n_cubes=len(self.cubes),
            swap=self.swap,
        )

    def video_placements(self):
        return self.order

    def press_after(self):
        return self.press_slot + 1

    def correct_target(self):
        return self.order[self.asked - 1]
