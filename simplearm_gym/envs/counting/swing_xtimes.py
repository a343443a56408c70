"""SwingXtimes: swing the held cube right-to-left exactly N times, then put it down and press.

**Task Description:**
Pick up the cube of the instructed colour, carry it to the top of the right-side target and then of
the left-side target, N times, put it down on the table and press the button.  Nothing persistent
marks a swing: a target flashes red only while the cube is over it and for 20 steps after.

**Randomizations:**
- button at (-0.2 +- 0.05, 0 +- 0.2); cubes (1 easy, 3 medium/hard, one per colour) in
  x in [-0.33, 0.13], y in [-0.23, 0.23], random yaw
- two grey targets (radius 4 cm) in +-6 cm boxes around (-0.1, -0.2) (right side, robot's right,
  image left) and (-0.1, 0.2) (left side)
- the target cube; N: easy 1-3, medium 1-2, hard 3; one of two instruction templates

**Success Conditions:**
- the button is pressed after N alternating right->left visits and a put-down
- fails when the cube enters the target zones more than 2N times (entry: 3 cm and z < 0.12; exit:
  4 cm or z >= 0.3), when a non-target cube is picked, or when the button is pressed before the
  put-down

**Memory:**
a progress counter: how many right->left swings the held cube has made.
"""

from __future__ import annotations

import numpy as np

from ..base import CurrentView, PlanStep, SimpleARMTask
from ..events import Flash, set_actor_pose
from ..language import number_word, ordinal
from ..sampling import Footprint, sample_placements
from ..scene import CUBE_HALF_SIZE, build_cube, build_target
from ...subgoal import Subgoal
from ...memory.language import read_instruction

COLORS = ("red", "green", "blue")
SWINGS = {"easy": (1, 3), "medium": (1, 2), "hard": (3, 3)}
TARGET_RADIUS = 0.04
FLASH_HOLD = 20


