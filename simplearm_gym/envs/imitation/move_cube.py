"""MoveCube: move the cube to the target in the same manner as the video did.

**Task Description:**
A video plays at reset: the robot moves a red cube onto a purple target in one of three manners:
it hooks the cube along with a long peg, pushes it with the closed gripper, or picks it up and puts
it down on the target.  Then the scene is laid out again (peg, cube and target all move), so nothing
in the agent's first frame shows which manner was used.  The robot must move the cube to the target
the same way.  Each manner is physically possible in the new layout.

**Randomizations:**
- the peg: one salmon peg of two 10 cm links (2 cm square), yaw in [-45, 45] deg, at (0, +-0.2) with
  +-5 cm of jitter in x and y
- the target: purple, radius 4 cm, in [-0.11, 0.11]^2
- the cube: red, within +-3 cm of a point in [-0.1, 0.1]^2 that lies more than 10 cm from the target
- a second, independent layout of all three, laid out after the video
- the manner: uniform over hooking with the peg, pushing with the gripper, picking and placing

**Success Conditions:**
- hook: the peg picked up, then the cube within 4.8 cm of the target with the gripper open (the peg
  let go); fails if the cube is picked or reaches the target before the peg is picked
- push: the cube within 4.8 cm of the target with the gripper open; fails if the cube or the peg is
  picked
- pick and place: the cube picked, then dropped within 5 cm of the target; fails if the peg is
  picked or the cube reaches the target before it is picked

**Memory:**
a procedure (the manner of moving): parsed from what the demonstration's gripper did (what it
closed on, and how the cube moved) and used to constrain the proposal's verb.

**RoboMME differences:**
difficulty is unused there and here; the manner is uniform at every level.
"""

from __future__ import annotations

import numpy as np

from ..base import CurrentView, PlanStep, SimpleARMTask
from ..events import set_actor_pose
from ..sampling import Footprint, sample_placements
from ..scene import CUBE_HALF_SIZE, build_cube, build_peg, build_target
from ...subgoal import Subgoal

MANNERS = ("peg_push", "gripper_push", "grasp_putdown")
PEG_LINK = 0.10
PEG_COLOR = (0xEC / 255, 0x73 / 255, 0x57 / 255)
TARGET_RADIUS = 0.04
AT_GOAL = 0.048
HOLD = {"peg_push": 30, "gripper_push": 60, "grasp_putdown": 60}
HOME_STEPS = 30


