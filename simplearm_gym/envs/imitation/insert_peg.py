"""InsertPeg: grasp the same end of the same peg as the video did and insert it from the same side.

**Task Description:**
Three identical two-coloured pegs lie on the table beside a box with a square hole (a tube that
runs roughly along world y).  A video plays at reset: the robot grasps one peg by one end, lifts
it, and slides its other end into the tube from one side of the box.  The pegs are then put back
exactly where they started.  The robot must grasp the same peg by the same end and insert it from
the same side.

**Randomizations:**
- the box: centre (U[-0.1, 0.1], U[-0.1, 0.1], 0.04), yaw 90 deg + U[-20, 20] deg (its tube runs
  along its local x axis)
- three pegs (two 5 x 2 x 2 cm links, 10 cm in all), each at x in [-0.2, 0.2], y in [-0.3, 0.3],
  yaw U[-45, 45] deg, 6 cm clear of the box and 4 cm clear of each other (centres more than 7.5 cm
  apart)
- one head colour per seed, shared by the pegs: a fully saturated hue in [60, 170] or [240, 350]
  degrees; the tail is its complement (1 - rgb), whose hue is the head's + 180 degrees, so it lies in
  the other band.  Rendered, both measure OpenCV H 33-87 or 120-167 at S 230-255: far from the
  table's orange (H 6-16, S ~160) and the box's light orange (H 19, S 60), so perception tells a
  peg end from the table and the box, and the two ends from each other
- the active peg (one of the three), the grasped end (head or tail; the other end is inserted), the
  side (left = +y, right = -y); one of two instruction templates

**Success Conditions:**
- pick: the grasped link of the active peg is the demonstrated one (the link nearer the TCP) and is
  above z = 0.1; fails when the other end is lifted that way, or any other peg is picked
- insert: the free link's centre within 5 cm of the box centre and nearer to it than the grasped
  link, with the TCP on the demonstrated side (TCP y > box y for left, < for right); fails when the
  grasped end goes in instead, the peg goes in from the other side, or another peg is picked
- success 3 steps after a correct insertion was first seen

**Memory:**
an imitated procedure: which of three look-alike pegs the video grasped (its place, since the pegs
go back where they were), which end (the two ends differ in colour) and from which side of the box
it was inserted.

**RoboMME defects fixed / differences:**
- RoboMME always uses pegs[0]: a random index is drawn and then overwritten (17.8); here the active
  peg is drawn at random among the three;
- difficulty is read and unused there (17.2); the same here, since the task has one level of
  difficulty by design;
- the head colour is drawn from hue bands clear of the table and the box (see above), rather than
  from any RGB, so that the grasped end's colour can be seen;
- placements the arm cannot reach are redrawn: a peg with an end more than 0.76 m (horizontally)
  from the robot base (the corners of x in [-0.2, 0.2], y in [-0.3, 0.3] lie up to 0.84 m away),
  and a box with a pre-insertion pose (20 cm out along the axis) beyond that;
- the box-coloured marker that turns red after an insertion is not built (it stands inside the
  tube, where the front camera barely sees it).
"""

from __future__ import annotations

import colorsys

import numpy as np
import torch

from ..base import ROBOT_BASE, CurrentView, PlanStep, SimpleARMTask, VisibleObject
from ..events import actor_pq, set_actor_pose
from ..sampling import Footprint, sample_placements
from ..scene import build_box_with_hole, build_peg
from ...control.skills import INSERT_OUT
from ...subgoal import Subgoal

N_PEGS = 3
PEG_LINK_LENGTH = 0.05
PEG_SECTION = 0.02
BOX_Z = 0.04
BOX_HALF = (0.05, 0.04)  # the tube's footprint: 10 cm along its axis, 8 cm across
ENDS = ("head", "tail")
#: Head hues (degrees): complements (+180) fall in the other band, both clear of the table's orange
HEAD_HUES = ((60, 170), (240, 350))
LIFT_Z = 0.1
INSERT_RADIUS = 0.05
SUCCESS_DELAY = 3
HOME_HOLD = 100
#: The gripper pointing down reaches about 0.79 m from the base horizontally at any yaw (measured
#: with the IK, z 0.01-0.2); RoboMME's peg area has corners beyond that
REACH = 0.76


