"""StopCube: press the button just as the sliding cube reaches the target for the k-th time.

**Task Description:**
A cube slides back and forth through a purple target, five passes in all.  The robot must get ready
over the button and press it while the cube is on the target on its k-th visit; the press freezes
the cube where it is.  Every pass looks the same, so the press has to be timed from a count of the
visits seen so far.

**Randomizations:**
- button at (-0.2 +- 0.05, 0 +- 0.2); purple target (radius 3.6 cm, 1 cm thick) centred uniformly
  in [-0.1, 0.1]^2
- the cube: uniformly random RGB, kinematic and visual only, half sunk into the table (z = 0.01)
- its path: a 60 cm segment through the target centre along the y axis turned by U[-30, 30] deg,
  starting from a random end; one pass takes M in {60, 80, 120} steps with smoothstep easing, so the
  k-th visit is at step M(k - 1/2)
- k in {2, 3, 4, 5}; one of two instruction templates; difficulty draws from the same distribution

**Success Conditions:**
- the button is pressed while the cube is within 6 cm of the target centre, at a step within
  [M(k-1), Mk] (the k-th pass): about M/15 steps either side of M(k - 1/2)
- fails when the button is pressed with the cube farther than 6 cm, when the press falls in another
  pass, or when step Mk passes without a press

**Memory:**
a progress counter of the cube's visits to the target, and the timing of the next one.

**RoboMME differences:**
- RoboMME's "remain static" waits for checkpoints computed from the hidden press time, so repeating
  it and then pressing succeeds without counting.  Here "remain static"
  holds for a fixed time (or "for N steps" where the subgoal says so) and never reads the answer;
  the privileged oracle instead times its press by the clock ("press ... at step T").
- Difficulty is unused, as in RoboMME (section 17.2): StopCube has one distribution.
"""

from __future__ import annotations

import numpy as np
import sapien

from ..base import CurrentView, PlanStep, SimpleARMTask
from ..events import set_actor_pose, smoothstep
from ..language import ordinal
from ..scene import build_cube, build_target
from ...memory.language import read_instruction

MOVE_INTERVALS = (60, 80, 120)
STOP_VISITS = (2, 3, 4, 5)
PASSES = 5
PATH_LENGTH = 0.60
TARGET_RADIUS = 0.036
STOP_RADIUS = 0.06
CUBE_Z = 0.01  # half sunk into the table
NEAR_TARGET_PX = 12


