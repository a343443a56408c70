"""Operations on simulator actors that both the tasks (their scripted events) and the executors
(the kinematic grasp) need: kept below both, so that neither imports the other for them."""

from __future__ import annotations

import numpy as np
import sapien
import torch


def set_actor_pose(actor, p, q=None) -> None:
    """Teleport an actor (or articulation root) and zero its velocities."""
    pose = sapien.Pose(
        p=np.asarray(p, dtype=np.float32), q=np.asarray(q if q is not None else [1, 0, 0, 0], dtype=np.float32)
    )
    actor.set_pose(pose)
    if hasattr(actor, "set_linear_velocity") and not is_kinematic(actor):
        actor.set_linear_velocity(torch.zeros(3))
        actor.set_angular_velocity(torch.zeros(3))


def is_kinematic(actor) -> bool:
    return getattr(actor, "px_body_type", "dynamic") != "dynamic"