def reachable(xy) -> bool:
    """Can the gripper, pointing down at any yaw, reach this table point?"""
    return float(np.linalg.norm(np.asarray(xy) - np.asarray(ROBOT_BASE[:2]))) <= REACH


def head_color(rng: np.random.Generator) -> tuple[float, float, float]:
    band = HEAD_HUES[int(rng.integers(len(HEAD_HUES)))]
    return colorsys.hsv_to_rgb(rng.uniform(*band) / 360.0, 1.0, 1.0)


class InsertPegEnv(SimpleARMTask):
    task_name = "InsertPeg"
    suite = "Imitation"
    memory = "imitated procedure: which peg, which end, and from which side of the box it went in"
    max_decisions = 10

    def build_scene(self):
        self.pegs = [f"peg_{i}" for i in range(N_PEGS)]
        for name in self.pegs:
            art = build_peg(self.scene, name, PEG_LINK_LENGTH, PEG_SECTION)
            self.add_object(name, "peg", art, half_size=PEG_SECTION / 2, link_length=PEG_LINK_LENGTH)
        self.add_object("box", "box", build_box_with_hole(self.scene, "box"), rest_z=BOX_Z)

    def _build_segmentation_index(self):
        """A peg's pixels are those of both its links (the base does that); each end is also found
        on its own (``peg_0_head``), since which end is meant is what the task is about."""
        index = super()._build_segmentation_index()
        for name in self.pegs:
            for end in ENDS:
                link = self.link(name, end).name
                index[f"{name}_{end}"] = list(self._link_seg.get(link, []))
        return index

    def link(self, peg: str, end: str):
        return self.objects[peg].entity.links_map[f"{peg}_{end}"]

    def end_centre(self, peg: str, end: str) -> np.ndarray:
        """World centre of a peg's head (+x half) or tail (-x half) link."""
        return self.peg_end_centre(peg, end)

    @staticmethod
    def _axis(q: np.ndarray) -> np.ndarray:
        """The peg's local x axis in the world."""
        w, x, y, z = q
        return np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])

    def initialize_task(self, rng, difficulty):
        while True:  # both pre-insertion poses must be within the arm's reach
            box_yaw = np.pi / 2 + rng.uniform(-np.deg2rad(20), np.deg2rad(20))
            box_xy = rng.uniform(-0.1, 0.1, 2)
            axis = np.array([np.cos(box_yaw), np.sin(box_yaw)])
            if all(reachable(box_xy + sign * INSERT_OUT * axis) for sign in (1, -1)):
                break
        # the box's footprint grown by 2 cm: with 4 cm between footprints the pegs keep 6 cm from the box
        grown = Footprint(box_xy, half=(BOX_HALF[0] + 0.02, BOX_HALF[1] + 0.02), yaw=float(box_yaw))
        while True:  # 4 cm between pegs leaves room for the open fingers; centres more than 7.5 cm apart
            feet = sample_placements(rng, [self._peg_proposal] * N_PEGS, placed=[grown], min_gap=0.04)
            centres = [f.xy for f in feet]
            if all(np.linalg.norm(a - b) > 0.075 for i, a in enumerate(centres) for b in centres[i + 1 :]):
                break
        set_actor_pose(
            self.objects["box"].entity, [box_xy[0], box_xy[1], BOX_Z], [np.cos(box_yaw / 2), 0, 0, np.sin(box_yaw / 2)]
        )
        head = head_color(rng)
        tail = tuple(1.0 - c for c in head)
        for name, fp in zip(self.pegs, feet):
            yaw_q = [np.cos(fp.yaw / 2), 0, 0, np.sin(fp.yaw / 2)]
            self._set_peg_pose(name, [fp.xy[0], fp.xy[1], PEG_SECTION / 2], yaw_q)
            self._paint(self.link(name, "head"), head)
            self._paint(self.link(name, "tail"), tail)
        self.initial_poses = {n: actor_pq(self.objects[n].entity) for n in self.pegs}
        self.target = self.pegs[int(rng.integers(N_PEGS))]  # RoboMME: always pegs[0] (defect 17.8)
        self.grasp_end = ENDS[int(rng.integers(2))]
        self.insert_end = ENDS[1 - ENDS.index(self.grasp_end)]
        self.side = ("left", "right")[int(rng.integers(2))]
        other = self.end_centre(self.target, self.insert_end)
        self.end_word = "near" if self.end_centre(self.target, self.grasp_end)[0] < other[0] else "far"
        self.inserted_at: int | None = None
        templates = [
            "watch the video carefully, then grasp the same end of the same peg you've picked before and "
            "insert it into the same side of the box",
            "watch the video carefully, then grasp the same peg at the same end and insert it into the "
            "same side of the box as in the video",
        ]
        self.instruction = templates[int(rng.integers(2))]
        self.params = dict(
            target=self.target,
            grasp_end=self.grasp_end,
            end_word=self.end_word,
            side=self.side,
            head_rgb=np.round(head, 3).tolist(),
            box_yaw_deg=round(float(np.rad2deg(box_yaw)), 2),
        )

    def _set_peg_pose(self, name: str, p, q) -> None:
        """Teleport a peg and stop it: an articulation keeps its root velocity through a new pose."""
        art = self.objects[name].entity
        set_actor_pose(art, p, q)
        art.set_root_linear_velocity(torch.zeros((1, 3)))
        art.set_root_angular_velocity(torch.zeros((1, 3)))

    @staticmethod
    def _peg_proposal(rng):
        while True:  # both ends within the arm's reach
            xy = rng.uniform([-0.2, -0.3], [0.2, 0.3])
            yaw = float(rng.uniform(-np.pi / 4, np.pi / 4))
            half = PEG_LINK_LENGTH / 2 * np.array([np.cos(yaw), np.sin(yaw)])
            if reachable(xy + half) and reachable(xy - half):
                return Footprint(xy, half=(PEG_LINK_LENGTH, PEG_SECTION / 2), yaw=yaw)

    @staticmethod
    def _paint(link, rgb) -> None:
        for shapes in link.render_shapes:
            for shape in shapes:
                shape.material.set_base_color([*map(float, rgb), 1.0])

    # ---------------------------------------------------------------- grounding of peg ends
    def ground_point(self, name: str, frame: dict):
        if name in self.objects:
            return super().ground_point(name, frame)
        c = self.centroid(name, frame["_segmentation"])  # a peg end: its own pixels, else its projected centre
        if c is None:
            peg, end = name.rsplit("_", 1)
            c = self.project(self.end_centre(peg, end), frame["front_extrinsic"], frame["front_intrinsic"])
        return c

    def current_view(self, frame: dict) -> CurrentView:
        """The pegs' ends are visible on their own (their colours differ); no names, no ids."""
        view = super().current_view(frame)
        seg = frame["_segmentation"]
        ends = []
        for name in self.pegs:
            for end in ENDS:
                pix = self.pixels_of(f"{name}_{end}", seg)
                if len(pix) >= 4:
                    y, x = pix.mean(axis=0)
                    ends.append(VisibleObject("peg_end", (int(y), int(x)), None, int(len(pix))))
        view.objects = sorted(view.objects + ends, key=lambda o: (o.kind, o.pixel))
        return view

    # ---------------------------------------------------------------- demonstration
    def demonstration(self):
        return [
            (
                self.demo_step(
                    "pick",
                    f"Pick up the peg by grasping the {self.end_word} end at <>",
                    f"{self.target}_{self.grasp_end}",
                ),
                True,
            ),
            (
                self.demo_step(
                    f"insert_{self.side}", f"Insert the peg from the {self.side} side of the box at <>", "box"
                ),
                True,
            ),
            (self._let_go, False),
        ]

    def _let_go(self, executor):
        from ...control.skills import Grip

        executor.run_segment(Grip(False, 2))

    def after_demonstration(self):
        # unrecorded: home, the pegs back exactly where they started, then a hold
        self.kinematic_grasp = None
        self.reset_robot()
        for name, (p, q) in self.initial_poses.items():
            self._set_peg_pose(name, p, q)
        for _ in range(HOME_HOLD):
            self.tick(physics=False)
        self.inserted_at = None

    # ---------------------------------------------------------------- judging
    def grasped_end(self, peg: str) -> str | None:
        """The end held: the link of a grasped peg nearer to the TCP."""
        if not self.is_grasped(peg):
            return None
        tcp = self.tcp_pose()[:3]
        return min(ENDS, key=lambda e: np.linalg.norm(self.end_centre(peg, e) - tcp))

    def _lifted(self, peg: str, end: str) -> bool:
        return self.grasped_end(peg) == end and self.end_centre(peg, end)[2] > LIFT_Z

    def _other_peg_picked(self) -> bool:
        return any(self.is_grasped(p) and self.position(p)[2] > 0.05 for p in self.pegs if p != self.target)

    def _in_box(self, end: str) -> bool:
        """That end's centre is in the box: within 5 cm of its centre and nearer than the other end."""
        box = self.position("box")
        d = {e: np.linalg.norm(self.end_centre(self.target, e) - box) for e in ENDS}
        other = ENDS[1 - ENDS.index(end)]
        return d[end] < INSERT_RADIUS and d[end] < d[other]

    def _tcp_side(self) -> str:
        return "left" if self.tcp_pose()[1] > self.position("box")[1] else "right"

    def on_tick(self, t):
        if (
            getattr(self, "judging", False)
            and self.inserted_at is None
            and self.stage == 1
            and self._in_box(self.insert_end)
            and self._tcp_side() == self.side
        ):
            self.inserted_at = t

    def build_plan(self):
        pick_word = f"Pick up the peg by grasping the {self.end_word} end"
        insert_name = f"Insert the peg from the {self.side} side"

        def insert_failure():
            if self._other_peg_picked():
                return True
            if self.inserted_at is not None:
                return False
            return self._in_box(self.grasp_end) or (self._in_box(self.insert_end) and self._tcp_side() != self.side)

        def settled_in():
            return self.inserted_at is not None and self.clock >= self.inserted_at + SUCCESS_DELAY

        return [
            PlanStep(
                pick_word,
                pick_word + " at <>",
                "pick",
                success=lambda: self._lifted(self.target, self.grasp_end),
                failure=lambda: self._lifted(self.target, self.insert_end) or self._other_peg_picked(),
                ground=(f"{self.target}_{self.grasp_end}",),
            ),
            PlanStep(
                insert_name,
                insert_name + " at <>",
                f"insert_{self.side}",
                success=settled_in,
                failure=insert_failure,
                ground=("box",),
            ),
        ]

    def oracle_state(self):
        ends = {}
        for name, (p, q) in self.initial_poses.items():  # where each end lay before the video (and after it)
            for end in ENDS:
                xy = (p + (1 if end == "head" else -1) * PEG_LINK_LENGTH / 2 * self._axis(q))[:2]
                ends[f"{name}_{end}"] = xy.round(4).tolist()
        return {
            "target_peg": self.target,
            "grasp_end": self.grasp_end,
            "grasp_link": f"{self.target}_{self.grasp_end}",
            "side": self.side,
            "end_positions": ends,
            "inserted_at": self.inserted_at,
        }

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        boxes = view.of_kind("box")
        if view.holding == "peg":  # from which side it went in: history
            side = ("left", "right")[int(rng.integers(2))]
            if not boxes:
                return Subgoal(f"insert_{side}", f"Insert the peg from the {side} side")
            return Subgoal(f"insert_{side}", f"Insert the peg from the {side} side at <>", (boxes[0].pixel,))
        ends = view.of_kind("peg_end")
        if not ends:
            return Subgoal("wait", "remain static")
        # which peg and which end: history; guess among the ends in view
        end = ends[int(rng.integers(len(ends)))]
        pix = np.array([e.pixel for e in ends if e is not end], dtype=float).reshape(-1, 2)
        sibling = pix[np.argmin(np.linalg.norm(pix - np.array(end.pixel), axis=1))] if len(pix) else None
        # near the robot base = smaller x = higher up in the front image (smaller row)
        word = "near" if sibling is None or end.pixel[0] <= sibling[0] else "far"
        return Subgoal("pick", f"Pick up the peg by grasping the {word} end at <>", (end.pixel,))