class StopCubeEnv(SimpleARMTask):
    task_name = "StopCube"
    suite = "Counting"
    memory = "progress counter (visits of the cube to the target) and their timing"
    max_decisions = 80
    max_steps = 1300

    def build_scene(self):
        self.add_button()
        self.add_object("target", "target", build_target(self.scene, "target", TARGET_RADIUS, 0.01, "purple"))
        cube = build_cube(self.scene, "cube", (0.5, 0.5, 0.5), body_type="kinematic", collision=False)
        self.add_object("cube", "cube", cube, rest_z=CUBE_Z)

    def initialize_task(self, rng, difficulty):
        self.place_button(rng)
        txy = rng.uniform(-0.1, 0.1, 2)
        set_actor_pose(self.objects["target"].entity, [txy[0], txy[1], 0.0])
        turn = np.deg2rad(rng.uniform(-30, 30))
        axis = np.array([-np.sin(turn), np.cos(turn)])  # the y axis turned by `turn`
        if rng.integers(2):
            axis = -axis
        self.path = (txy - axis * PATH_LENGTH / 2, txy + axis * PATH_LENGTH / 2)
        self.interval = int(rng.choice(MOVE_INTERVALS))
        self.stop_visit = int(rng.choice(STOP_VISITS))
        color = rng.uniform(0, 1, 3)
        self._paint_cube(color)
        self.pressed_at: int | None = None
        self.stopped_at: int | None = None
        self.frozen = False
        self._place_cube(0)
        k = self.stop_visit
        templates = [
            f"press the button to stop the cube just as it reaches the target for the {ordinal(k)} time",
            f"press the button to stop the cube exactly at the target on its {ordinal(k)} visit",
        ]
        self.instruction = templates[int(rng.integers(len(templates)))]
        self.params = dict(
            move_interval=self.interval,
            stop_visit=k,
            cube_color=np.round(color, 3).tolist(),
            visit_step=self.visit_step(k),
        )

    def _paint_cube(self, rgb) -> None:
        for obj in self.objects["cube"].entity._objs:
            body = obj.find_component_by_type(sapien.render.RenderBodyComponent)
            for shape in body.render_shapes:
                shape.material.set_base_color([*map(float, rgb), 1.0])

    def visit_step(self, k: int) -> int:
        """The step at which the cube crosses the target centre for the k-th time."""
        return int(round(self.interval * (k - 0.5)))

    def cube_xy(self, t: int) -> np.ndarray:
        a, b = self.path
        n, rem = divmod(min(t, PASSES * self.interval), self.interval)
        if n >= PASSES:
            n, rem = PASSES - 1, self.interval
        s = smoothstep(rem / self.interval)
        start, end = (a, b) if n % 2 == 0 else (b, a)
        return start + s * (end - start)

    def _place_cube(self, t: int) -> None:
        xy = self.cube_xy(t)
        set_actor_pose(self.objects["cube"].entity, [xy[0], xy[1], CUBE_Z])

    # ---------------------------------------------------------------- per step
    def on_tick(self, t):
        if not hasattr(self, "path"):
            return
        if not self.frozen and self.button_pressed("button"):
            self.frozen = True  # the press freezes the cube where it is
            self.pressed_at = t
            if self.cube_distance() <= STOP_RADIUS:
                self.stopped_at = t
        if not self.frozen:
            self._place_cube(t)

    def cube_distance(self) -> float:
        return float(np.linalg.norm(self.position("cube")[:2] - self.position("target")[:2]))

    def extra_failure(self) -> str:
        if self.pressed_at is not None and self.stopped_at is None:
            return "the button was pressed while the cube was away from the target"
        if self.stopped_at is not None and not self._right_pass(self.stopped_at):
            return f"stopped on the wrong visit (step {self.stopped_at})"
        if self.pressed_at is None and self.clock > self.interval * self.stop_visit:
            return "the requested visit passed without a press"
        return ""

    def _right_pass(self, t: int) -> bool:
        return self.interval * (self.stop_visit - 1) <= t <= self.interval * self.stop_visit

    def build_plan(self):
        T = self.visit_step(self.stop_visit)
        return [
            PlanStep(
                "move to the top of the button to prepare",
                "move to the top of the button at <> to prepare",
                "move_to",
                success=self._ready,
                ground=("button",),
            ),
            PlanStep(
                "press the button to stop the cube on the target",
                f"press the button at <> to stop the cube on the target at step {T}",
                "press",
                success=lambda: self.stopped_at is not None and self._right_pass(self.stopped_at),
                ground=("button",),
            ),
        ]

    def _ready(self) -> bool:
        tcp = self.tcp_pose()
        return bool(np.linalg.norm(tcp[:2] - self.position("button")[:2]) < 0.03 and tcp[2] < 0.2)

    def visits_done(self) -> int:
        """Crossings of the target centre so far (frozen: up to the press)."""
        t = self.pressed_at if self.frozen else self.clock
        return int(min(PASSES, np.floor(t / self.interval + 0.5)))

    def oracle_state(self):
        T, w = self.visit_step(self.stop_visit), self.interval / 15
        return {
            "visits_done": self.visits_done(),
            "stop_visit": self.stop_visit,
            "move_interval": self.interval,
            "press_window": [T - w, T + w],
            "pressed_at": self.pressed_at,
        }

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator):
        from ...subgoal import Subgoal

        buttons, targets, cubes = view.of_kind("button"), view.of_kind("target"), view.of_kind("cube")
        if not buttons:
            return Subgoal("wait", "remain static")
        button = buttons[0]
        over = (
            view.tcp_floor_pixel is not None
            and view.tcp_height < 0.2
            and np.hypot(*np.subtract(view.tcp_floor_pixel, button.pixel)) < 10
        )
        if not over:
            return Subgoal("move_to", "move to the top of the button at <> to prepare", (button.pixel,))
        on_target = bool(
            targets and cubes and np.hypot(*np.subtract(cubes[0].pixel, targets[0].pixel)) < NEAR_TARGET_PX
        )
        press = Subgoal("press", "press the button at <> to stop the cube on the target", (button.pixel,))
        if on_target and read_instruction(instruction).ordinal is not None:  # which visit: history
            return [press, Subgoal("wait", "remain static")][int(rng.integers(2))]
        return Subgoal("wait", "remain static")
