"""The task base: a RoboMME-style ManiSkill3 environment on a step clock.

A task subclasses :class:`SimpleARMTask` and fills in, in its own file:

* ``build_scene()``: create the objects with :mod:`simplearm_gym.envs.scene` and :meth:`add_object`;
* ``initialize_task(rng, difficulty)``: place them, draw the episode's parameters, set
  ``self.instruction``;
* ``build_plan()``: the ordered oracle subgoals (:class:`PlanStep`), judged sequentially as
  RoboMME's ``sequential_task_check`` does;
* ``build_events()``: timed scene events (:mod:`simplearm_gym.envs.events`);
* ``propose_from_view(instruction, view, rng)``: what a memoryless composer proposes from the
  current view alone;
* optionally ``demonstration()``, ``on_tick(t)``, ``oracle_state()``.

The clock (``self.clock``) counts control steps (0.05 s each) from the start of the episode; the
demonstration played at reset advances it too.  Executors drive the clock through :meth:`tick`.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import sapien
import torch
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import sapien_utils
from mani_skill.utils.scene_builder.table import TableSceneBuilder

from . import agents as _agents  # noqa: F401  (registers our robots)
from .agents import FINGERS_OPEN, HOME_QPOS
from .events import SceneEvent, actor_pq, set_actor_pose
from .sampling import Footprint
from .scene import BUTTON_PRESS_DEPTH, CONTAINER_REST_Z, build_button

FRONT_RESOLUTION = 256
FRONT_EYE = (0.3, 0.0, 0.4)
FRONT_TARGET = (0.0, 0.0, -0.2)
ROBOT_BASE = (-0.615, 0.0, 0.0)
PARK_ORIGIN = np.array([3.0, 3.0, -0.85])

KINDS = ("cube", "container", "button", "target", "board", "peg", "box", "obstacle", "marker")
GRASPABLE = frozenset({"cube", "container", "peg"})


@dataclass
class SceneObject:
    """An object of the task and what executors and perception need to know about it."""

    name: str
    kind: str
    entity: Any  # mani_skill Actor or Articulation
    color: str | None = None
    half_size: float = 0.02  # half height of a graspable object resting on the table
    rest_z: float | None = None  # origin height when resting on the table
    visible_link: Any = None  # the link whose pixels ground the object (button cap)
    link_length: float = 0.0  # a peg's link length (each of its two links)

    @property
    def graspable(self) -> bool:
        return self.kind in GRASPABLE


@dataclass
class PlanStep:
    """One oracle subgoal: its texts, what grounds its point(s), and how it is judged."""

    name: str  # RoboMME's simple subgoal text
    phrase: str  # grounded template with a '<>' slot per object in ``ground``
    verb: str
    success: Callable[[], bool]
    failure: Callable[[], bool] = field(default=lambda: False)
    ground: tuple[str, ...] | Callable[[], tuple[str, ...]] = ()  # names, or a function giving them
    ground_sees_frame: bool = False  # the function takes the current frame (to prefer what is in view)

    def ground_names(self, frame: dict | None = None) -> tuple[str, ...]:
        if not callable(self.ground):
            return tuple(self.ground)
        return tuple(self.ground(frame) if self.ground_sees_frame else self.ground())


@dataclass
class VisibleObject:
    """An object a well-trained perception sees in the current front frame (no identity)."""

    kind: str
    pixel: tuple[int, int]  # (y, x) centroid of its pixels
    color: str | None = None
    area: int = 0


@dataclass
class CurrentView:
    """What the memoryless composer may know: the present moment only."""

    objects: list[VisibleObject]
    holding: str | None  # kind of the object in the gripper now
    holding_color: str | None
    gripper_closed: bool
    tcp_pixel: tuple[int, int] | None
    tcp_height: float
    tcp_floor_pixel: tuple[int, int] | None = None  # the table point right below the gripper or tip

    def of_kind(self, kind: str, color: str | None = None) -> list[VisibleObject]:
        return [o for o in self.objects if o.kind == kind and (color is None or o.color == color)]


class SimpleARMTask(BaseEnv):
    """Base of the sixteen tasks (ManiSkill ``BaseEnv``; one environment, CPU simulation)."""

    SUPPORTED_ROBOTS = ["simplearm_panda_wristcam", "simplearm_panda_stick"]
    SUPPORTED_REWARD_MODES = ["none", "sparse"]
    task_name: str = ""
    suite: str = ""
    memory: str = ""  # the kind of state the task needs
    robot_uid = "simplearm_panda_wristcam"
    max_decisions: int = 30
    max_steps: int = 1300

    def __init__(self, *args, robot_uids=None, difficulty: str = "easy", **kwargs):
        self.difficulty = difficulty
        self.objects: dict[str, SceneObject] = {}
        self._park_slots: dict[int, int] = {}
        self.clock = 0
        self.instruction = ""
        self.plan: list[PlanStep] = []
        self.events: list[SceneEvent] = []
        self.stage = 0
        self.succeeded = False
        self.failed = False
        self.fail_reason = ""
        self.kinematic_grasp: SceneObject | None = None
        self.kinematic_mode = False  # set by the fast executor: grasps are kinematic, not contacts
        self.params: dict[str, Any] = {}
        super().__init__(*args, robot_uids=robot_uids or self.robot_uid, **kwargs)

    # ------------------------------------------------------------------ ManiSkill hooks
    @property
    def _default_sensor_configs(self):
        pose = sapien_utils.look_at(eye=list(FRONT_EYE), target=list(FRONT_TARGET))
        return [CameraConfig("base_camera", pose, FRONT_RESOLUTION, FRONT_RESOLUTION, np.pi / 2, 0.01, 100)]

    @property
    def _default_human_render_camera_configs(self):
        pose = sapien_utils.look_at(eye=[0.45, 0.0, 0.55], target=[-0.1, 0.0, 0.0])
        return CameraConfig("render_camera", pose, 512, 512, 1.0, 0.01, 100)

    def _load_agent(self, options: dict):
        super()._load_agent(options, sapien.Pose(p=list(ROBOT_BASE)))

    def _load_scene(self, options: dict):
        self.table_scene = TableSceneBuilder(self, robot_init_qpos_noise=0)
        self.table_scene.build()
        self.build_scene()

    def _after_reconfigure(self, options):
        super()._after_reconfigure(options)
        self._seg_index = self._build_segmentation_index()
        for obj in self.of_kind("button"):  # a spring-loaded cap: stiffness 800, damping 40, rest at 0
            joint = obj.entity.active_joints[0]
            joint.set_drive_properties(stiffness=800, damping=40)
            joint.set_drive_target(0.0)

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        self.table_scene.initialize(env_idx)
        self.reset_robot()
        seed = int(self._episode_seed[0]) if self._episode_seed is not None else 0
        self.rng = np.random.default_rng(seed)
        self.clock = 0
        self.stage = 0
        self.succeeded = self.failed = False
        self.fail_reason = ""
        self.kinematic_grasp = None
        self.params = {}
        self.judging = True  # off while a demonstration plays: its own actions are not the agent's
        for obj in self.objects.values():
            if obj.kind != "button":
                self.park(obj.entity)
            else:
                self.set_button_depth(obj, 0.0)
        self.initialize_task(self.rng, self.difficulty)
        self.plan = self.build_plan()
        self.events = self.build_events()
        self._apply_clock(0)

    def evaluate(self) -> dict:
        return dict(success=torch.tensor([self.succeeded]), fail=torch.tensor([self.failed]))

    # ------------------------------------------------------------------ to be filled by a task
    def build_scene(self) -> None:
        raise NotImplementedError

    def initialize_task(self, rng: np.random.Generator, difficulty: str) -> None:
        raise NotImplementedError

    def build_plan(self) -> list[PlanStep]:
        raise NotImplementedError

    def build_events(self) -> list[SceneEvent]:
        return []

    def demonstration(self) -> list:
        """Subgoals the oracle executes at reset, as ``(Subgoal, recorded)`` pairs."""
        return []

    def demo_step(self, verb: str, phrase: str, *names: str):
        """A demonstration subgoal, grounded when it starts on the named objects' oracle pixels
        (a ``demonstration()`` item)."""

        def run(executor):
            from ..subgoal import Subgoal

            frame = self.capture()
            executor.execute(Subgoal(verb, phrase, tuple(self.ground_point(n, frame) for n in names)), frame)

        return run

    def demo_hold_at(self, xyz, steps: int, move_steps: int = 16):
        """A demonstration item: bring the TCP to ``xyz`` (pointing down) and hold it there."""

        def run(executor):
            from ..control.skills import Move, pose, tcp_yaw, yaw_quat

            q = yaw_quat(tcp_yaw(self.tcp_pose()[3:]))
            executor.run_segment(Move(pose(xyz, q), move_steps))
            executor.idle(steps)

        return run

    def after_demonstration(self) -> None:
        """Runs once the demonstration has been played (unrecorded resets of the scene)."""

    def on_tick(self, t: int) -> None:
        """Per-step task logic (flashes, counters) at clock ``t``, after the timed events."""

    def extra_failure(self) -> str:
        """A failure checked on every step whatever the current subgoal; '' when none."""
        return ""

    def oracle_state(self) -> dict:
        """Ground truth for ``info['oracle']`` beyond the current subgoal."""
        return {}

    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator):
        raise NotImplementedError

    # ------------------------------------------------------------------ objects
    def add_object(self, name: str, kind: str, entity, **kwargs) -> SceneObject:
        if kind not in KINDS:
            raise ValueError(f"unknown object kind {kind!r}; accepted: {KINDS}")
        obj = SceneObject(name, kind, entity, **kwargs)
        self.objects[name] = obj
        return obj

    def add_button(self, name: str = "button") -> SceneObject:
        """A spring-loaded button, grounded by its cap's pixels."""
        art = build_button(self.scene, name)
        return self.add_object(name, "button", art, visible_link=art.links_map[f"{name}_cap"])

    def place_button(
        self, rng: np.random.Generator, name: str = "button", centre=(-0.2, 0.0), spread=(0.05, 0.2)
    ) -> Footprint:
        """Put the button uniformly within ``spread`` of ``centre``; returns its footprint."""
        xy = np.asarray(centre, dtype=np.float64) + rng.uniform(-np.asarray(spread), np.asarray(spread))
        set_actor_pose(self.objects[name].entity, [xy[0], xy[1], 0.0])
        return Footprint(xy, half=(0.04, 0.04))

    def of_kind(self, kind: str) -> list[SceneObject]:
        return [o for o in self.objects.values() if o.kind == kind]

    def park(self, entity) -> None:
        """Move an object off the table, to a slot of its own on the floor far from the cameras."""
        slot = self._park_slots.setdefault(id(entity), len(self._park_slots))
        set_actor_pose(entity, PARK_ORIGIN + np.array([0.15 * (slot % 20), 0.15 * (slot // 20), 0]))

    def waypoints(self) -> np.ndarray:
        """Positions of the targets on the table (the stick moves between them)."""
        pts = [self.position(o.name) for o in self.of_kind("target") if not self.is_parked(o.entity)]
        return np.array(pts).reshape(-1, 3)

    def is_parked(self, entity) -> bool:
        return bool(actor_pq(entity)[0][0] > 2.0)

    def position(self, name: str) -> np.ndarray:
        return actor_pq(self.objects[name].entity)[0]

    def place_on_table(self, name: str, xy, yaw: float = 0.0) -> None:
        obj = self.objects[name]
        z = obj.rest_z if obj.rest_z is not None else obj.half_size
        q = [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
        set_actor_pose(obj.entity, [xy[0], xy[1], z], q)

    # ------------------------------------------------------------------ robot
    def reset_robot(self, arm_qpos: np.ndarray | None = None) -> None:
        arm = HOME_QPOS if arm_qpos is None else np.asarray(arm_qpos)
        qpos = np.concatenate([arm, [FINGERS_OPEN, FINGERS_OPEN]]) if self.has_gripper else arm
        self.agent.reset(torch.tensor(qpos[None], dtype=torch.float32))
        self.agent.robot.set_pose(sapien.Pose(p=list(ROBOT_BASE)))

    @property
    def has_gripper(self) -> bool:
        return "stick" not in self.robot_uid

    def qpos(self) -> np.ndarray:
        return self.agent.robot.get_qpos()[0].cpu().numpy().astype(np.float64)

    def tcp_pose(self) -> np.ndarray:
        pose = self.agent.tcp.pose
        return np.concatenate([pose.p[0].cpu().numpy(), pose.q[0].cpu().numpy()]).astype(np.float64)

    def hold_action(self, gripper: float | None = None) -> np.ndarray:
        """A pd_joint_pos action that holds the arm where it is."""
        arm = self.qpos()[:7]
        if not self.has_gripper:
            return arm.astype(np.float32)
        if gripper is None:
            gripper = 1.0 if self.qpos()[7] > 0.03 else -1.0
        return np.concatenate([arm, [gripper]]).astype(np.float32)

    # ------------------------------------------------------------------ predicates
    def is_grasped(self, name: str) -> bool:
        obj = self.objects[name]
        if self.kinematic_mode or self.kinematic_grasp is not None:
            return self.kinematic_grasp is obj
        if not self.has_gripper or not obj.graspable:
            return False
        if obj.kind == "peg":  # an articulation: the fingers hold one of its links
            # contacts are those of the last physics step: a peg teleported away since is not held
            near = np.linalg.norm(self.position(name) - self.tcp_pose()[:3]) < 0.12
            return bool(near) and any(bool(self.agent.is_grasping(link)[0]) for link in obj.entity.links)
        return bool(self.agent.is_grasping(obj.entity)[0])

    def entity_grasped(self, entity) -> bool:
        return any(o.entity is entity and self.is_grasped(n) for n, o in self.objects.items() if o.graspable)

    def picked(self, name: str, min_z: float = 0.05) -> bool:
        return self.position(name)[2] > min_z and self.is_grasped(name)

    def dropped(self, name: str, max_z: float = 0.035) -> bool:
        obj = self.objects[name]
        rest = obj.rest_z if obj.rest_z is not None else obj.half_size
        return self.position(name)[2] <= max(max_z, rest + 0.003) and not self.is_grasped(name)

    def dropped_onto(self, name: str, target: str, radius: float = 0.05) -> bool:
        d = np.linalg.norm(self.position(name)[:2] - self.position(target)[:2])
        return self.dropped(name) and d <= radius

    def container_lifted(self, name: str) -> bool:
        return self.position(name)[2] > 0.15

    def container_put_down(self, name: str) -> bool:
        return (
            self.position(name)[2] <= CONTAINER_REST_Z + 0.018
            and not self.is_grasped(name)
            and self.tcp_pose()[2] > 0.05
        )

    def button_depth(self, name: str) -> float:
        return float(-self.objects[name].entity.get_qpos()[0, 0])

    def set_button_depth(self, obj: SceneObject, depth: float) -> None:
        obj.entity.set_qpos(torch.tensor([[-float(depth)]]))
        obj.entity.set_qvel(torch.zeros((1, 1)))

    def button_pressed(self, name: str) -> bool:
        return self.button_depth(name) > BUTTON_PRESS_DEPTH

    def button_cap_top(self, name: str) -> np.ndarray:
        obj = self.objects[name]
        p = obj.visible_link.pose.p[0].cpu().numpy().astype(np.float64)
        return p + np.array([0, 0, 0.009])

    # ------------------------------------------------------------------ the clock
    def tick(self, action: np.ndarray | None = None, physics: bool = True) -> None:
        """Advance the clock by one control step: physics, then the new step's events and task
        logic, then judging.  The scene after a tick is the scene at ``self.clock``."""
        if physics:
            self._step_action(action if action is not None else self.hold_action())
        self.clock += 1
        self._elapsed_steps += 1
        self._apply_clock(self.clock)
        self.judge()

    def _apply_clock(self, t: int) -> None:
        for ev in self.events:
            if ev.active(t) or t == ev.end:
                ev.apply(self, t)
        self.on_tick(t)

    def blocking_event_active(self) -> bool:
        return any(ev.blocking and ev.active(self.clock) for ev in self.events)

    def judge(self) -> None:
        """RoboMME's sequential check: failure of the current subgoal, then its success."""
        if self.succeeded or self.failed or not self.judging:
            return
        reason = self.extra_failure()
        if not reason and self.stage < len(self.plan):
            step = self.plan[self.stage]
            if step.failure():
                reason = f"failed during '{step.name}'"
            elif step.success():
                self.stage += 1
        if reason:
            self.failed, self.fail_reason = True, reason
        elif self.stage >= len(self.plan):
            self.succeeded = True

    @property
    def done(self) -> bool:
        return self.succeeded or self.failed

    # ------------------------------------------------------------------ rendering and perception
    def capture(self, wrist: bool = True) -> dict[str, np.ndarray]:
        """Render the cameras; returns images, depth in metres, camera matrices and segmentation.
        ``wrist=False`` renders the front camera alone (about half the cost on the CPU) and leaves
        the wrist's images out."""
        if wrist:
            data = self._get_obs_sensor_data()
        else:
            for obj in self._hidden_objects:
                obj.hide_visual()
            self.scene.update_render(update_sensors=True, update_human_render_cameras=False)
            cam = self.scene.sensors["base_camera"]
            cam.capture()
            data = {"base_camera": cam.get_obs(rgb=True, depth=True, position=False, segmentation=True)}
        params = self.get_sensor_params()
        front = data["base_camera"]
        out = {
            "front_rgb": front["rgb"][0].cpu().numpy().astype(np.uint8),
            "front_depth": (front["depth"][0].cpu().numpy().astype(np.float32) / 1000.0),
            "front_intrinsic": params["base_camera"]["intrinsic_cv"][0].cpu().numpy().astype(np.float32),
            "front_extrinsic": params["base_camera"]["extrinsic_cv"][0].cpu().numpy().astype(np.float32),
            "wrist_intrinsic": params["hand_camera"]["intrinsic_cv"][0].cpu().numpy().astype(np.float32),
            "wrist_extrinsic": params["hand_camera"]["extrinsic_cv"][0].cpu().numpy().astype(np.float32),
            "_segmentation": front["segmentation"][0, ..., 0].cpu().numpy().astype(np.int32),
        }
        if wrist:
            out["wrist_rgb"] = data["hand_camera"]["rgb"][0].cpu().numpy().astype(np.uint8)
            out["wrist_depth"] = data["hand_camera"]["depth"][0].cpu().numpy().astype(np.float32) / 1000.0
        out.update(self.proprioception())
        return out

    def proprioception(self) -> dict[str, np.ndarray]:
        q = self.qpos()
        grip = float(q[7] + q[8]) if self.has_gripper else 0.0
        return {
            "ee_pose": self.tcp_pose().astype(np.float32),
            "joint_pos": q[:7].astype(np.float32),
            "gripper": np.array([grip], dtype=np.float32),
        }

    def _build_segmentation_index(self) -> dict[str, list[int]]:
        index: dict[str, list[int]] = {}
        by_entity_name = {}
        for name, obj in self.objects.items():
            if obj.visible_link is not None:
                by_entity_name[obj.visible_link.name] = name
            elif obj.kind == "peg":  # an articulation of links: all of them are the object
                for link in obj.entity.links:
                    by_entity_name[link.name] = name
            else:
                by_entity_name[obj.entity.name] = name
        self._link_seg: dict[str, list[int]] = {}  # a link's own segmentation ids, by link name
        for seg_id, ent in self.segmentation_id_map.items():
            name = by_entity_name.get(getattr(ent, "name", None))
            if name is not None:
                index.setdefault(name, []).append(int(seg_id))
                self._link_seg.setdefault(ent.name, []).append(int(seg_id))
        self._robot_seg_ids = {
            int(k)
            for k, ent in self.segmentation_id_map.items()
            if getattr(ent, "articulation", None) is self.agent.robot
        }
        return index

    def segment_ids(self, name: str) -> tuple[int, ...]:
        """The segmentation ids of an object (or of a link, ``"<peg>_<end>"``): what executors match
        the pixel under a subgoal's point against."""
        return tuple(self._seg_index.get(name, ()))

    def pixels_of(self, name: str, segmentation: np.ndarray) -> np.ndarray:
        ids = self._seg_index.get(name, [])
        return np.argwhere(np.isin(segmentation, ids)) if ids else np.zeros((0, 2), int)

    def link_at(self, name: str, point, segmentation: np.ndarray) -> str | None:
        """Which link of a multi-link object (a peg's ``head`` or ``tail``) the pixel lies on."""
        y = min(max(int(point[0]), 0), segmentation.shape[0] - 1)
        x = min(max(int(point[1]), 0), segmentation.shape[1] - 1)
        for link in getattr(self.objects[name].entity, "links", []):
            if int(segmentation[y, x]) in self._link_seg.get(link.name, ()):
                return link.name
        return None

    def peg_end_centre(self, name: str, end: str) -> np.ndarray:
        """World centre of a peg's ``head`` (+x) or ``tail`` (-x) link (the links' frames sit at the joint)."""
        obj = self.objects[name]
        p, q = actor_pq(obj.entity)
        w, x, y, z = q
        axis = np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])
        return p + (1.0 if end == "head" else -1.0) * obj.link_length / 2 * axis

    def link_centroid(self, link_name: str, segmentation: np.ndarray, min_pixels: int = 4):
        ids = self._link_seg.get(link_name, [])
        pix = np.argwhere(np.isin(segmentation, ids)) if ids else np.zeros((0, 2), int)
        if len(pix) < min_pixels:
            return None
        y, x = pix.mean(axis=0)
        return int(y), int(x)

    def centroid(self, name: str, segmentation: np.ndarray, min_pixels: int = 4):
        pix = self.pixels_of(name, segmentation)
        if len(pix) < min_pixels:
            return None
        y, x = pix.mean(axis=0)
        return int(y), int(x)

    def project(self, world: np.ndarray, extrinsic: np.ndarray, intrinsic: np.ndarray):
        cam = extrinsic[:3, :3] @ np.asarray(world, dtype=np.float64) + extrinsic[:3, 3]
        if cam[2] <= 1e-6:
            return None
        uvw = intrinsic @ cam
        return int(uvw[1] / uvw[2]), int(uvw[0] / uvw[2])

    def ground_point(self, name: str, frame: dict) -> tuple[int, int] | None:
        """The oracle's pixel for an object: its mask centroid, else its projected origin."""
        c = self.centroid(name, frame["_segmentation"])
        if c is None:
            obj = self.objects[name]
            if self.is_parked(obj.entity):
                return None
            c = self.project(self.position(name), frame["front_extrinsic"], frame["front_intrinsic"])
        return c

    def current_view(self, frame: dict) -> CurrentView:
        """The present moment as a well-trained perception sees it: visible objects by kind (no
        names, no ids, sorted by position so that list order carries no identity)."""
        seg = frame["_segmentation"]
        visible = []
        for name, obj in self.objects.items():
            if obj.kind == "marker":
                continue
            pix = self.pixels_of(name, seg)
            if len(pix) < 4:
                continue
            y, x = pix.mean(axis=0)
            visible.append(VisibleObject(obj.kind, (int(y), int(x)), obj.color, int(len(pix))))
        visible.sort(key=lambda o: (o.kind, o.pixel))
        held = self.held_object()
        tcp = self.tcp_pose()
        tcp_pix = self.project(tcp[:3], frame["front_extrinsic"], frame["front_intrinsic"])
        floor_pix = self.project(np.array([tcp[0], tcp[1], 0.0]), frame["front_extrinsic"], frame["front_intrinsic"])
        closed = bool(self.has_gripper and self.qpos()[7] < 0.035)
        return CurrentView(
            visible,
            held.kind if held else None,
            held.color if held else None,
            closed,
            tcp_pix,
            float(tcp[2]),
            floor_pix,
        )

    def held_object(self) -> SceneObject | None:
        if self.kinematic_grasp is not None:
            return self.kinematic_grasp
        for name, obj in self.objects.items():
            if obj.graspable and not self.is_parked(obj.entity) and self.is_grasped(name):
                return obj
        return None

    # ------------------------------------------------------------------ oracle
    def current_plan_step(self) -> PlanStep | None:
        return self.plan[self.stage] if self.stage < len(self.plan) else None

    def oracle_subgoal(self, frame: dict):
        from ..subgoal import POINT_VERBS, Subgoal

        step = self.current_plan_step()
        if step is None:
            return Subgoal("none", "All tasks completed")
        names = step.ground_names(frame)
        points = [self.ground_point(n, frame) for n in names]
        if names and all(p is not None for p in points):
            return Subgoal(step.verb, step.phrase, tuple(points))
        if step.verb in POINT_VERBS:  # what it acts on is off the table for now (it will come back)
            return Subgoal("wait", "remain static")
        return Subgoal(step.verb, step.name)

    def oracle_info(self, frame: dict) -> dict:
        step = self.current_plan_step()
        sg = self.oracle_subgoal(frame)
        info = {
            "subgoal": sg.text(),
            "subgoal_verb": sg.verb,
            "subgoal_points": [list(p) for p in sg.points],
            "simple_subgoal": step.name if step else "All tasks completed",
            "stage": self.stage,
            "plan": [s.name for s in self.plan],
            "clock": self.clock,
            "fail_reason": self.fail_reason,
            "params": copy.deepcopy(self.params),
        }
        info.update(self.oracle_state())
        return info
