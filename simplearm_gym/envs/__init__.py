"""The SimpleARM memory tasks on ManiSkill3."""

from .registration import SUITES, TASK_MODULES, env_id, register_all, task_class

register_all()

__all__ = ["SUITES", "TASK_MODULES", "env_id", "register_all", "task_class"]
