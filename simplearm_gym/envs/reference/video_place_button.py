"""VideoPlaceButton: put the cube on the target it was placed on right before (or after) the
button was pressed in the video.

**Task Description:**
A video plays at reset: the robot drops the cube onto one purple target, presses the button, drops
the cube onto a second target, and sets it back on the table, away from the targets; in hard two
targets then swap places while the arm holds still.  All targets look the same.  The robot must
place the cube of the instructed colour on the target where it was placed right before (or right
after) the press.

**Randomizations:**
- a hidden goal site (radius 6 cm) centred in (-0.1 +- 0.04, 0 +- 0.04): the video sets the cube
  down there, and cubes and targets keep out of it
- button at (0.1 +- 0.025, 0 +- 0.15)
- cubes: one (easy) or three (medium, hard), one per colour, in [-0.18, 0.18]^2; targets: three
  (easy) or four (medium, hard), radius 4 cm, in [-0.16, 0.16]^2; 1 cm apart
- the cube the video moves; which targets it is dropped on; "before" or "after", 50/50; in hard,
  the two targets that swap (50 steps, lanes 10 cm apart); one of four templates

**Success Conditions:**
- the instructed cube dropped within 5 cm of the target asked for
- fails when another cube is picked, or when the cube is dropped onto any other target

**Memory:**
an event-relative reference: the sequence of targets the cube was placed on in the video and where
the button press fell in it, with the targets followed through the swap.

**RoboMME differences:**
- cubes and targets are kept within 0.76 m of the robot's base (the square's far corners on the
  robot's right lie beyond a top-down grasp, where the video itself could not pick the cube);
- the optional extra placements are never performed there (``additional_place`` is false at every
  level), so "before" is always the first placement and "after" the second; the same here;
- the goal site is under the table in both, so it is not drawn here at all.
"""

from __future__ import annotations

import numpy as np

from ..base import ROBOT_BASE, CurrentView, PlanStep, SimpleARMTask
from ..events import SwapObjects, set_actor_pose
from ..sampling import Footprint, sample_placements
from ..scene import CUBE_HALF_SIZE, build_cube, build_target
from ...subgoal import Subgoal
from ...memory.language import read_instruction

COLORS = ("red", "blue", "green")
MAX_TARGETS = 4
TARGET_RADIUS = 0.04
SWAP_LENGTH, SWAP_HOLD = 50, 60
HOME_STEPS = 30
REACH = 0.76  # metres from the robot's base within which a top-down grasp on the table is feasible


def within_reach(rng: np.random.Generator, half: float) -> np.ndarray:
    """A point uniform in [-half, half]^2 that the gripper can reach down to the table (the far
    corners on the robot's right are beyond the arm pointing down)."""
    while True:
        xy = rng.uniform(-half, half, 2)
        if np.linalg.norm(xy - np.asarray(ROBOT_BASE[:2])) <= REACH:
            return xy


