"""Skill geometry shared by both executors.

A grounded subgoal becomes a short *motion script*: TCP poses to reach, gripper closures and idle
holds.  The target is found the way a grounded low-level policy finds it: the subgoal's pixel is
back-projected with the front depth image to a 3-D point, and the nearest object of a fitting kind
is taken.  The executors differ only in how they carry the script out (kinematically, or with mplib
motion planning and physics).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
from transforms3d.euler import quat2euler
from transforms3d.quaternions import quat2mat, qmult

from ..subgoal import Subgoal

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # TCP z axis pointing down
CARRY_Z = 0.15
CONTAINER_LIFT_Z = 0.22
HOVER = 0.08
MOVE_TO_Z = 0.10
STICK_Z = 0.07
ROUTE_BULGE = 0.20  # a route leg's Bezier control point: this far to one side of the chord's middle
ROUTE_SEGMENTS = 9  # straight pieces through the curve (5 control steps each: 45 in all)
ROUTE_SEGMENT_STEPS = 5
ROUTE_DWELL = 5
WAIT_STEPS = 10
MAX_WAIT_STEPS = 400
PUSHER_HALF = 0.012  # half the closed fingers' thickness along a push
PEG_LIFT_Z = 0.20
INSERT_OUT = 0.20  # the pre-insertion pose: the grasp point this far out along the hole's axis
INSERT_DEPTH = 0.025  # the free end's centre stops this far from the box centre, well inside the tube
BOARD_TOP = 0.05  # BinFill's board: a cube is released over its hole and falls through
_FOR_STEPS = re.compile(r"\bfor (\d+) steps?\b")
_AT_STEP = re.compile(r"\bat step (\d+)\b")
DIRECTIONS = {  # robot-centric: forward = +x, left = +y
    "forward": (1, 0),
    "backward": (-1, 0),
    "left": (0, 1),
    "right": (0, -1),
    "forward_left": (1, 1),
    "forward_right": (1, -1),
    "backward_left": (-1, 1),
    "backward_right": (-1, -1),
}


@dataclass
class Move:
    pose: np.ndarray  # [x, y, z, qw, qx, qy, qz] of the TCP in the world
    steps: int  # nominal duration (clock steps) for the kinematic executor
    straight: bool = False  # follow a straight Cartesian line
    event_z: float | None = None  # a timed move's moment: when the TCP comes below this height
    carry: str | None = None  # an object pushed along in contact (moved with the TCP by kinematic executors)


@dataclass
class Grip:
    close: bool
    steps: int = 4
    target: str | None = None  # the object meant to be grasped, when closing


@dataclass
class Idle:
    steps: int


@dataclass
class Until:
    """Hold still until the clock reaches ``step`` minus the time the segments ``lead`` take, so that
    their moment (the end, or a move's ``event_z``: a press's cap going down) falls at ``step``.
    Already too late: go on at once."""

    step: int
    lead: list


class SkillError(RuntimeError):
    """The subgoal cannot be carried out here (no object at the point, nothing held, ...)."""


def backproject(point, depth: np.ndarray, intrinsic: np.ndarray, extrinsic: np.ndarray) -> np.ndarray:
    """World coordinates of pixel (y, x) of a depth image (metres, OpenCV camera convention)."""
    y, x = int(point[0]), int(point[1])
    h, w = depth.shape[:2]
    y, x = min(max(y, 0), h - 1), min(max(x, 0), w - 1)
    d = float(depth[y, x].squeeze())
    if not np.isfinite(d) or d <= 0:
        win = depth[max(0, y - 3) : y + 4, max(0, x - 3) : x + 4].reshape(-1)
        win = win[np.isfinite(win) & (win > 0)]
        d = float(np.median(win)) if len(win) else 1.0
    cam = d * np.linalg.inv(intrinsic.astype(np.float64)) @ np.array([x + 0.5, y + 0.5, 1.0])
    R, t = extrinsic[:3, :3].astype(np.float64), extrinsic[:3, 3].astype(np.float64)
    return R.T @ (cam - t)


def yaw_quat(yaw: float) -> np.ndarray:
    return qmult(np.array([np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]), DOWN)


def tcp_yaw(q: np.ndarray) -> float:
    return float(quat2euler(qmult(q, np.array([0.0, 1.0, 0.0, 0.0])), "sxyz")[2])


def pose(p, q) -> np.ndarray:
    return np.concatenate([np.asarray(p, dtype=np.float64), np.asarray(q, dtype=np.float64)])


class SkillLibrary:
    """Turns subgoals into motion scripts for one task instance."""

    def __init__(self, task, reachable=None):
        self.task = task
        self.reachable = reachable or (lambda tcp_pose: True)  # can the arm put its TCP there (IK)?

    # --------------------------------------------------------------- grounding
    def locate(self, point, frame: dict) -> np.ndarray:
        return backproject(point, frame["front_depth"], frame["front_intrinsic"], frame["front_extrinsic"])

    def reference_point(self, obj) -> np.ndarray:
        task = self.task
        if obj.kind == "button":
            return task.button_cap_top(obj.name)
        p = task.position(obj.name)
        return p

    def resolve(self, point, frame: dict, kinds, radius: float = 0.05):
        """The object of one of ``kinds`` that the pixel designates: the one the pixel lies on, else,
        among those visible in the frame, the one nearest to the camera ray through the pixel (the depth
        at the pixel may belong to the arm in front of the object, and a cube hidden under a container
        cannot be meant)."""
        world = self.locate(point, frame)
        K, E = frame["front_intrinsic"].astype(np.float64), frame["front_extrinsic"].astype(np.float64)
        R, t = E[:3, :3], E[:3, 3]
        origin = -R.T @ t
        ray = R.T @ (np.linalg.inv(K) @ np.array([point[1] + 0.5, point[0] + 0.5, 1.0]))
        ray /= np.linalg.norm(ray)
        candidates = [o for o in self.task.objects.values() if o.kind in kinds and not self.task.is_parked(o.entity)]
        seen = [o for o in candidates if len(self.task.pixels_of(o.name, frame["_segmentation"])) >= 4]
        under = self._object_at(point, frame, seen)
        if under is not None:  # the pixel lies on one of them: that is the one meant
            return under, world
        pools = (seen, candidates)  # what is in view first; the arm may hide the whole object
        if self._on_robot(point, frame):  # the pixel lies on the arm: what is meant is behind it
            pools = ([o for o in candidates if o not in seen], seen)
        best = None
        for pool in pools:
            best_d = radius
            for obj in pool:
                v = self.reference_point(obj) - origin
                d = float(np.linalg.norm(v - (v @ ray) * ray))
                if d < best_d:
                    best, best_d = obj, d
            if best is not None:
                break
        if best is None:
            raise SkillError(
                f"no {'/'.join(kinds)} within {radius * 100:.0f} cm of the ray through pixel "
                f"{tuple(point)} (depth point {np.round(world, 3).tolist()})"
            )
        return best, world

    def _on_robot(self, point, frame: dict) -> bool:
        seg = frame["_segmentation"]
        y, x = min(max(int(point[0]), 0), seg.shape[0] - 1), min(max(int(point[1]), 0), seg.shape[1] - 1)
        return int(seg[y, x]) in getattr(self.task, "_robot_seg_ids", ())

    def _object_at(self, point, frame: dict, objects):
        seg = frame["_segmentation"]
        y, x = min(max(int(point[0]), 0), seg.shape[0] - 1), min(max(int(point[1]), 0), seg.shape[1] - 1)
        for obj in objects:
            if seg[y, x] in self.task.segment_ids(obj.name):
                return obj
        return None

    # --------------------------------------------------------------- scripts
    def script(self, sg: Subgoal, frame: dict) -> list:
        fn = getattr(self, f"_{sg.verb}", None)
        if fn is None:
            if sg.verb.startswith("move_"):
                return self._stick_move(sg.verb[len("move_") :])
            if sg.verb.startswith("route_"):
                side, rotation = sg.verb[len("route_") :].split("_")
                return self._stick_route(side, rotation)
            raise SkillError(f"verb {sg.verb!r} has no skill in this task")
        return fn(sg, frame)

    def _none(self, sg, frame):
        return [Idle(1)]

    def _wait(self, sg, frame):
        """``remain static`` holds for a fixed time; ``remain static for N steps`` for N steps."""
        m = _FOR_STEPS.search(sg.phrase)
        steps = min(int(m.group(1)), MAX_WAIT_STEPS) if m else WAIT_STEPS
        return [Idle(max(1, steps))]

    def grasp_yaw(self, obj) -> float:
        q = obj.entity.pose.q[0].cpu().numpy().astype(np.float64)
        obj_yaw = float(quat2euler(q, "sxyz")[2])
        current = tcp_yaw(self.task.tcp_pose()[3:])
        step = np.pi if obj.kind == "peg" else np.pi / 2  # across a peg's link, never along it
        cands = [obj_yaw + k * step for k in range(-4, 5)]
        return min(cands, key=lambda a: abs(np.angle(np.exp(1j * (a - current)))) + 0.3 * abs(a - current) / np.pi)

    def peg_grasp_point(self, obj, point, frame) -> np.ndarray:
        link = self.task.link_at(obj.name, point, frame["_segmentation"])
        ends = {end: self.task.peg_end_centre(obj.name, end) for end in ("head", "tail")}
        if link is not None:
            return ends[link.rsplit("_", 1)[-1]]
        world = self.locate(point, frame)
        return min(ends.values(), key=lambda c: float(np.linalg.norm(c[:2] - world[:2])))

    def grasp_height(self, obj) -> float:
        p = self.task.position(obj.name)
        if obj.kind == "container":
            return p[2] + 0.012  # the upper part of the handle
        return p[2]

    def _pick(self, sg, frame):
        if self.task.held_object() is not None:
            raise SkillError("pick: the gripper already holds an object; put it down first")
        obj, _ = self.resolve(sg.point, frame, ("cube", "container", "peg"))
        if obj.kind == "peg" and hasattr(self.task, "end_centre"):  # a task whose pegs have ends that matter
            return self._pick_peg_end(obj, sg.point, frame)
        p = self.task.position(obj.name)
        if obj.kind == "peg":  # grasp the link the pixel lies on (the nearer end when it lies on neither)
            p = self.peg_grasp_point(obj, sg.point, frame)
        q = yaw_quat(self.grasp_yaw(obj))
        z = self.grasp_height(obj)
        lift = CONTAINER_LIFT_Z if obj.kind == "container" else CARRY_Z
        return [
            Grip(False, 2),
            Move(pose([p[0], p[1], z + HOVER], q), 16),
            Move(pose([p[0], p[1], z], q), 8, straight=True),
            Grip(True, 4, target=obj.name),
            Move(pose([p[0], p[1], lift], q), 10, straight=True),
        ]

    # --------------------------------------------------------------- pegs
    def peg_end_at(self, peg, point, frame: dict) -> str:
        """Which end of the peg the pixel designates: the link the pixel lies on, else the link whose
        centre is nearer to the camera ray through the pixel."""
        seg = frame["_segmentation"]
        y, x = min(max(int(point[0]), 0), seg.shape[0] - 1), min(max(int(point[1]), 0), seg.shape[1] - 1)
        for end in ("head", "tail"):
            if seg[y, x] in self.task.segment_ids(f"{peg.name}_{end}"):
                return end
        K, E = frame["front_intrinsic"].astype(np.float64), frame["front_extrinsic"].astype(np.float64)
        origin = -E[:3, :3].T @ E[:3, 3]
        ray = E[:3, :3].T @ (np.linalg.inv(K) @ np.array([point[1] + 0.5, point[0] + 0.5, 1.0]))
        ray /= np.linalg.norm(ray)

        def off_ray(end):
            v = self.task.end_centre(peg.name, end) - origin
            return float(np.linalg.norm(v - (v @ ray) * ray))

        return min(("head", "tail"), key=off_ray)

    def _pick_peg_end(self, peg, point, frame):
        """Grasp one link of a peg at its centre, the fingers closing across the peg's long axis
        (the TCP's x axis along the peg), and lift it."""
        end = self.peg_end_at(peg, point, frame)
        c = self.task.end_centre(peg.name, end)
        peg_yaw = float(quat2euler(peg.entity.pose.q[0].cpu().numpy().astype(np.float64), "sxyz")[2])
        current = tcp_yaw(self.task.tcp_pose()[3:])
        yaw = min((peg_yaw + k * np.pi for k in range(-2, 3)), key=lambda a: abs(np.angle(np.exp(1j * (a - current)))))
        q = yaw_quat(yaw)
        z = c[2] + 0.002
        return [
            Grip(False, 2),
            Move(pose([c[0], c[1], z + HOVER], q), 16),
            Move(pose([c[0], c[1], z], q), 8, straight=True),
            Grip(True, 4, target=peg.name),
            Move(pose([c[0], c[1], PEG_LIFT_Z], q), 12, straight=True),
        ]

    def _insert_left(self, sg, frame):
        return self._insert("left", sg, frame)

    def _insert_right(self, sg, frame):
        return self._insert("right", sg, frame)

    def _insert(self, side: str, sg, frame):
        """Turn the held peg so that its free end points along the box's hole axis, come down on
        ``side`` (left = +y) with the grasp point INSERT_OUT out along the axis, then slide the free
        end in until its centre is INSERT_DEPTH from the box centre."""
        held = self._held("insert")
        if held.kind != "peg":
            raise SkillError(f"insert: the gripper holds a {held.kind}, not a peg")
        boxes = [o for o in self.task.of_kind("box") if not self.task.is_parked(o.entity)]
        if sg.point is not None:
            box, _ = self.resolve(sg.point, frame, ("box",), radius=0.1)
        elif len(boxes) == 1:
            box = boxes[0]
        else:
            raise SkillError("insert: no box is designated")
        tcp = self.task.tcp_pose()
        ends = {e: self.task.end_centre(held.name, e) for e in ("head", "tail")}
        free = max(ends, key=lambda e: np.linalg.norm(ends[e] - tcp[:3]))
        # the free end's centre in a TCP frame that points down with zero yaw
        w = quat2mat(DOWN) @ (quat2mat(tcp[3:]).T @ (ends[free] - tcp[:3]))
        axis = quat2mat(box.entity.pose.q[0].cpu().numpy().astype(np.float64))[:, 0]
        out = axis if (axis[1] > 0) == (side == "left") else -axis  # from the box centre toward that side
        out = np.array([out[0], out[1], 0.0]) / np.linalg.norm(out[:2])
        yaw = float(np.arctan2(-out[1], -out[0]) - np.arctan2(w[1], w[0]))  # the free end points into the hole
        yaw = float(np.angle(np.exp(1j * yaw)))
        q = yaw_quat(yaw)
        reach = quat2mat(q) @ (quat2mat(tcp[3:]).T @ (ends[free] - tcp[:3]))  # TCP -> free end, once turned
        centre = self.task.position(box.name)
        pre = centre + (INSERT_OUT - np.linalg.norm(reach[:2])) * out - reach
        inside = centre + INSERT_DEPTH * out - reach
        carry_z = max(PEG_LIFT_Z, tcp[2])
        # turn where it is first, then carry: a turn of up to half a circle on the way can leave the
        # planner's screw path, and a joint-space detour may sweep the peg low across the box
        return [
            Move(pose([tcp[0], tcp[1], carry_z], q), 10),
            Move(pose([pre[0], pre[1], carry_z], q), 14, straight=True),
            Move(pose(pre, q), 10, straight=True),
            Move(pose(inside, q), 16, straight=True),
            Idle(4),
        ]

    def _held(self, verb):
        held = self.task.held_object()
        if held is None:
            raise SkillError(f"{verb}: the gripper holds nothing")
        return held

    def _release_height(self, held) -> float:
        """TCP height at which the held object rests on the table."""
        rest = held.rest_z if held.rest_z is not None else held.half_size
        offset = self.task.tcp_pose()[2] - self.task.position(held.name)[2]
        return rest + offset + 0.002

    def _place(self, sg, frame):
        held = self._held("place")
        target, world = self.resolve(sg.point, frame, ("target", "board", "button", "box"), radius=0.07)
        xy = self.task.position(target.name)[:2] if target.kind != "button" else world[:2]
        q = self.task.tcp_pose()[3:]
        z = self._release_height(held)
        if target.kind == "board":  # let go just above the board: the cube falls through its hole
            z += BOARD_TOP + 0.006
        return [
            Move(pose([xy[0], xy[1], max(z + HOVER, CARRY_Z)], q), 14),
            Move(pose([xy[0], xy[1], z], q), 8, straight=True),
            Grip(False, 4),
            Move(pose([xy[0], xy[1], z + HOVER], q), 8, straight=True),
        ]

    def _put_down(self, sg, frame):
        held = self._held("put down")
        tcp = self.task.tcp_pose()
        xy = self.locate(sg.point, frame)[:2] if sg.point else tcp[:2]
        z = self._release_height(held)
        return [
            Move(pose([xy[0], xy[1], max(z + 0.03, tcp[2])], tcp[3:]), 8),
            Move(pose([xy[0], xy[1], z], tcp[3:]), 8, straight=True),
            Grip(False, 4),
            Move(pose([xy[0], xy[1], z + HOVER], tcp[3:]), 8, straight=True),
        ]

    def _press(self, sg, frame):
        """Press the button at the point.  From right above it with the fingers closed (after
        ``move to the top of the button``) only the push is left.  ``... at step T`` times the push
        so that the cap goes down at clock step T."""
        if self.task.held_object() is not None:
            raise SkillError("press: the gripper holds an object")
        button, _ = self.resolve(sg.point, frame, ("button",))
        top = self.task.button_cap_top(button.name)
        q = yaw_quat(tcp_yaw(self.task.tcp_pose()[3:]))
        tcp = self.task.tcp_pose()
        script = []
        if not self._fingers_closed():
            script.append(Grip(True, 3))
            script.append(Move(pose(top + [0, 0, HOVER], q), 14))
        elif np.linalg.norm(tcp[:3] - (top + [0, 0, HOVER])) > 0.005:
            script.append(Move(pose(top + [0, 0, HOVER], q), 14))
        # the cap counts as pressed 5 mm down: that is the moment a timed press aims at
        push = Move(pose(top + [0, 0, -0.010], q), 8, straight=True, event_z=top[2] - 0.006)
        m = _AT_STEP.search(sg.phrase)
        if m:
            script.append(Until(int(m.group(1)), [push]))
        return script + [push, Idle(2), Move(pose(top + [0, 0, HOVER], q), 8, straight=True), Grip(False, 2)]

    def _cube_and_goal(self, sg, frame, verb):
        if len(sg.points) < 2:
            raise SkillError(f"{verb}: needs two points, the cube and the target")
        cube, _ = self.resolve(sg.points[0], frame, ("cube",))
        goal, _ = self.resolve(sg.points[1], frame, ("target",), radius=0.07)
        c, g = self.task.position(cube.name)[:2], self.task.position(goal.name)[:2]
        if np.linalg.norm(g - c) < 1e-3:
            raise SkillError(f"{verb}: the cube is already on the target")
        return cube, c, g, (g - c) / np.linalg.norm(g - c)

    def _push(self, sg, frame):
        """Close the gripper and push the cube to the target: down 5 cm behind it, on to contact,
        then on until the cube's centre is over the target's."""
        if self.task.held_object() is not None:
            raise SkillError("push: the gripper holds an object")
        cube, c, g, d = self._cube_and_goal(sg, frame, "push")
        q = yaw_quat(float(np.arctan2(d[1], d[0])))  # the fingers side by side across the push
        z = cube.half_size
        contact = cube.half_size + PUSHER_HALF
        start, touch, end = c - (contact + 0.02) * d, c - contact * d, g - contact * d
        return [
            Grip(True, 3),
            Move(pose([*start, z + HOVER], q), 16),
            Move(pose([*start, z], q), 8, straight=True),
            Move(pose([*touch, z], q), 4, straight=True),
            Move(pose([*end, z], q), max(8, int(60 * np.linalg.norm(end - touch))), straight=True, carry=cube.name),
            Grip(False, 4),
            Move(pose([*end, z + HOVER], q), 8, straight=True),
        ]

    def _hook(self, sg, frame):
        """Hook the cube to the target with the held peg: turn the peg across the line from the cube
        to the target, come down 10 cm behind the cube and 10 cm to its side, sweep the peg through
        until the cube is over the target, and let the peg go."""
        held = self._held("hook")
        if held.kind != "peg":
            raise SkillError(f"hook: the gripper holds a {held.kind}, not a peg")
        cube, c, g, d = self._cube_and_goal(sg, frame, "hook")
        tcp = self.task.tcp_pose()
        head, tail = (self.task.peg_end_centre(held.name, e) for e in ("head", "tail"))
        grip_end = min((head, tail), key=lambda e: float(np.linalg.norm(e[:2] - tcp[:2])))
        free_end = tail if grip_end is head else head
        axis = (free_end - grip_end)[:2] / np.linalg.norm((free_end - grip_end)[:2])
        n = np.array([-d[1], d[0]])
        turns = {
            s: float(np.angle(np.exp(1j * (np.arctan2(s * n[1], s * n[0]) - np.arctan2(axis[1], axis[0])))))
            for s in (1.0, -1.0)
        }
        reach = float(np.linalg.norm(free_end[:2] - grip_end[:2]))  # the peg's free part sits this far out
        z = tcp[2] - self.task.position(held.name)[2] + held.half_size + 0.002  # the peg just off the table
        behind = cube.half_size + held.half_size  # the peg's side meets the cube's back face here
        for s in sorted(turns, key=lambda s: abs(turns[s])):  # the smaller turn first, if the arm reaches
            q = yaw_quat(tcp_yaw(tcp[3:]) + turns[s])
            start = c - 0.10 * d - reach * s * n
            touch, end = c - behind * d - reach * s * n, g - behind * d - reach * s * n
            if self.reachable(pose([*start, z], q)) and self.reachable(pose([*end, z], q)):
                break
        return [
            Move(pose([*start, max(z + HOVER, CARRY_Z)], q), 16),
            Move(pose([*start, z], q), 8, straight=True),
            Move(pose([*touch, z], q), 6, straight=True),
            Move(pose([*end, z], q), max(8, int(60 * np.linalg.norm(end - touch))), straight=True, carry=cube.name),
            Grip(False, 4),
            Move(pose([*end, z + HOVER], q), 8, straight=True),
        ]

    def _fingers_closed(self) -> bool:
        return not self.task.has_gripper or float(self.task.qpos()[7]) < 0.005

    def _move_to(self, sg, frame):
        """Carry the held object to the top of a target; with nothing held, bring the closed
        gripper to hover over it (``move to the top of the button to prepare``)."""
        target, _ = self.resolve(sg.point, frame, ("target", "button", "board", "box"), radius=0.07)
        held = self.task.held_object()
        q = self.task.tcp_pose()[3:]
        if held is None:
            if target.kind == "button":
                top = self.task.button_cap_top(target.name) + [0, 0, HOVER]
            else:
                top = np.r_[self.task.position(target.name)[:2], MOVE_TO_Z]
            q = yaw_quat(tcp_yaw(q))
            return [Grip(True, 3), Move(pose(top, q), 16), Idle(2)]
        xy = self.task.position(target.name)[:2]
        offset = self.task.tcp_pose()[2] - self.task.position(held.name)[2]
        return [Move(pose([xy[0], xy[1], MOVE_TO_Z + offset], q), 16), Idle(4)]

    def _stick_move(self, direction: str):
        if direction not in DIRECTIONS:
            raise SkillError(f"unknown direction {direction!r}")
        tip = self.task.tcp_pose()
        waypoints = self.task.waypoints()
        if not len(waypoints):
            raise SkillError("this scene has no waypoints to move between")
        ref = waypoints[np.argmin(np.linalg.norm(waypoints[:, :2] - tip[:2], axis=1))]
        d = np.array(DIRECTIONS[direction], dtype=np.float64)
        d /= np.linalg.norm(d)
        best, best_score = None, 0.0
        for w in waypoints:
            v = w[:2] - ref[:2]
            dist = np.linalg.norm(v)
            if dist < 1e-3 or dist > 0.2 or v @ d <= 0:
                continue
            score = (v @ d) / dist
            closer = best is not None and dist < np.linalg.norm(best[:2] - ref[:2])
            if best is None or score > best_score + 1e-6 or (abs(score - best_score) <= 1e-6 and closer):
                best, best_score = w, score
        if best is None:
            return [Idle(4)]
        q = tip[3:]
        mid = pose([best[0], best[1], STICK_Z], q)
        return [Move(pose([ref[0], ref[1], STICK_Z], q), 4, straight=True), Move(mid, 20, straight=True), Idle(4)]

    def _stick_route(self, side: str, rotation: str):
        """To the nearest target on the robot's ``side`` (left = larger y), around whatever stands
        between: a quadratic Bezier at STICK_Z whose control point lies ROUTE_BULGE to one side of
        the chord.  Clockwise keeps the obstacle on the right, so the path bulges to the chord's left."""
        if side not in ("left", "right") or rotation not in ("clockwise", "counterclockwise"):
            raise SkillError(f"unknown route leg {side!r} {rotation!r}")
        tip = self.task.tcp_pose()
        waypoints = self.task.waypoints()
        if not len(waypoints):
            raise SkillError("this scene has no waypoints to move between")
        ref = waypoints[np.argmin(np.linalg.norm(waypoints[:, :2] - tip[:2], axis=1))]
        sign = 1.0 if side == "left" else -1.0
        ahead = [w for w in waypoints if sign * (w[1] - ref[1]) > 0.01]
        if not ahead:  # the line ends here on that side
            return [Idle(4)]
        goal = min(ahead, key=lambda w: np.linalg.norm(w[:2] - ref[:2]))
        a, b = ref[:2], goal[:2]
        chord = b - a
        left = np.array([-chord[1], chord[0]]) / max(1e-9, np.linalg.norm(chord))
        control = (a + b) / 2 + (1.0 if rotation == "clockwise" else -1.0) * ROUTE_BULGE * left
        q = tip[3:]
        script = []
        if np.linalg.norm(tip[:3] - [a[0], a[1], STICK_Z]) > 0.005:
            script.append(Move(pose([a[0], a[1], STICK_Z], q), 4, straight=True))
        for s in range(1, ROUTE_SEGMENTS + 1):
            t = s / ROUTE_SEGMENTS
            p = (1 - t) ** 2 * a + 2 * t * (1 - t) * control + t**2 * b
            script.append(Move(pose([p[0], p[1], STICK_Z], q), ROUTE_SEGMENT_STEPS, straight=True))
        return script + [Idle(ROUTE_DWELL)]
