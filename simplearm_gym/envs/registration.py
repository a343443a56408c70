"""Registration of the tasks with Gymnasium (``SimpleARM/<Task>-v0``).

Plain data and gymnasium only: the ids are registered whether or not the simulator stack is
installed (``pip install simplearm-gym`` is the memory core alone), and ``gym.make`` of one of them
without ``simplearm-gym[sim]`` raises :class:`SimulatorNotInstalled` saying so.  Gymnasium is
imported inside :func:`register_all`, not here: under gymnasium < 1.0, ``import gymnasium`` loads
the ``gymnasium.envs`` entry point (this module's ``register_all``), which must find this module
complete even when it is ``import simplearm_gym`` that first imports gymnasium.
"""
from __future__ import annotations

import importlib
import importlib.util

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


#: What the tasks import (``simplearm-gym[sim]``); the memory core imports none of them.
SIM_MODULES = ("mani_skill", "sapien", "torch", "mplib", "transforms3d")
SIM_HINT = "pip install 'simplearm-gym[sim]'"


class SimulatorNotInstalled(ModuleNotFoundError):
    """A task was made without the simulator stack (``simplearm-gym[sim]``) installed."""


def missing_sim_modules() -> list[str]:
    """The modules of :data:`SIM_MODULES` that cannot be imported here."""
    missing = []
    for name in SIM_MODULES:
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            missing.append(name)
    return missing


def require_simulator(what: str = "a SimpleARM task") -> None:
    """Raise :class:`SimulatorNotInstalled`, naming the extra to install, unless the stack is here."""
    missing = missing_sim_modules()
    if missing:
        raise SimulatorNotInstalled(f"{what} needs the simulator stack, which is not installed "
                                    f"(missing: {', '.join(missing)}): {SIM_HINT}", name=missing[0])


def env_id(task: str) -> str:
    return f"SimpleARM/{task}-v0"


def task_class(task: str):
    if task not in TASK_MODULES:
        raise ValueError(f"task {task!r} is not implemented; available: {', '.join(TASK_MODULES)}")
    require_simulator(f"task {task}")
    module, cls = TASK_MODULES[task]
    return getattr(importlib.import_module(module), cls)


def make_task_env(task: str, **kwargs):
    require_simulator(env_id(task))
    from .env import SimpleARMEnv

    return SimpleARMEnv(task_class(task), **kwargs)


def register_all() -> None:
    """Register every implemented task; safe to call more than once (entry point and import)."""
    from gymnasium.envs.registration import register, registry

    for task in TASK_MODULES:
        if env_id(task) in registry:
            continue
        register(id=env_id(task), entry_point="simplearm_gym.envs.registration:make_task_env",
                     kwargs={"task": task}, disable_env_checker=True, order_enforce=True)
