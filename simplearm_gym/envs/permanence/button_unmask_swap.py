"""ButtonUnmaskSwap: remember which container hides which cube through swaps you do not watch.

**Task Description:**
The robot must first press both buttons, then lift the container that hides the cube of the
instructed colour (hard: put it down and lift the one hiding a second colour).  During the robot's
first 32 steps the containers are off the table and the three cubes are visible; at step 32 the
identical containers come down over them, and from step 64 pairs of containers swap places (50 steps
each) while the robot is busy with the buttons.

**Randomizations:**
- button positions: (-0.2, -0.1) and (-0.2, 0.1), each +-2.5 cm
- layout: 4 containers at (0, -0.1 + o1), (0, 0.1 + o1), (0.1, 0.1 + o2), (0.1, -0.1 + o2), o1, o2 in
  [0, 0.1]; or 3 containers in a triangle or a line; each +-4.25 cm, 2 cm gap,
  random yaw in [0, 90 deg)
- which colours (red, green, blue) go under containers 0-2; container 3 is always empty
- swaps: the first two start from different containers among 0-2, the third from one of the others;
  each swaps with the container nearest to it when it starts
- counts per difficulty: easy 3 containers, 1-2 swaps, 1-2 picks; medium 4, 1-2, 1; hard 4, 2-3, 2

**Success Conditions:**
- both buttons pressed (either order), then the container hiding the first colour lifted above
  15 cm; with two picks, that container put down and then the one hiding the second colour lifted
- fails as soon as a wrong container is lifted above 15 cm during a pick or put-down subgoal

**Memory:**
entity-container binding formed live in the first 32 steps and carried through 1-3 swaps, plus
progress (how many buttons are pressed already).
"""

from __future__ import annotations

import numpy as np

from ..base import CurrentView, PlanStep
from ..events import set_actor_pose
from ...subgoal import Subgoal
from .containers import ContainerTask, propose_pick_or_press

COUNTS = {
    "easy": dict(containers=3, swaps=(1, 2), picks=(1, 2)),
    "medium": dict(containers=4, swaps=(1, 2), picks=(1, 1)),
    "hard": dict(containers=4, swaps=(2, 3), picks=(2, 2)),
}


class ButtonUnmaskSwapEnv(ContainerTask):
    task_name = "ButtonUnmaskSwap"
    memory = "entity-container binding through swaps, plus progress"
    max_decisions = 16
    counts = COUNTS
    swaps_block = True

    def button_names_to_build(self):
        return ("button_left", "button_right")

    def place_buttons(self, rng):
        for side, y in (("left", -0.1), ("right", 0.1)):
            xy = np.array([-0.2, y]) + rng.uniform(-0.025, 0.025, 2)
            set_actor_pose(self.objects[f"button_{side}"].entity, [xy[0], xy[1], 0.0])

    def place_containers(self, rng, n):
        self.place_layout(rng, lambda: self._layout(rng, n))

    @staticmethod
    def _layout(rng, n):
        if n == 4:
            o1, o2 = rng.uniform(0, 0.1, 2)
            return [(0, -0.1 + o1), (0, 0.1 + o1), (0.1, 0.1 + o2), (0.1, -0.1 + o2)]
        a, b, c = rng.uniform(0, 0.1, 3)
        if rng.random() < 0.5:
            return [(-0.05 + a, -0.15), (-0.05 + b, 0.15), (0.05 + c, 0.0)]
        return [(-0.05 + a, -0.15), (-0.05 + b, 0.15), (-0.05 + c, 0.0)]

    def instruction_opening(self):
        return "first press both buttons on the table"

    def _next_button(self):
        remaining = [b for b in ("button_right", "button_left") if b not in self.pressed]
        return (remaining[0],) if remaining else ("button_left",)

    def press_plan(self):
        return [
            PlanStep(
                "press the first button",
                "press the first button at <>",
                "press",
                success=lambda: len(self.pressed) >= 1,
                ground=self._next_button,
            ),
            PlanStep(
                "press the second button",
                "press the second button at <>",
                "press",
                success=lambda: len(self.pressed) >= 2,
                ground=self._next_button,
            ),
        ]

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        buttons = sorted(view.of_kind("button"), key=lambda o: o.pixel[1])  # image left to right
        presses = []
        if len(buttons) == 2:
            # the oracle's "first" button is at +y, i.e. image right
            presses = [
                Subgoal("press", "press the first button at <>", (buttons[1].pixel,)),
                Subgoal("press", "press the second button at <>", (buttons[0].pixel,)),
            ]
        return propose_pick_or_press(instruction, view, rng, presses)
