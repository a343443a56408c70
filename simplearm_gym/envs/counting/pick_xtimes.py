"""PickXtimes: pick the cube up and place it on the target exactly N times, then press the button.

**Task Description:**
Pick up the cube of the instructed colour, place it on the purple target, and repeat the
pick-and-place N times in all; then press the button to stop.  The cube comes back to the same
target after every cycle, so "cube on the target, gripper free" looks the same after each of them.

**Randomizations:**
- button at (-0.2 +- 0.05, 0 +- 0.2)
- cubes: one per colour for the first 1 (easy) or 3 (medium, hard) colours of a shuffled red, blue,
  green list, in x in [-0.28, 0.08], y in [-0.18, 0.18], random yaw, 2 cm apart
- one purple target (radius 4 cm) in the same region, at least 4 cm from the cubes
- the target cube; N: easy 1-3, medium 1-3, hard 4-5; one of two templates when N > 1

**Success Conditions:**
- the button is pressed after exactly N placements (cube dropped within 5 cm of the target)
- fails when a non-target cube is picked or the button is pressed during the cycles (too few),
  or when any cube is picked once the cycles are done (too many)

**Memory:**
a progress counter: how many pick-and-place cycles are done.

**RoboMME differences:**
none for this task (only that easy has a single cube, as here).
"""

from __future__ import annotations

import numpy as np

from ..base import CurrentView, PlanStep, SimpleARMTask
from ..events import set_actor_pose
from ..language import number_word, ordinal
from ..sampling import Footprint, sample_placements
from ..scene import CUBE_HALF_SIZE, build_cube, build_target
from ...subgoal import Subgoal
from ...memory.language import read_instruction

COLORS = ("red", "blue", "green")
REPEATS = {"easy": (1, 3), "medium": (1, 3), "hard": (4, 5)}
N_CUBES = {"easy": 1, "medium": 3, "hard": 3}
TARGET_RADIUS = 0.04
NEAR_TARGET_PX = 15  # a cube this close to the target's pixel lies on it


class PickXtimesEnv(SimpleARMTask):
    task_name = "PickXtimes"
    suite = "Counting"
    memory = "progress counter (pick-and-place cycles done)"
    max_decisions = 24

    def build_scene(self):
        self.add_button()
        for c in COLORS:
            self.add_object(
                f"cube_{c}", "cube", build_cube(self.scene, f"cube_{c}", c), color=c, half_size=CUBE_HALF_SIZE
            )
        self.add_object("target", "target", build_target(self.scene, "target", TARGET_RADIUS, 0.005, "purple"))

    def initialize_task(self, rng, difficulty):
        lo, hi = REPEATS[difficulty]
        self.n_repeats = int(rng.integers(lo, hi + 1))
        n_cubes = N_CUBES[difficulty]
        colors = list(rng.permutation(COLORS))[:n_cubes]
        self.target_color = colors[int(rng.integers(n_cubes))]
        self.cubes = [f"cube_{c}" for c in colors]
        placed = [self.place_button(rng)]
        feet = sample_placements(rng, [self._cube_proposal] * n_cubes, placed=placed, min_gap=0.02)
        for name, fp in zip(self.cubes, feet):
            self.place_on_table(name, fp.xy, fp.yaw)
        target = sample_placements(rng, [self._target_proposal], placed=placed + feet, min_gap=0.04)[0]
        set_actor_pose(self.objects["target"].entity, [target.xy[0], target.xy[1], 0.0])
        c, n = self.target_color, self.n_repeats
        if n > 1:
            templates = [
                f"pick up the {c} cube and place it on the target, repeating this action {number_word(n)} "
                f"times, then press the button to stop",
                f"pick up the {c} cube and place it on the target, repeating this pick-and-place action "
                f"{number_word(n)} times, then press the button to stop",
            ]
        else:
            templates = [f"pick up the {c} cube and place it on the target, then press the button to stop"]
        self.instruction = templates[int(rng.integers(len(templates)))]
        self.params = dict(n_repeats=n, target_color=c, n_cubes=n_cubes)

    @staticmethod
    def _cube_proposal(rng):
        xy = np.array([-0.1, 0.0]) + rng.uniform([-0.18, -0.18], [0.18, 0.18])
        return Footprint(xy, half=(CUBE_HALF_SIZE, CUBE_HALF_SIZE), yaw=float(rng.uniform(0, np.pi / 2)))

    @staticmethod
    def _target_proposal(rng):
        return Footprint(np.array([-0.1, 0.0]) + rng.uniform([-0.18, -0.18], [0.18, 0.18]), radius=TARGET_RADIUS)

    # ---------------------------------------------------------------- judging
    def build_plan(self):
        c, cube = self.target_color, f"cube_{self.target_color}"
        wrong_pick = lambda: any(self.picked(o) for o in self.cubes if o != cube)  # noqa: E731
        too_few = lambda: wrong_pick() or self.button_pressed("button")  # noqa: E731
        plan = []
        for i in range(1, self.n_repeats + 1):
            plan.append(
                PlanStep(
                    f"pick up the {c} cube for the {ordinal(i)} time",
                    f"pick up the {c} cube at <> for the {ordinal(i)} time",
                    "pick",
                    success=lambda: self.picked(cube),
                    failure=too_few,
                    ground=(cube,),
                )
            )
            plan.append(
                PlanStep(
                    f"place the {c} cube onto the target",
                    f"place the {c} cube onto the target at <>",
                    "place",
                    success=lambda: self.dropped_onto(cube, "target"),
                    failure=too_few,
                    ground=("target",),
                )
            )
        plan.append(
            PlanStep(
                "press the button to stop",
                "press the button at <> to stop",
                "press",
                success=lambda: self.button_pressed("button"),
                failure=lambda: any(self.picked(o) for o in self.cubes),
                ground=("button",),
            )
        )
        return plan

    def oracle_state(self):
        done = sum(step.verb == "place" for step in self.plan[: self.stage])
        return {"placements_done": done, "n_repeats": self.n_repeats}

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        reading = read_instruction(instruction)
        color = reading.object_colors[0] if reading.object_colors else None
        n = reading.repetitions or 1
        guess = ordinal(int(rng.integers(1, n + 1)))  # which repetition this is: history, so a guess
        targets, buttons = view.of_kind("target"), view.of_kind("button")
        cubes = view.of_kind("cube", color)
        if view.holding == "cube":
            if targets:
                return Subgoal("place", f"place the {color} cube onto the target at <>", (targets[0].pixel,))
            return Subgoal("put_down", f"put the {color} cube on the table")  # the arm hides the target
        if view.holding is None and cubes:
            pick = Subgoal("pick", f"pick up the {color} cube at <> for the {guess} time", (cubes[0].pixel,))
            on_target = targets and np.hypot(*np.subtract(cubes[0].pixel, targets[0].pixel)) < NEAR_TARGET_PX
            if on_target and buttons:  # placed once, or n times? the view cannot tell
                press = Subgoal("press", "press the button at <> to stop", (buttons[0].pixel,))
                return [pick, press][int(rng.integers(2))]
            return pick
        if buttons:
            return Subgoal("press", "press the button at <> to stop", (buttons[0].pixel,))
        return Subgoal("wait", "remain static")
