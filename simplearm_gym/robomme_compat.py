"""Run the real RoboMME benchmark on stock mani-skill 3.0.1 instead of the ManiSkill fork it pins.

RoboMME's fork differs from stock 3.0.1 where RoboMME notices it:

* Stick robot (``panda_stick``, PatternLock and RouteStick): stock has no ``camera_link`` and no
  hand camera, but RoboMME reads ``sensor_data["hand_camera"]`` every frame. ``install()`` registers
  a ``panda_stick`` whose URDF carries the realsense mount of stock ``panda_v3.urdf`` (as the fork's
  stick URDF does: the gripper's mount, on the same ``panda_hand`` link) and a 256x256 hand camera on
  ``camera_link``; its SRDF adds panda_v3's camera collision exclusions, so mplib plans as before.
* ``panda_wristcam``: stock renders the hand camera at 128x128, RoboMME's data is 256x256.
* ``PandaStickMotionPlanningSolver.__init__`` forwards ``visualize_target_grasp_pose`` positionally
  to a base class that has no such parameter (TypeError on every stick task); the fixed constructor
  takes RoboMME's arguments and forwards only those the base accepts.

Importing this module changes nothing and imports only the standard library; ``install()`` applies
the patches (idempotent, marked on the patched objects, so two copies of this module cannot patch
twice). How it is applied: ``scripts/setup_robomme.sh`` writes a ``.pth`` file into the RoboMME venv
that loads this file by path at interpreter start and calls ``install_on_robomme_import()``, which
runs ``install()`` the first time ``robomme`` is imported; RoboMME's own scripts need no change, and
interpreters that never import RoboMME never import mani_skill. Our entry points (scripts/record_robomme.py)
also call ``install()`` explicitly. Nothing in ``simplearm_gym.memory`` or ``simplearm_gym.wrappers``
imports this module: it belongs to the RoboMME venv only.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

# the .pth hook loads this file at every interpreter start: the other imports wait for install()

#: RoboMME's image size (front and wrist cameras, its HDF5 data and its fork's agents).
CAMERA_SIZE = 256
_MARK = "_simplearm_robomme_compat"
# the realsense mount of stock panda_v3.urdf, in parent-to-child order
_MOUNT_JOINTS = ("realsense_joint", "camera_link_joint")


def installed() -> bool:
    """Whether ``install()`` has run in this interpreter (in any copy of this module)."""
    if "mani_skill" not in sys.modules:
        return False
    from mani_skill.agents.registration import REGISTERED_AGENTS
    from mani_skill.examples.motionplanning.panda.motionplanner_stick import PandaStickMotionPlanningSolver

    agents = all(getattr(REGISTERED_AGENTS[u].agent_cls, _MARK, False) for u in ("panda_stick", "panda_wristcam"))
    return agents and getattr(PandaStickMotionPlanningSolver.__init__, _MARK, False)


def install() -> None:
    """Bridge stock mani-skill 3.0.1 to what RoboMME expects; safe to call more than once."""
    _register_agents()
    _fix_stick_solver()


def install_on_robomme_import() -> None:
    """Arm a one-shot import hook that runs ``install()`` before ``robomme`` is first imported."""
    if "robomme" in sys.modules:
        install()
    elif not any(
        isinstance(f, _RoboMMEImportHook) or type(f).__name__ == _RoboMMEImportHook.__name__ for f in sys.meta_path
    ):
        sys.meta_path.insert(0, _RoboMMEImportHook())


class _RoboMMEImportHook:  # a meta path finder (importlib.abc.MetaPathFinder's protocol)
    """Finds nothing; the first lookup of ``robomme`` removes the hook and installs the patches."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname == "robomme" and self in sys.meta_path:
            sys.meta_path.remove(self)
            install()
        return None


# -- agents ---------------------------------------------------------------------------------------


def _register_agents() -> None:
    import copy

    from mani_skill.agents.registration import REGISTERED_AGENTS

    stick, wristcam = REGISTERED_AGENTS["panda_stick"], REGISTERED_AGENTS["panda_wristcam"]
    if not getattr(stick.agent_cls, _MARK, False):
        REGISTERED_AGENTS["panda_stick"] = copy.copy(stick)
        REGISTERED_AGENTS["panda_stick"].agent_cls = _stick_with_camera(stick.agent_cls)
    if not getattr(wristcam.agent_cls, _MARK, False):
        REGISTERED_AGENTS["panda_wristcam"] = copy.copy(wristcam)
        REGISTERED_AGENTS["panda_wristcam"].agent_cls = _wristcam_resized(wristcam.agent_cls)


def _hand_camera(link):
    import numpy as np
    import sapien
    from mani_skill.sensors.camera import CameraConfig

    # as stock panda_wristcam mounts it, at RoboMME's size
    return CameraConfig(
        uid="hand_camera",
        pose=sapien.Pose(p=[0, 0, 0], q=[1, 0, 0, 0]),
        width=CAMERA_SIZE,
        height=CAMERA_SIZE,
        fov=np.pi / 2,
        near=0.01,
        far=100,
        mount=link,
    )


def _stick_with_camera(base):
    from pathlib import Path

    urdf = _stick_urdf_with_camera(Path(base.urdf_path))

    class PandaStickHandCamera(base):
        """Stock panda_stick with panda_v3's realsense mount and a 256x256 hand camera."""

        urdf_path = str(urdf)

        @property
        def _sensor_configs(self):
            return [*super()._sensor_configs, _hand_camera(self.robot.links_map["camera_link"])]

    setattr(PandaStickHandCamera, _MARK, True)
    return PandaStickHandCamera


