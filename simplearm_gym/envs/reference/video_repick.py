"""VideoRepick: pick up again, N times, the cube the video picked up, then press the button.

**Task Description:**
A video plays at reset: the robot picks one cube up, sets it back down about where it was, and
moves away; in easy and medium the three cubes all have one colour and then pairs of them swap
places (50 steps each) while the arm holds still.  In hard there are fifteen cubes, five of each
colour, and no swaps.  The robot must then pick up and put down that same cube N times and finally
press the button.

**Randomizations:**
- button at (-0.2 +- 0.05, 0 +- 0.05)
- easy, medium: three cubes of one random colour in a triangle (-0.05, -0.1), (-0.05, 0.1), (0.1, 0)
  or a line (0, -0.15), (0, 0.15), (0, 0), the layout turned about the origin by an angle uniform in
  [0, 2 pi), each cube within +-5 cm of its point
- hard: fifteen cubes, five each of red, blue, green, in x in [-0.28, 0.08], y in [-0.23, 0.23],
  2 cm apart
- the cube the video picks; N in {1, 2, 3}; swaps: easy 1-2, medium 2-3, hard 0 (swap 1 is of that
  cube and its nearest neighbour, later swaps start from the other cubes in turn, each with its
  nearest neighbour when it starts, along lanes 7 cm apart); one of the templates for N

**Success Conditions:**
- N cycles of the video's cube picked (lifted above 5 cm) and put down (resting, released), then the
  button pressed
- fails when another cube is picked or the button is pressed during the cycles, or when any cube is
  picked once the cycles are done

**Memory:**
the entity the demonstration handled, followed through the swaps among look-alikes; a progress
counter of the repetitions done.

**RoboMME defects fixed:**
- an early press failed only between 50 and 500 steps into the phase, through shared timers (9);
  here any press before the cycles are done fails;
- the layout rotation passed degrees to a function that expects radians (7); here the angle is
  drawn in radians over the full turn, which is what that code does in effect.
"""

from __future__ import annotations

import numpy as np

from ..base import CurrentView, PlanStep, SimpleARMTask
from ..events import SwapObjects
from ..language import number_word, ordinal
from ..sampling import Footprint, sample_placements
from ..scene import CUBE_HALF_SIZE, build_cube
from ...subgoal import Subgoal

COLORS = ("red", "blue", "green")
PER_COLOR = 5
SWAPS = {"easy": (1, 2), "medium": (2, 3), "hard": (0, 0)}
SWAP_LENGTH = 50
HOME_STEPS = 30


def rotated_layout(rng: np.random.Generator) -> list[np.ndarray]:
    """Three points in a triangle or a line, turned about the origin by a uniform angle."""
    if rng.random() < 0.5:
        points = [(-0.05, -0.1), (-0.05, 0.1), (0.1, 0.0)]
    else:
        points = [(0.0, -0.15), (0.0, 0.15), (0.0, 0.0)]
    a = rng.uniform(0, 2 * np.pi)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return [rot @ np.asarray(p) for p in points]


