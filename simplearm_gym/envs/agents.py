"""Robots of our own: the stick Panda with a hand camera, and the Panda with a 256x256 wrist camera.

Stock ``panda_stick`` has no camera and stock ``panda_wristcam`` renders at 128x128; RoboMME's fork
changes both, so we register variants rather than patching ManiSkill.
"""

from __future__ import annotations

import numpy as np
import sapien
from mani_skill.agents.registration import REGISTERED_AGENTS, register_agent
from mani_skill.agents.robots.panda.panda_stick import PandaStick
from mani_skill.agents.robots.panda.panda_wristcam import PandaWristCam
from mani_skill.sensors.camera import CameraConfig

WRIST_RESOLUTION = 256
HOME_QPOS = np.array([0.0, 0.0, 0.0, -np.pi / 2, 0.0, np.pi / 2, np.pi / 4])
FINGERS_OPEN = 0.04


def _register(cls):
    return cls if cls.uid in REGISTERED_AGENTS else register_agent()(cls)


@_register
class SimpleARMPanda(PandaWristCam):
    """Panda with a parallel gripper and a 256x256 wrist camera on ``camera_link``."""

    uid = "simplearm_panda_wristcam"

    @property
    def _sensor_configs(self):
        return [
            CameraConfig(
                uid="hand_camera",
                pose=sapien.Pose(),
                width=WRIST_RESOLUTION,
                height=WRIST_RESOLUTION,
                fov=np.pi / 2,
                near=0.01,
                far=100,
                mount=self.robot.links_map["camera_link"],
            )
        ]


@_register
class SimpleARMPandaStick(PandaStick):
    """Panda ending in a rigid stick, with a hand camera looking down the stick."""

    uid = "simplearm_panda_stick"

    @property
    def _sensor_configs(self):
        # camera +x (its optical axis) along the hand's +z (towards the stick tip), offset sideways
        return [
            CameraConfig(
                uid="hand_camera",
                pose=sapien.Pose(p=[0.06, 0, 0.0], q=[0.7071068, 0, -0.7071068, 0]),
                width=WRIST_RESOLUTION,
                height=WRIST_RESOLUTION,
                fov=np.pi / 2,
                near=0.01,
                far=100,
                mount=self.robot.links_map["panda_hand"],
            )
        ]
