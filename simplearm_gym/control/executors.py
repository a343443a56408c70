"""Executors: carry a grounded subgoal out in the simulator.

* :class:`FastExecutor` moves the arm by inverse kinematics and the grasped object with the
  gripper, kinematically, with no physics while it moves; it renders keyframes only.  The clock
  still advances by each motion's nominal duration, so timed scene events keep their timing.
* :class:`MotionPlanningExecutor` plans each motion with mplib through ManiSkill's Panda motion
  planner and simulates every control step with physics (grasps are real contacts).

Both take the same motion scripts (:mod:`simplearm_gym.control.skills`).
"""

from __future__ import annotations

from typing import Callable

import mplib
import numpy as np
import torch
from transforms3d.euler import euler2quat, quat2euler
from transforms3d.quaternions import mat2quat, quat2mat

from ..actors import set_actor_pose

from .skills import Grip, Idle, Move, SkillError, SkillLibrary, Until
from ..subgoal import Subgoal

EXECUTORS = ("fast", "motion_planning")
DROP_STEPS = 4  # a cube let go in the air reaches the table in this many steps (fast executor)
CONTACT_LEAD = 1  # with physics the cap goes down a step before the planned TCP passes event_z (measured)


def _smooth(a: float) -> float:
    return a * a * (3 - 2 * a)


def _make_planner(task) -> mplib.Planner:
    robot = task.agent.robot
    urdf = task.agent.urdf_path
    planner = mplib.Planner(
        urdf=urdf,
        srdf=urdf.replace(".urdf", ".srdf"),
        user_link_names=[link.get_name() for link in robot.get_links()],
        user_joint_names=[j.get_name() for j in robot.get_active_joints()],
        move_group="panda_hand_tcp",
    )
    planner.set_base_pose(np.concatenate([robot.pose.p[0].cpu().numpy(), robot.pose.q[0].cpu().numpy()]))
    return planner


class Executor:
    """Common part: scripts from the skill library, a per-tick callback for frames."""

    name = ""
    physics_when_idle = True  # whether waiting steps simulate physics

    def __init__(self, task, on_tick: Callable[[], None]):
        self.task = task
        self.on_tick = on_tick
        self.planner = _make_planner(task)
        self.skills = SkillLibrary(task, reachable=lambda tcp_pose: self.ik(tcp_pose, task.qpos()) is not None)

    def ik(self, target_pose: np.ndarray, q0: np.ndarray) -> np.ndarray | None:
        """Joint positions that put the TCP at ``target_pose`` (world frame), or None."""
        base = self.task.agent.robot.pose.p[0].cpu().numpy().astype(np.float64)
        goal = np.asarray(target_pose, dtype=np.float64).copy()
        goal[:3] = goal[:3] - base
        for n_init in (1, 20):
            status, result = self.planner.IK(goal, q0, n_init_qpos=n_init)
            if status == "Success":
                arr = np.asarray(result, dtype=np.float64)
                return arr.reshape(-1, arr.shape[-1])[0]
        return None

    def tick(self, action=None, physics=True) -> bool:
        """One clock step; returns False once the episode has ended."""
        self.task.tick(action, physics=physics)
        self.on_tick()
        return not self.task.done

    def execute(self, subgoal: Subgoal, frame: dict) -> str:
        """Run a subgoal; returns '' or the reason it could not be carried out."""
        try:
            script = self.skills.script(subgoal, frame)
        except SkillError as e:
            self.idle(2)
            return str(e)
        for i, seg in enumerate(script):
            ok = self.run_segment(seg)
            if self.task.done:
                break
            if ok is False:
                return f"{subgoal.verb}: step {i + 1} of {len(script)} ({type(seg).__name__}) could not be carried out"
        return ""

    def idle(self, steps: int) -> None:
        for _ in range(steps):
            if not self.tick(physics=self.physics_when_idle):
                return

    def wait_until(self, seg: Until) -> bool:
        """Hold until the lead segments, started now, would end at ``seg.step``."""
        lead = sum(self.duration(s) for s in seg.lead)
        while self.task.clock < seg.step - lead:
            if not self.run_segment(Idle(1)):
                return False
        return True

    def duration(self, seg) -> int:
        """Clock steps a segment takes from the current state (to its ``event_z``, if it has one)."""
        if isinstance(seg, Move) and seg.event_z is not None:
            z0, z1 = self.task.tcp_pose()[2], seg.pose[2]
            for i in range(1, seg.steps + 1):
                if z0 + _smooth(i / seg.steps) * (z1 - z0) < seg.event_z:
                    return i
        return seg.steps

    def run_segment(self, seg):  # pragma: no cover - interface
        raise NotImplementedError

    def reset(self) -> None:
        pass