class PlacementVideoTask(SimpleARMTask):
    """Common part of VideoPlaceButton and VideoPlaceOrder: a video of placements onto look-alike
    targets and a button press, then "place the cube on the target ..."."""

    suite = "Reference"
    max_decisions = 10
    goal_spread = (0.04, 0.04)
    goal_radius = 0.06
    n_colors = {"easy": 1, "medium": 3, "hard": 3}
    n_targets = {"easy": 3, "medium": 4, "hard": 4}

    def build_scene(self):
        self.add_button()
        for c in COLORS:
            self.add_object(
                f"cube_{c}", "cube", build_cube(self.scene, f"cube_{c}", c), color=c, half_size=CUBE_HALF_SIZE
            )
        for k in range(MAX_TARGETS):
            self.add_object(f"target_{k}", "target", build_target(self.scene, f"target_{k}", TARGET_RADIUS, 0.005))

    def _place_scene(self, rng, difficulty):
        """The goal site, the button, the cubes and the targets, redrawn until all fit."""
        n_cubes, n_targets = self.n_colors[difficulty], self.n_targets[difficulty]
        colors = list(rng.permutation(COLORS))[:n_cubes]
        self.cubes = [f"cube_{c}" for c in colors]
        self.targets = [f"target_{k}" for k in range(n_targets)]
        while True:
            self.goal_xy = np.array([-0.1, 0.0]) + rng.uniform(-np.asarray(self.goal_spread), self.goal_spread)
            button = self.place_button(rng, centre=(0.1, 0.0), spread=(0.025, 0.15))
            placed = [Footprint(self.goal_xy, radius=self.goal_radius), button]
            try:
                cubes = sample_placements(rng, [self._cube_proposal] * n_cubes, placed=placed, min_gap=0.01, tries=400)
                targets = sample_placements(
                    rng, [self._target_proposal] * n_targets, placed=placed + cubes, min_gap=0.01, tries=400
                )
                break
            except RuntimeError:
                continue
        for name, fp in zip(self.cubes, cubes):
            self.place_on_table(name, fp.xy, fp.yaw)
        for name, fp in zip(self.targets, targets):
            set_actor_pose(self.objects[name].entity, [fp.xy[0], fp.xy[1], 0.0])
        self.cube = self.cubes[int(rng.integers(n_cubes))]
        self.color = self.objects[self.cube].color
        self.swap = difficulty == "hard"

    @staticmethod
    def _cube_proposal(rng):
        return Footprint(
            within_reach(rng, 0.18), half=(CUBE_HALF_SIZE, CUBE_HALF_SIZE), yaw=float(rng.uniform(0, np.pi / 2))
        )

    @staticmethod
    def _target_proposal(rng):
        return Footprint(within_reach(rng, 0.16), radius=TARGET_RADIUS)

    # ---------------------------------------------------------------- demonstration
    def video_placements(self) -> list[str]:
        """The targets the video drops the cube on, in order."""
        raise NotImplementedError

    def press_after(self) -> int:
        """How many placements come before the video's button press."""
        raise NotImplementedError

    def demonstration(self):
        script = []
        for k, target in enumerate(self.video_placements()):
            if k == self.press_after():
                script.append((self.demo_step("press", "press the button at <>", "button"), True))
            script += [
                (self.demo_step("pick", "pick up the cube at <>", self.cube), True),
                (self.demo_step("place", "drop the cube onto target at <>", target), True),
            ]
        if self.press_after() == len(self.video_placements()):
            script.append((self.demo_step("press", "press the button at <>", "button"), True))
        script += [
            (self.demo_step("pick", "pick up the cube at <>", self.cube), True),
            (self._set_down_at_goal, True),
            (self.demo_hold_at([0.0, 0.0, 0.2], 20), True),
            (self._swap_hold, True),
        ]
        return script

    def _set_down_at_goal(self, executor):
        """``drop the cube onto table``: the hidden goal site is a place, not an object to point at."""
        from ...control.skills import HOVER, Grip, Move, pose

        held = self.held_object()
        if held is None:
            return
        tcp = self.tcp_pose()
        z = executor.skills._release_height(held)
        (x, y), q = self.goal_xy, tcp[3:]
        for seg in (
            Move(pose([x, y, max(z + HOVER, tcp[2])], q), 14),
            Move(pose([x, y, z], q), 8, straight=True),
            Grip(False, 4),
            Move(pose([x, y, z + HOVER], q), 8, straight=True),
        ):
            if executor.run_segment(seg) is False:
                return

    def _swap_hold(self, executor):
        if self.swap:
            start = self.clock + 1
            self.events.append(SwapObjects(start, start + SWAP_LENGTH, choose_pair=self._swap_pair, lane_offset=0.10))
        executor.idle(SWAP_HOLD)

    def _swap_pair(self, task):
        i, j = self.rng.permutation(len(self.targets))[:2]
        return self.objects[self.targets[i]].entity, self.objects[self.targets[j]].entity

    def after_demonstration(self):
        self.reset_robot()  # unrecorded: back to the home pose
        for _ in range(HOME_STEPS):
            self.tick(physics=False)

    # ---------------------------------------------------------------- judging
    def correct_target(self) -> str:
        raise NotImplementedError

    def build_plan(self):
        goal = self.correct_target()
        wrong_pick = lambda: any(self.picked(c) for c in self.cubes if c != self.cube)  # noqa: E731
        wrong_drop = lambda: (  # noqa: E731
            wrong_pick() or any(self.dropped_onto(self.cube, t) for t in self.targets if t != goal)
        )
        return [
            PlanStep(
                "pick up the cube",
                "pick up the cube at <>",
                "pick",
                success=lambda: self.picked(self.cube),
                failure=wrong_pick,
                ground=(self.cube,),
            ),
            PlanStep(
                "place the cube onto the correct target",
                "place the cube onto the correct target at <>",
                "place",
                success=lambda: self.dropped_onto(self.cube, goal),
                failure=wrong_drop,
                ground=(goal,),
            ),
        ]

    def oracle_state(self):
        return {
            "correct_target_xy": self.position(self.correct_target())[:2].round(4).tolist(),
            "placements": [self.position(t)[:2].round(4).tolist() for t in self.video_placements()],
            "target_positions": {t: self.position(t)[:2].round(4).tolist() for t in self.targets},
        }

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        colors = read_instruction(instruction).colors
        color = colors[0] if colors else None
        targets = view.of_kind("target")
        if view.holding == "cube":
            if not targets:
                return Subgoal("wait", "remain static")
            pick = targets[int(rng.integers(len(targets)))]  # which one it was placed on: history
            return Subgoal("place", "place the cube onto the correct target at <>", (pick.pixel,))
        cubes = view.of_kind("cube", color)
        if cubes:
            return Subgoal("pick", "pick up the cube at <>", (cubes[0].pixel,))
        return Subgoal("wait", "remain static")


class VideoPlaceButtonEnv(PlacementVideoTask):
    task_name = "VideoPlaceButton"
    memory = "event-relative reference: the placement right before or after the button press"

    def initialize_task(self, rng, difficulty):
        self._place_scene(rng, difficulty)
        self.order = [self.targets[k] for k in rng.permutation(len(self.targets))[:2]]
        self.when = "before" if rng.random() < 0.5 else "after"
        c, w = self.color, self.when
        last = "last placed before" if w == "before" else "first placed after"
        templates = [
            f"watch the video carefully, then place the {c} cube on the target right {w} the button was pressed",
            f"watch the video carefully, and place the {c} cube on the target where it was placed "
            f"immediately {w} the button was pressed",
            f"watch the video carefully, then place the {c} cube on the target where it was previously "
            f"placed {w} the button was pressed",
            f"watch the video carefully, then place the {c} cube on the target where it was {last} "
            f"the button was pressed",
        ]
        self.instruction = templates[int(rng.integers(len(templates)))]
        self.params = dict(color=c, when=w, n_targets=len(self.targets), n_cubes=len(self.cubes), swap=self.swap)

    def video_placements(self):
        return self.order

    def press_after(self):
        return 1

    def correct_target(self):
        return self.order[0] if self.when == "before" else self.order[1]
