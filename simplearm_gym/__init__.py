"""simplearm-gym: SimpleARM memory for robot policies, as a Gymnasium plugin.

``import simplearm_gym`` registers ``SimpleARM/<Task>-v0`` for every implemented task and imports
no simulator: the memory core (``simplearm_gym.memory``, ``simplearm_gym.wrappers``) needs only
gymnasium, numpy and OpenCV.  Making a task needs the simulator stack, ``pip install
'simplearm-gym[sim]'``; without it ``gym.make("SimpleARM/...")`` raises ``SimulatorNotInstalled``.
"""

__version__ = "0.1.0"

from .envs.registration import SUITES, TASK_MODULES, register_all

register_all()

#: The sixteen task names by suite (those implemented are in ``IMPLEMENTED_TASKS``).
TASKS = SUITES
IMPLEMENTED_TASKS = tuple(TASK_MODULES)

__all__ = ["TASKS", "IMPLEMENTED_TASKS", "register_all", "__version__"]


def __getattr__(name):  # MemoryWrapper on first use, so that `import simplearm_gym` stays light
    if name == "MemoryWrapper":
        from .wrappers.memory import MemoryWrapper

        return MemoryWrapper
    raise AttributeError(name)