class FastExecutor(Executor):
    """Kinematic arm, gripper and grasped object; keyframes only; no physics."""

    name = "fast"
    physics_when_idle = False

    def __init__(self, task, on_tick):
        super().__init__(task, on_tick)
        self.grasp_offset = None  # 4x4 object pose in the TCP frame
        task.kinematic_mode = True

    def reset(self) -> None:
        self.grasp_offset = None
        self.task.kinematic_grasp = None
        self.task.kinematic_mode = True

    # --------------------------------------------------------------- kinematics
    def set_arm(self, arm_q: np.ndarray) -> None:
        q = self.task.qpos()
        q[:7] = arm_q[:7]
        self.task.agent.robot.set_qpos(torch.tensor(q[None], dtype=torch.float32))
        self.task.agent.robot.set_qvel(torch.zeros((1, len(q))))
        self.task.agent.controller.reset()

    def set_fingers(self, width_each: float) -> None:
        if not self.task.has_gripper:
            return
        q = self.task.qpos()
        q[7:9] = width_each
        self.task.agent.robot.set_qpos(torch.tensor(q[None], dtype=torch.float32))

    def follow(self) -> None:
        """Carry the grasped object with the TCP and let the fingers push buttons down."""
        task = self.task
        tcp = task.tcp_pose()
        if task.kinematic_grasp is not None and self.grasp_offset is not None:
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = quat2mat(tcp[3:]), tcp[:3]
            M = T @ self.grasp_offset
            set_actor_pose(task.kinematic_grasp.entity, M[:3, 3], mat2quat(M[:3, :3]))
        for b in task.of_kind("button"):
            top = task.button_cap_top(b.name) + np.array([0, 0, task.button_depth(b.name)])
            near = np.linalg.norm(tcp[:2] - top[:2]) < 0.03
            depth = float(np.clip(top[2] - tcp[2], 0.0, 0.012)) if near else 0.0
            task.set_button_depth(b, depth)

    def run_segment(self, seg) -> bool:
        task = self.task
        if isinstance(seg, Until):
            return self.wait_until(seg)
        if isinstance(seg, Idle):
            for _ in range(seg.steps):
                self.follow()
                if not self.tick(physics=False):
                    return False
            return True
        if isinstance(seg, Grip):
            if seg.close:
                self.attach(seg.target)
            else:
                self.release()
            for _ in range(seg.steps):
                self.follow()
                if not self.tick(physics=False):
                    return False
            return True
        q0 = task.qpos()[:7]
        start = task.tcp_pose()
        q_goal = self.ik(seg.pose, task.qpos())
        if q_goal is None:
            return False
        n = max(1, seg.steps)
        q_prev = task.qpos()
        pushed = task.objects[seg.carry] if seg.carry else None
        if pushed is not None:  # pushed along in contact: it keeps its place relative to the TCP
            p0, q_obj = task.position(pushed.name), pushed.entity.pose.q[0].cpu().numpy()
        for i in range(1, n + 1):
            a = _smooth(i / n)
            if seg.straight:
                p = start[:3] + a * (seg.pose[:3] - start[:3])
                q = self.ik(np.concatenate([p, seg.pose[3:]]), q_prev)
                arm = q[:7] if q is not None else q0 + a * (q_goal[:7] - q0)
            else:
                arm = q0 + a * (q_goal[:7] - q0)
            self.set_arm(arm)
            q_prev = task.qpos()
            if pushed is not None:
                shift = task.tcp_pose()[:2] - start[:2]
                set_actor_pose(pushed.entity, [p0[0] + shift[0], p0[1] + shift[1], p0[2]], q_obj)
            self.follow()
            if not self.tick(physics=False):
                return False
        return True

    def attach(self, target: str | None = None) -> None:
        """Close the gripper; the object between the fingers (the one meant, if it is there) is held."""
        task = self.task
        tcp = task.tcp_pose()
        best, best_d = None, 0.045
        for obj in task.objects.values():
            if not obj.graspable or task.is_parked(obj.entity) or (target and obj.name != target):
                continue
            ref = self.skills.reference_point(obj).copy()
            if obj.kind == "container":
                ref[2] += 0.012
            elif obj.kind == "peg":  # pinched at one of its links
                ref = min(
                    (task.peg_end_centre(obj.name, e) for e in ("head", "tail")),
                    key=lambda c: float(np.linalg.norm(c - tcp[:3])),
                )
            d = np.linalg.norm(ref - tcp[:3])
            if d < best_d:
                best, best_d = obj, d
        if best is None:
            self.set_fingers(0.0)
            return
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = quat2mat(tcp[3:]), tcp[:3]
        p = best.entity.pose
        obj_pose = np.eye(4)
        obj_pose[:3, :3] = quat2mat(p.q[0].cpu().numpy().astype(np.float64))
        obj_pose[:3, 3] = p.p[0].cpu().numpy()
        self.grasp_offset = np.linalg.inv(T) @ obj_pose
        task.kinematic_grasp = best
        self.set_fingers(0.02 if best.kind != "peg" else 0.01)

    def release(self) -> None:
        task = self.task
        obj = task.kinematic_grasp
        if obj is not None:
            p = task.position(obj.name)
            yaw = quat2euler(obj.entity.pose.q[0].cpu().numpy().astype(np.float64), "sxyz")[2]
            rest = obj.rest_z if obj.rest_z is not None else obj.half_size
            q = euler2quat(0, 0, yaw)
            task.kinematic_grasp = None
            self.grasp_offset = None
            self.set_fingers(0.04)
            if p[2] > rest + 0.01:  # let go in the air (over the bin's hole): it falls straight down
                for i in range(1, DROP_STEPS + 1):
                    set_actor_pose(obj.entity, [p[0], p[1], p[2] - (p[2] - rest) * (i / DROP_STEPS) ** 2], q)
                    if not self.tick(physics=False):
                        return
            else:
                set_actor_pose(obj.entity, [p[0], p[1], rest], q)
        self.set_fingers(0.04)


