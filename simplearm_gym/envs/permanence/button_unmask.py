"""ButtonUnmask: remember which container hides which cube while you press a button.

**Task Description:**
The robot must press the button, then lift the container that hides the cube of the instructed
colour (hard: put it down and lift the one hiding a second colour).  During the robot's own first
32 steps the containers are off the table and the three cubes are visible; at step 32 identical
containers come down over them.  Pressing the button changes nothing in this timeline: by the time
it is pressed every container looks the same, and only the robot's early frames carry the mapping.

**Randomizations:**
- button at (-0.2, 0) +-5 cm
- container positions uniform in [-0.17, 0.17]^2, gap >= 4 cm from each other and the button, yaw in
  [0, 90 deg); easy 3 containers, medium 5, hard 8; one pick (easy, medium) or two (hard)
- which colours (red, green, blue) go under containers 0-2; the others are empty decoys

**Success Conditions:**
- the button pressed, then the container hiding the first colour lifted above 15 cm; for hard, that
  container put down and the one hiding the second colour lifted
- while the button is due, lifting a container is neither rewarded nor penalised; afterwards a
  wrong container lifted above 15 cm during a pick or put-down subgoal fails the episode

**Memory:**
entity-container binding formed live during the robot's first steps, plus progress (the press).

**RoboMME defects fixed:**
- hard asks for 15 containers and keeps whatever fits before the first failed placement (10); here
  hard always has 8.
"""

from __future__ import annotations

import numpy as np

from ..base import CurrentView, PlanStep
from ..events import set_actor_pose
from ..sampling import Footprint
from ...subgoal import Subgoal
from .containers import ContainerTask, propose_pick_or_press
from .video_unmask import COUNTS, MAX_CONTAINERS, place_in_region

BUTTON_CLEARANCE = 0.045  # radius kept free around the button's centre


class ButtonUnmaskEnv(ContainerTask):
    task_name = "ButtonUnmask"
    memory = "entity-container binding formed live, plus progress"
    max_decisions = 12
    counts = COUNTS
    built_containers = MAX_CONTAINERS

    def button_names_to_build(self):
        return ("button",)

    def initialize_task(self, rng, difficulty):
        # the button is drawn first, then the counts and the containers around it
        xy = np.array([-0.2, 0.0]) + rng.uniform(-0.05, 0.05, 2)
        set_actor_pose(self.objects["button"].entity, [xy[0], xy[1], 0.0])
        self._button_xy = xy
        super().initialize_task(rng, difficulty)

    def place_containers(self, rng, n):
        self.use_containers(place_in_region(rng, n, [Footprint(self._button_xy, radius=BUTTON_CLEARANCE)]))

    def instruction_opening(self):
        return "first press the button"

    def press_plan(self):
        return [
            PlanStep(
                "press the button",
                "press the button at <>",
                "press",
                success=lambda: len(self.pressed) >= 1,
                ground=("button",),
            )
        ]

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        presses = [Subgoal("press", "press the button at <>", (b.pixel,)) for b in view.of_kind("button")[:1]]
        return propose_pick_or_press(instruction, view, rng, presses)