class VideoRepickEnv(SimpleARMTask):
    task_name = "VideoRepick"
    suite = "Reference"
    memory = "the entity handled in the video (through swaps), plus a repetition counter"
    max_decisions = 16

    def build_scene(self):
        self.add_button()
        for c in COLORS:
            for i in range(PER_COLOR):
                name = f"cube_{c}_{i}"
                self.add_object(name, "cube", build_cube(self.scene, name, c), color=c, half_size=CUBE_HALF_SIZE)

    def initialize_task(self, rng, difficulty):
        self.n_repeats = int(rng.integers(1, 4))
        lo, hi = SWAPS[difficulty]
        self.n_swaps = int(rng.integers(lo, hi + 1))
        button = self.place_button(rng, spread=(0.05, 0.05))
        if difficulty == "hard":
            self.cubes = [f"cube_{c}_{i}" for i in range(PER_COLOR) for c in COLORS]
            feet = sample_placements(rng, [self._scatter] * len(self.cubes), placed=[button], min_gap=0.02)
        else:
            color = COLORS[int(rng.integers(3))]
            self.cubes = [f"cube_{color}_{i}" for i in range(3)]
            while True:  # jitter each layout point; redraw the layout until the three fit
                layout = rotated_layout(rng)
                try:
                    feet = sample_placements(rng, [self._jitter(p) for p in layout], placed=[button], min_gap=0.02)
                    break
                except RuntimeError:
                    continue
        for name, fp in zip(self.cubes, feet):
            self.place_on_table(name, fp.xy, fp.yaw)
        self.target = self.cubes[int(rng.integers(len(self.cubes)))]
        self._swap_starts: list[str] = []
        n = self.n_repeats
        if n > 1:
            word = number_word(n)
            counted = "twice" if n == 2 else f"{word} times"
            templates = [
                f"watch the video carefully, then repeatedly pick up and put down the same block that was previously "
                f"picked up for {word} times, finally put it down and press the button to stop",
                f"watch the video carefully, then pick up the same cube that was previously picked up {counted}, "
                f"and finally press the button to stop",
                f"watch the video carefully, identify the cube that was picked up, then pick up and place down the "
                f"same cube {counted}, finally press the button to stop",
            ]
        else:
            templates = [
                "watch the video carefully, then pick up the same block that was previously picked up again, "
                "finally put it down and press the button to stop",
                "watch the video carefully, then pick up the same cube that was previously picked up again, "
                "finally press the button to stop",
            ]
        self.instruction = templates[int(rng.integers(len(templates)))]
        self.params = dict(
            n_repeats=n, n_swaps=self.n_swaps, n_cubes=len(self.cubes), target_color=self.objects[self.target].color
        )

    @staticmethod
    def _scatter(rng):
        xy = np.array([-0.1, 0.0]) + rng.uniform([-0.18, -0.23], [0.18, 0.23])
        return Footprint(xy, half=(CUBE_HALF_SIZE, CUBE_HALF_SIZE), yaw=float(rng.uniform(0, np.pi / 2)))

    @staticmethod
    def _jitter(point):
        def propose(rng):
            xy = np.asarray(point) + rng.uniform(-0.05, 0.05, 2)
            return Footprint(xy, half=(CUBE_HALF_SIZE, CUBE_HALF_SIZE), yaw=float(rng.uniform(0, np.pi / 2)))

        return propose

    # ---------------------------------------------------------------- demonstration
    def demonstration(self):
        script = [
            (self.demo_step("pick", "pick up the cube at <>", self.target), True),
            (self.demo_step("put_down", "drop the cube on the table"), True),
        ]
        if self.n_swaps:
            script.append((self.demo_hold_at([0.0, 0.0, 0.2], 20), True))
            script += [(self._swap(j), True) for j in range(self.n_swaps)]
        return script

    def _swap(self, j: int):
        def run(executor):
            start = self.clock + 1
            self.events.append(
                SwapObjects(start, start + SWAP_LENGTH, choose_pair=self._swap_chooser(j), lane_offset=0.07)
            )
            executor.idle(SWAP_LENGTH + 1)

        return run

    def _swap_chooser(self, j: int):
        def choose(task):
            if j == 0:
                first = self.target
            else:  # later swaps start from the other cubes, in turn
                others = [c for c in self.cubes if c != self.target and c not in self._swap_starts]
                others = others or [c for c in self.cubes if c != self.target]
                first = others[int(self.rng.integers(len(others)))]
            self._swap_starts.append(first)
            p = self.position(first)[:2]
            partner = min((c for c in self.cubes if c != first), key=lambda c: np.linalg.norm(self.position(c)[:2] - p))
            return self.objects[first].entity, self.objects[partner].entity

        return choose

    def after_demonstration(self):
        self.reset_robot()  # unrecorded: back to the home pose
        for _ in range(HOME_STEPS):
            self.tick(physics=False)

    # ---------------------------------------------------------------- judging
    def build_plan(self):
        wrong = lambda: any(self.picked(c) for c in self.cubes if c != self.target)  # noqa: E731
        early = lambda: wrong() or self.button_pressed("button")  # noqa: E731
        plan = []
        for i in range(1, self.n_repeats + 1):
            plan.append(
                PlanStep(
                    f"pick up the correct cube for the {ordinal(i)} time",
                    f"pick up the correct cube at <> for the {ordinal(i)} time",
                    "pick",
                    success=lambda: self.picked(self.target),
                    failure=early,
                    ground=(self.target,),
                )
            )
            plan.append(
                PlanStep(
                    "put it down", "put it down", "put_down", success=lambda: self.dropped(self.target), failure=early
                )
            )
        plan.append(
            PlanStep(
                "press the button to finish",
                "press the button at <> to finish",
                "press",
                success=lambda: self.button_pressed("button"),
                failure=lambda: any(self.picked(c) for c in self.cubes),
                ground=("button",),
            )
        )
        return plan

    def oracle_state(self):
        done = sum(step.verb == "put_down" for step in self.plan[: self.stage])
        return {
            "target_xy": self.position(self.target)[:2].round(4).tolist(),
            "repicks_done": done,
            "n_repeats": self.n_repeats,
        }

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        if view.holding == "cube":
            return Subgoal("put_down", "put it down")
        cubes, buttons = view.of_kind("cube"), view.of_kind("button")
        options = []
        if cubes:  # which cube the video picked, and which repetition this is: history
            cube = cubes[int(rng.integers(len(cubes)))]
            options.append(
                Subgoal(
                    "pick",
                    f"pick up the correct cube at <> for the {ordinal(int(rng.integers(1, 4)))} time",
                    (cube.pixel,),
                )
            )
        if buttons:
            options.append(Subgoal("press", "press the button at <> to finish", (buttons[0].pixel,)))
        if not options:
            return Subgoal("wait", "remain static")
        return options[int(rng.integers(len(options)))]