class _PlannerEnvProxy:
    """What ManiSkill's motion-planning solver needs of an env: ``step`` and ``unwrapped``."""

    def __init__(self, executor: "MotionPlanningExecutor"):
        self.executor = executor
        self.unwrapped = executor.task

    def step(self, action):
        self.executor.tick(np.asarray(action, dtype=np.float32), physics=True)
        if self.executor.task.done:
            raise _EpisodeEnded()
        return None, 0.0, False, False, {}


class _EpisodeEnded(Exception):
    pass


class MotionPlanningExecutor(Executor):
    """mplib motion planning through ManiSkill's Panda solver; physics at every control step."""

    name = "motion_planning"

    def __init__(self, task, on_tick):
        super().__init__(task, on_tick)
        self.solver = self._make_solver()

    def _make_solver(self):
        from mani_skill.examples.motionplanning.base_motionplanner.motionplanner import BaseMotionPlanningSolver
        from mani_skill.examples.motionplanning.panda.motionplanner import PandaArmMotionPlanningSolver

        proxy = _PlannerEnvProxy(self)
        base_pose = self.task.agent.robot.pose
        if self.task.has_gripper:
            return PandaArmMotionPlanningSolver(
                proxy,
                debug=False,
                vis=False,
                base_pose=base_pose,
                visualize_target_grasp_pose=False,
                print_env_info=False,
            )

        # PandaStickMotionPlanningSolver forwards an argument its base does not take (mani-skill 3.0.1)
        class StickSolver(BaseMotionPlanningSolver):
            MOVE_GROUP = "panda_hand_tcp"

        return StickSolver(proxy, debug=False, vis=False, base_pose=base_pose, print_env_info=False)

    def reset(self) -> None:
        self.solver = self._make_solver()

    def duration(self, seg) -> int:
        if not isinstance(seg, Move):
            return seg.steps
        import sapien

        plan = self.solver.move_to_pose_with_screw(sapien.Pose(p=seg.pose[:3], q=seg.pose[3:]), dry_run=True)
        if plan == -1:
            return seg.steps
        if seg.event_z is None:
            return len(plan["position"])
        planner = self.solver.planner  # forward kinematics of the planned joint path
        rest = self.task.qpos()[len(plan["position"][0]) :]
        base_z = float(self.task.agent.robot.pose.p[0, 2])
        for i, q in enumerate(plan["position"]):
            planner.pinocchio_model.compute_forward_kinematics(np.concatenate([q, rest]))
            if planner.pinocchio_model.get_link_pose(planner.move_group_link_id)[2] + base_z < seg.event_z:
                return max(1, i + 1 - CONTACT_LEAD)
        return len(plan["position"])

    def run_segment(self, seg) -> bool:
        import sapien

        s = self.solver
        try:
            if isinstance(seg, Until):
                return self.wait_until(seg)
            if isinstance(seg, Idle):
                for _ in range(seg.steps):
                    self.tick(self.task.hold_action(getattr(s, "gripper_state", None)))
                    if self.task.done:
                        return False
                return True
            if isinstance(seg, Grip):
                if seg.close:
                    s.close_gripper(t=max(6, seg.steps))
                else:
                    s.open_gripper(t=max(6, seg.steps))
                return True
            tcp = self.task.tcp_pose()
            if np.linalg.norm(tcp[:3] - seg.pose[:3]) < 2e-3 and abs(abs(tcp[3:] @ seg.pose[3:]) - 1) < 1e-4:
                return True
            target = sapien.Pose(p=seg.pose[:3], q=seg.pose[3:])
            plan = s.move_to_pose_with_screw(target, dry_run=True)
            if plan == -1:
                plan = s.move_to_pose_with_RRTConnect(target, dry_run=True)
            if plan == -1:
                return False
            if len(plan["position"]):
                s.follow_path(plan)
            return True
        except _EpisodeEnded:
            return False


def make_executor(name: str, task, on_tick) -> Executor:
    if name == "fast":
        return FastExecutor(task, on_tick)
    if name == "motion_planning":
        return MotionPlanningExecutor(task, on_tick)
    raise ValueError(f"executor={name!r} is not known; accepted: {', '.join(EXECUTORS)}")