class SwingXtimesEnv(SimpleARMTask):
    task_name = "SwingXtimes"
    suite = "Counting"
    memory = "progress counter (swings done)"
    max_decisions = 24

    def build_scene(self):
        self.add_button()
        for c in COLORS:
            self.add_object(
                f"cube_{c}", "cube", build_cube(self.scene, f"cube_{c}", c), color=c, half_size=CUBE_HALF_SIZE
            )
        for side in ("right", "left"):
            self.add_object(
                f"target_{side}", "target", build_target(self.scene, f"target_{side}", TARGET_RADIUS, 0.005, "grey")
            )
            self.add_object(
                f"flash_{side}", "marker", build_target(self.scene, f"flash_{side}", TARGET_RADIUS, 0.005, "flash_red")
            )

    def initialize_task(self, rng, difficulty):
        n_cubes = 1 if difficulty == "easy" else 3
        lo, hi = SWINGS[difficulty]
        self.n_swings = int(rng.integers(lo, hi + 1))
        colors = list(rng.permutation(COLORS))[:n_cubes]
        self.target_color = colors[int(rng.integers(n_cubes))]
        self.cubes = [f"cube_{c}" for c in colors]
        placed = [self.place_button(rng)]
        for side, y in (("right", -0.2), ("left", 0.2)):
            xy = np.array([-0.1, y]) + rng.uniform(-0.06, 0.06, 2)
            set_actor_pose(self.objects[f"target_{side}"].entity, [xy[0], xy[1], 0.0])
            placed.append(Footprint(xy, radius=TARGET_RADIUS))
        feet = sample_placements(rng, [self._cube_proposal] * n_cubes, placed=placed, min_gap=0.02)
        for name, fp in zip(self.cubes, feet):
            self.place_on_table(name, fp.xy, fp.yaw)
        self.flashes = {
            s: Flash(self.objects[f"flash_{s}"].entity, self.objects[f"target_{s}"].entity, FLASH_HOLD, z_offset=0.0006)
            for s in ("right", "left")
        }
        self.entries = 0
        self._inside = {s: False for s in ("right", "left")}
        c, n = self.target_color, self.n_swings
        if n > 1:
            templates = [
                f"pick up the {c} cube, move it to the top of the right-side target, then move it to the top of "
                f"the left-side target, repeating this back-and-forth motion {number_word(n)} times, finally "
                f"press the button to stop",
                f"pick up the {c} cube, move it to the right-side target and then to the left-side target, "
                f"repeating this right-to-left swing motion {number_word(n)} times, then put down the cube and "
                f"press the button to stop",
            ]
        else:
            templates = [
                f"pick up the {c} cube, move it to the top of the right-side target, then put it down on the "
                f"left-side target, finally press the button to stop",
                f"pick up the {c} cube, move it to the right-side target and then put it down on the left-side "
                f"target, then press the button to stop",
            ]
        self.instruction = templates[int(rng.integers(len(templates)))]
        self.params = dict(n_swings=n, target_color=c, n_cubes=n_cubes)

    @staticmethod
    def _cube_proposal(rng):
        xy = np.array([-0.1, 0.0]) + rng.uniform(-0.23, 0.23, 2)
        return Footprint(xy, half=(CUBE_HALF_SIZE, CUBE_HALF_SIZE), yaw=float(rng.uniform(0, np.pi / 2)))

    # ---------------------------------------------------------------- per step
    def _over(self, side: str, radius: float = 0.03, max_z: float = 0.12) -> bool:
        cube = self.position(f"cube_{self.target_color}")
        d = np.linalg.norm(cube[:2] - self.position(f"target_{side}")[:2])
        return d < radius and cube[2] < max_z

    def on_tick(self, t):
        if not hasattr(self, "flashes"):
            return
        cube = f"cube_{self.target_color}"
        for side in ("right", "left"):
            if self.is_parked(self.objects[cube].entity):
                continue
            if not self._inside[side] and self._over(side):
                self._inside[side] = True
                self.entries += 1
            elif self._inside[side] and not self._over(side, 0.04, 0.3):
                self._inside[side] = False
            self.flashes[side].update(self, t, self._over(side))

    def extra_failure(self) -> str:
        if self.entries > 2 * self.n_swings:
            return "too many swings"
        return ""

    def build_plan(self):
        c, cube = self.target_color, f"cube_{self.target_color}"
        wrong_pick = lambda: any(self.picked(o) for o in self.cubes if o != cube)  # noqa: E731
        early_press = lambda: wrong_pick() or self.button_pressed("button")  # noqa: E731
        plan = [
            PlanStep(
                f"pick up the {c} cube",
                f"pick up the {c} cube at <>",
                "pick",
                success=lambda: self.picked(cube),
                failure=early_press,
                ground=(cube,),
            )
        ]
        for i in range(1, self.n_swings + 1):
            for side in ("right", "left"):
                plan.append(
                    PlanStep(
                        f"move to the top of the {side}-side target for the {ordinal(i)} time",
                        f"move to the top of the {side}-side target at <> for the {ordinal(i)} time",
                        "move_to",
                        success=lambda side=side: self._over(side),
                        failure=early_press,
                        ground=(f"target_{side}",),
                    )
                )
        plan.append(
            PlanStep(
                f"put the {c} cube on the table",
                f"put the {c} cube on the table",
                "put_down",
                success=lambda: self.dropped(cube),
                failure=early_press,
            )
        )
        plan.append(
            PlanStep(
                "press the button",
                "press the button at <>",
                "press",
                success=lambda: self.button_pressed("button"),
                failure=wrong_pick,
                ground=("button",),
            )
        )
        return plan

    def oracle_state(self):
        return {"swings_done": self.entries // 2, "zone_entries": self.entries, "n_swings": self.n_swings}

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        reading = read_instruction(instruction)
        color = reading.colors[0] if reading.colors else None
        n = reading.repetitions or 1
        targets = sorted(view.of_kind("target"), key=lambda o: o.pixel[1])  # image left = robot's right
        buttons = view.of_kind("button")
        cubes = view.of_kind("cube", color)
        guess_ord = ordinal(int(rng.integers(1, n + 1)))  # which repetition is history: guess it
        if view.holding == "cube" and len(targets) == 2:
            right, left = targets[0], targets[1]
            near = None
            if view.tcp_floor_pixel is not None:  # is the gripper above one of the targets now?
                fy, fx = view.tcp_floor_pixel
                dist = [np.hypot(fy - t.pixel[0], fx - t.pixel[1]) for t in targets]
                near = ("right", "left")[int(np.argmin(dist))] if min(dist) < 12 else None
            move_right = Subgoal(
                "move_to", f"move to the top of the right-side target at <> for the {guess_ord} time", (right.pixel,)
            )
            move_left = Subgoal(
                "move_to", f"move to the top of the left-side target at <> for the {guess_ord} time", (left.pixel,)
            )
            if near == "right":
                return move_left
            if near == "left":  # swing again or stop: the count is history
                put = Subgoal("put_down", f"put the {color} cube on the table")
                return [move_right, put][int(rng.integers(2))]
            return move_right
        if view.holding is None and cubes:
            pick = Subgoal("pick", f"pick up the {color} cube at <>", (cubes[0].pixel,))
            on_target = any(
                np.hypot(cubes[0].pixel[0] - t.pixel[0], cubes[0].pixel[1] - t.pixel[1]) < 15 for t in targets
            )
            if on_target and buttons:  # put down already, or never picked: cannot tell
                press = Subgoal("press", "press the button at <>", (buttons[0].pixel,))
                return [pick, press][int(rng.integers(2))]
            return pick
        if buttons:
            return Subgoal("press", "press the button at <>", (buttons[0].pixel,))
        return Subgoal("wait", "remain static")