def _wristcam_resized(base):
    class PandaWristCam256(base):
        """Stock panda_wristcam with the hand camera at RoboMME's 256x256."""

        @property
        def _sensor_configs(self):
            configs = list(super()._sensor_configs)
            for config in configs:
                if config.uid == "hand_camera":
                    config.width = config.height = CAMERA_SIZE
            return configs

    setattr(PandaWristCam256, _MARK, True)
    return PandaWristCam256


def _stick_urdf_with_camera(stick_urdf: Path) -> Path:
    """Write (once, keyed by content) the stick URDF plus the camera mount, and its SRDF; return the URDF."""
    import copy
    import hashlib
    import xml.etree.ElementTree as ET

    asset_dir = stick_urdf.parent
    gripper_urdf, gripper_srdf = asset_dir / "panda_v3.urdf", asset_dir / "panda_v3.srdf"
    robot = ET.parse(stick_urdf).getroot()
    gripper = ET.parse(gripper_urdf).getroot()
    joints = {j.get("name"): j for j in gripper.findall("joint")}
    links = {link.get("name"): link for link in gripper.findall("link")}
    present = {link.get("name") for link in robot.findall("link")}
    for name in _MOUNT_JOINTS:
        joint = joints[name]
        parent, child = joint.find("parent").get("link"), joint.find("child").get("link")
        if parent not in present:
            raise RuntimeError(f"{stick_urdf}: no link {parent!r} to mount the camera on")
        robot.append(copy.deepcopy(joint))
        robot.append(copy.deepcopy(links[child]))
        present.add(child)
    for material in gripper.findall("material"):  # the mount's visual names panda_v3's materials
        if material.get("name") not in {m.get("name") for m in robot.findall("material")}:
            robot.insert(0, copy.deepcopy(material))
    urdf_text = ET.tostring(robot, encoding="unicode")

    srdf = ET.parse(stick_urdf.with_suffix(".srdf")).getroot()
    have = {frozenset((d.get("link1"), d.get("link2"))) for d in srdf.findall("disable_collisions")}
    for rule in ET.parse(gripper_srdf).getroot().findall("disable_collisions"):
        pair = frozenset((rule.get("link1"), rule.get("link2")))
        if "camera_link" in pair and pair <= present and pair not in have:
            srdf.append(copy.deepcopy(rule))
    srdf_text = ET.tostring(srdf, encoding="unicode")

    digest = hashlib.sha1((str(asset_dir) + urdf_text + srdf_text).encode()).hexdigest()[:12]
    out = _cache_dir() / f"panda_stick_camera_{digest}.urdf"
    # mesh paths stay relative (mplib joins them to the URDF's folder, absolute ones included), so the
    # stock mesh folders are linked next to the generated file rather than writing into site-packages
    for top in sorted({m.get("filename").split("/")[0] for m in robot.iter("mesh")}):
        link = out.parent / top
        if not link.exists():
            try:
                os.symlink(asset_dir / top, link)
            except FileExistsError:  # another process was first
                pass
        elif link.resolve() != (asset_dir / top).resolve():
            raise RuntimeError(f"{link} points elsewhere than {asset_dir / top}")
    # mplib reads the SRDF next to the URDF (same name, .srdf)
    for path, text in ((out.with_suffix(".srdf"), srdf_text), (out, urdf_text)):
        if not path.exists():
            _write_atomic(path, text)
    return out


def _cache_dir() -> Path:
    """One folder per mani_skill install (its mesh links point into that install)."""
    import hashlib
    from pathlib import Path

    import mani_skill

    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    tag = hashlib.sha1(os.path.dirname(mani_skill.__file__).encode()).hexdigest()[:8]
    path = Path(root) / "simplearm_gym" / "robomme_compat" / f"mani_skill-{mani_skill.__version__}-{tag}"
    path.mkdir(parents=True, exist_ok=True)
    return path


def _write_atomic(path: Path, text: str) -> None:  # parallel recorders may create it at once
    import tempfile

    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w") as handle:
        handle.write('<?xml version="1.0" ?>\n' + text + "\n")
    os.replace(tmp, path)


# -- stick motion planner -------------------------------------------------------------------------


def _fix_stick_solver() -> None:
    from mani_skill.examples.motionplanning.panda import motionplanner_stick

    Solver = motionplanner_stick.PandaStickMotionPlanningSolver

    if getattr(Solver.__init__, _MARK, False):
        return
    import inspect

    base_init = Solver.__mro__[1].__init__
    accepted = set(inspect.signature(base_init).parameters) - {"self", "env"}

    def __init__(
        self,
        env,
        debug=False,
        vis=True,
        base_pose=None,
        visualize_target_grasp_pose=True,
        print_env_info=True,
        joint_vel_limits=0.9,
        joint_acc_limits=0.9,
    ):
        # visualize_target_grasp_pose: a gripper's grasp preview, meaningless for the stick
        given = dict(
            debug=debug,
            vis=vis,
            base_pose=base_pose,
            visualize_target_grasp_pose=visualize_target_grasp_pose,
            print_env_info=print_env_info,
            joint_vel_limits=joint_vel_limits,
            joint_acc_limits=joint_acc_limits,
        )
        base_init(self, env, **{k: v for k, v in given.items() if k in accepted})

    setattr(__init__, _MARK, True)
    __init__.__qualname__ = f"{Solver.__qualname__}.__init__"
    Solver.__init__ = __init__
