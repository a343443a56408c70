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
from dataclasses import dataclass


@dataclass(frozen=True)
class TaskInfo:
    """One task: its name, suite, place in the seed order, and where its class lives."""

    name: str
    suite: str
    seed_index: int  # 1-based place in the seed order (RoboMME's task list): fixes its episodes' seeds
    module: str
    cls: str
    #: one of the sixteen RoboMME-style benchmark tasks: ``all`` and the suite names expand to these;
    #: a task of ours beyond them is named on its own, or with ``extra``
    benchmark: bool = True


#: Every task, once: the one table that names, suites, seed order and classes come from.
#: Append-only: a new task takes the next ``seed_index``, so that no existing task's episodes change.
TASK_TABLE = (
    TaskInfo("VideoUnmask", "Permanence", 6, "simplearm_gym.envs.permanence.video_unmask", "VideoUnmaskEnv"),
    TaskInfo(
        "VideoUnmaskSwap", "Permanence", 5, "simplearm_gym.envs.permanence.video_unmask_swap", "VideoUnmaskSwapEnv"
    ),
    TaskInfo("ButtonUnmask", "Permanence", 8, "simplearm_gym.envs.permanence.button_unmask", "ButtonUnmaskEnv"),
    TaskInfo(
        "ButtonUnmaskSwap", "Permanence", 7, "simplearm_gym.envs.permanence.button_unmask_swap", "ButtonUnmaskSwapEnv"
    ),
    TaskInfo("BinFill", "Counting", 4, "simplearm_gym.envs.counting.bin_fill", "BinFillEnv"),
    TaskInfo("PickXtimes", "Counting", 1, "simplearm_gym.envs.counting.pick_xtimes", "PickXtimesEnv"),
    TaskInfo("SwingXtimes", "Counting", 3, "simplearm_gym.envs.counting.swing_xtimes", "SwingXtimesEnv"),
    TaskInfo("StopCube", "Counting", 2, "simplearm_gym.envs.counting.stop_cube", "StopCubeEnv"),
    TaskInfo("PickHighlight", "Reference", 12, "simplearm_gym.envs.reference.pick_highlight", "PickHighlightEnv"),
    TaskInfo("VideoRepick", "Reference", 9, "simplearm_gym.envs.reference.video_repick", "VideoRepickEnv"),
    TaskInfo(
        "VideoPlaceButton", "Reference", 10, "simplearm_gym.envs.reference.video_place_button", "VideoPlaceButtonEnv"
    ),
    TaskInfo(
        "VideoPlaceOrder", "Reference", 11, "simplearm_gym.envs.reference.video_place_order", "VideoPlaceOrderEnv"
    ),
    TaskInfo("MoveCube", "Imitation", 14, "simplearm_gym.envs.imitation.move_cube", "MoveCubeEnv"),
    TaskInfo("InsertPeg", "Imitation", 13, "simplearm_gym.envs.imitation.insert_peg", "InsertPegEnv"),
    TaskInfo("PatternLock", "Imitation", 15, "simplearm_gym.envs.imitation.pattern_lock", "PatternLockEnv"),
    TaskInfo("RouteStick", "Imitation", 16, "simplearm_gym.envs.imitation.route_stick", "RouteStickEnv"),
    TaskInfo("PickTally", "Counting", 17, "simplearm_gym.envs.counting.pick_tally", "PickTallyEnv", benchmark=False),
)
SUITE_ORDER = ("Counting", "Permanence", "Reference", "Imitation")
#: derived from the table: task -> (module, class); suite -> tasks; the seed order
TASK_MODULES = {t.name: (t.module, t.cls) for t in TASK_TABLE}
SUITES = {suite: tuple(t.name for t in TASK_TABLE if t.suite == suite and t.benchmark) for suite in SUITE_ORDER}
#: our tasks beyond the benchmark's sixteen (``--tasks extra``)
EXTRA_TASKS = tuple(t.name for t in TASK_TABLE if not t.benchmark)
SEED_ORDER = tuple(t.name for t in sorted(TASK_TABLE, key=lambda t: t.seed_index))


def expand_tasks(names) -> list[str]:
    """Task names, with suite names, ``all`` (the sixteen benchmark tasks) and ``extra`` (ours beyond
    them) expanded, in suite order and without repeats."""
    out: list[str] = []
    for name in names:
        if name == "all":
            group = [t for suite in SUITES.values() for t in suite]
        elif name == "extra":
            group = list(EXTRA_TASKS)
        elif name in SUITES:
            group = list(SUITES[name])
        elif name in TASK_MODULES:
            group = [name]
        else:
            raise ValueError(
                f"task {name!r} is not a task or a suite; accepted: 'all', 'extra', "
                f"{', '.join(SUITES)}, "
                f"{', '.join(TASK_MODULES)}"
            )
        out += [t for t in group if t not in out]
    return out


def suite_of(task: str) -> str:
    """The benchmark suite of a task; ``"extra"`` for ours beyond the sixteen (reports keep them apart)."""
    info = next((t for t in TASK_TABLE if t.name == task), None)
    return "" if info is None else info.suite if info.benchmark else "extra"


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
        raise SimulatorNotInstalled(
            f"{what} needs the simulator stack, which is not installed (missing: {', '.join(missing)}): {SIM_HINT}",
            name=missing[0],
        )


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
        register(
            id=env_id(task),
            entry_point="simplearm_gym.envs.registration:make_task_env",
            kwargs={"task": task},
            disable_env_checker=True,
            order_enforce=True,
        )