class MoveCubeEnv(SimpleARMTask):
    task_name = "MoveCube"
    suite = "Imitation"
    memory = "procedure: the manner of moving shown in the video"
    max_decisions = 10

    def build_scene(self):
        self.add_object(
            "peg",
            "peg",
            build_peg(self.scene, "peg", PEG_LINK, 0.02, PEG_COLOR, PEG_COLOR),
            half_size=0.01,
            link_length=PEG_LINK,
        )
        self.add_object("cube", "cube", build_cube(self.scene, "cube", "red"), color="red", half_size=CUBE_HALF_SIZE)
        self.add_object("goal", "target", build_target(self.scene, "goal", TARGET_RADIUS, 0.005))

    def initialize_task(self, rng, difficulty):
        self.manner = MANNERS[int(rng.integers(3))]
        self.layouts = [self._draw_layout(rng), self._draw_layout(rng)]
        self._lay_out(self.layouts[0])
        templates = [
            "watch the video carefully, then move the cube to the target in the same manner as before",
            "watch the video carefully, then move the cube to the target in the same manner shown in the video",
        ]
        self.instruction = templates[int(rng.integers(2))]
        self.params = dict(manner=self.manner)

    @staticmethod
    def _draw_layout(rng) -> dict:
        """Peg, target and cube poses that keep apart (redrawn until they do)."""
        while True:
            side = 1.0 if rng.random() < 0.5 else -1.0
            peg_xy = np.array([0.0, 0.2 * side]) + rng.uniform(-0.05, 0.05, 2)
            peg_yaw = float(np.deg2rad(rng.uniform(-45, 45)))
            goal_xy = rng.uniform(-0.11, 0.11, 2)
            centre = rng.uniform(-0.1, 0.1, 2)
            if np.linalg.norm(centre - goal_xy) <= 0.10:
                continue
            cube_xy = centre + rng.uniform(-0.03, 0.03, 2)
            peg = Footprint(peg_xy, half=(PEG_LINK, 0.01), yaw=peg_yaw)
            try:
                sample_placements(
                    rng,
                    [
                        lambda r: Footprint(goal_xy, radius=TARGET_RADIUS),
                        lambda r: Footprint(cube_xy, half=(CUBE_HALF_SIZE,) * 2),
                    ],
                    placed=[peg],
                    min_gap=0.02,
                    tries=1,
                )
            except RuntimeError:
                continue
            return dict(peg=(peg_xy, peg_yaw), goal=goal_xy, cube=(cube_xy, float(rng.uniform(0, np.pi / 2))))

    def _lay_out(self, layout):
        (px, pyaw), goal, (cxy, cyaw) = layout["peg"], layout["goal"], layout["cube"]
        set_actor_pose(self.objects["peg"].entity, [px[0], px[1], 0.01], [np.cos(pyaw / 2), 0, 0, np.sin(pyaw / 2)])
        set_actor_pose(self.objects["goal"].entity, [goal[0], goal[1], 0.0])
        self.place_on_table("cube", cxy, cyaw)

    # ---------------------------------------------------------------- demonstration
    def demonstration(self):
        steps = {
            "peg_push": [
                ("pick", "Pick up the peg at <>", ("peg_tail",)),
                ("hook", "Hook the cube at <> to the target at <> with the peg", ("cube", "goal")),
            ],
            "gripper_push": [
                ("push", "Close the gripper and push the cube at <> to the target at <>", ("cube", "goal"))
            ],
            "grasp_putdown": [
                ("pick", "Pick up the cube at <>", ("cube",)),
                ("place", "place the cube onto the target at <>", ("goal",)),
            ],
        }[self.manner]
        script = [(self.demo_step(verb, phrase, *names), True) for verb, phrase, names in steps]
        return script + [(lambda ex: ex.idle(HOLD[self.manner]), True)]

    def ground_point(self, name, frame):
        if name == "peg_tail":  # the tail link's pixels: the demonstration grasps the peg there
            c = self.link_centroid("peg_tail", frame["_segmentation"])
            if c is None:
                c = self.project(self.peg_end_centre("peg", "tail"), frame["front_extrinsic"], frame["front_intrinsic"])
            return c
        return super().ground_point(name, frame)

    def after_demonstration(self):
        self.reset_robot()  # unrecorded: home, and the scene laid out again
        if self.kinematic_grasp is not None:
            self.kinematic_grasp = None
        self._lay_out(self.layouts[1])
        for _ in range(HOME_STEPS):
            self.tick(physics=False)

    # ---------------------------------------------------------------- judging
    def cube_at_goal(self) -> bool:
        return float(np.linalg.norm(self.position("cube")[:2] - self.position("goal")[:2])) <= AT_GOAL

    def gripper_open(self) -> bool:
        q = self.qpos()
        return bool(q[7] > 0.02 and q[8] > 0.02)

    def peg_picked(self) -> bool:
        return self.is_grasped("peg") and float(self.position("peg")[2]) > 0.03

    def build_plan(self):
        cube_picked = lambda: self.picked("cube")  # noqa: E731
        if self.manner == "peg_push":
            return [
                PlanStep(
                    "Pick up the peg",
                    "Pick up the peg at <>",
                    "pick",
                    success=self.peg_picked,
                    failure=lambda: cube_picked() or self.cube_at_goal(),
                    ground=("peg_tail",),
                ),
                PlanStep(
                    "Hook the cube to the target with the peg",
                    "Hook the cube at <> to the target at <> with the peg",
                    "hook",
                    success=lambda: self.cube_at_goal() and self.gripper_open(),
                    ground=("cube", "goal"),
                ),
            ]
        if self.manner == "gripper_push":
            return [
                PlanStep(
                    "Close the gripper and push the cube to the target",
                    "Close the gripper and push the cube at <> to the target at <>",
                    "push",
                    success=lambda: self.cube_at_goal() and self.gripper_open(),
                    failure=lambda: cube_picked() or self.peg_picked(),
                    ground=("cube", "goal"),
                )
            ]
        return [
            PlanStep(
                "Pick up the cube",
                "Pick up the cube at <>",
                "pick",
                success=cube_picked,
                failure=lambda: self.peg_picked() or self.cube_at_goal(),
                ground=("cube",),
            ),
            PlanStep(
                "place the cube onto the target",
                "place the cube onto the target at <>",
                "place",
                success=lambda: self.dropped_onto("cube", "goal"),
                failure=self.peg_picked,
                ground=("goal",),
            ),
        ]

    def oracle_state(self):
        return {"manner": self.manner}

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        cubes, goals, pegs = view.of_kind("cube"), view.of_kind("target"), view.of_kind("peg")
        if view.holding == "cube" and goals:
            return Subgoal("place", "place the cube onto the target at <>", (goals[0].pixel,))
        if view.holding == "peg" and cubes and goals:
            return Subgoal(
                "hook", "Hook the cube at <> to the target at <> with the peg", (cubes[0].pixel, goals[0].pixel)
            )
        options = []  # the manner is history: each is a fair guess from the view
        if pegs:
            options.append(Subgoal("pick", "Pick up the peg at <>", (pegs[0].pixel,)))
        if cubes and goals:
            options.append(
                Subgoal(
                    "push",
                    "Close the gripper and push the cube at <> to the target at <>",
                    (cubes[0].pixel, goals[0].pixel),
                )
            )
        if cubes:
            options.append(Subgoal("pick", "Pick up the cube at <>", (cubes[0].pixel,)))
        if not options:
            return Subgoal("wait", "remain static")
        return options[int(rng.integers(len(options)))]
