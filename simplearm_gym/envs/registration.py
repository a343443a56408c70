"""Registration of the tasks with Gymnasium (``SimpleARM/<Task>-v0``)."""
from __future__ import annotations

import importlib

from gymnasium.envs.registration import register, registry

#: Tasks implemented so far, by suite, with the module and class of each.
TASK_MODULES = {
    "VideoUnmask": ("simplearm_gym.envs.permanence.video_unmask", "VideoUnmaskEnv"),
    "VideoUnmaskSwap": ("simplearm_gym.envs.permanence.video_unmask_swap", "VideoUnmaskSwapEnv"),
    "ButtonUnmask": ("simplearm_gym.envs.permanence.button_unmask", "ButtonUnmaskEnv"),
    "ButtonUnmaskSwap": ("simplearm_gym.envs.permanence.button_unmask_swap", "ButtonUnmaskSwapEnv"),
    "BinFill": ("simplearm_gym.envs.counting.bin_fill", "BinFillEnv"),
    "PickXtimes": ("simplearm_gym.envs.counting.pick_xtimes", "PickXtimesEnv"),
    "SwingXtimes": ("simplearm_gym.envs.counting.swing_xtimes", "SwingXtimesEnv"),
    "StopCube": ("simplearm_gym.envs.counting.stop_cube", "StopCubeEnv"),
    "PickHighlight": ("simplearm_gym.envs.reference.pick_highlight", "PickHighlightEnv"),
    "VideoRepick": ("simplearm_gym.envs.reference.video_repick", "VideoRepickEnv"),
    "VideoPlaceButton": ("simplearm_gym.envs.reference.video_place_button", "VideoPlaceButtonEnv"),
    "VideoPlaceOrder": ("simplearm_gym.envs.reference.video_place_order", "VideoPlaceOrderEnv"),
    "MoveCube": ("simplearm_gym.envs.imitation.move_cube", "MoveCubeEnv"),
    "InsertPeg": ("simplearm_gym.envs.imitation.insert_peg", "InsertPegEnv"),
    "PatternLock": ("simplearm_gym.envs.imitation.pattern_lock", "PatternLockEnv"),
    "RouteStick": ("simplearm_gym.envs.imitation.route_stick", "RouteStickEnv"),
}
SUITES = {
    "Counting": ("BinFill", "PickXtimes", "SwingXtimes", "StopCube"),
    "Permanence": ("VideoUnmask", "VideoUnmaskSwap", "ButtonUnmask", "ButtonUnmaskSwap"),
    "Reference": ("PickHighlight", "VideoRepick", "VideoPlaceButton", "VideoPlaceOrder"),
    "Imitation": ("MoveCube", "InsertPeg", "PatternLock", "RouteStick"),
}


def env_id(task: str) -> str:
    return f"SimpleARM/{task}-v0"


def task_class(task: str):
    if task not in TASK_MODULES:
        raise ValueError(f"task {task!r} is not implemented; available: {', '.join(TASK_MODULES)}")
    module, cls = TASK_MODULES[task]
    return getattr(importlib.import_module(module), cls)


def make_task_env(task: str, **kwargs):
    from .env import SimpleARMEnv

    return SimpleARMEnv(task_class(task), **kwargs)


def register_all() -> None:
    """Register every implemented task; safe to call more than once (entry point and import)."""
    for task in TASK_MODULES:
        if env_id(task) in registry:
            continue
        register(id=env_id(task), entry_point="simplearm_gym.envs.registration:make_task_env",
                     kwargs={"task": task}, disable_env_checker=True, order_enforce=True)
