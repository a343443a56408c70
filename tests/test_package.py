"""The package registers its environments and keeps its layers apart."""

import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

import gymnasium as gym

import simplearm_gym

ROOT = Path(__file__).resolve().parent.parent


def test_ids_are_registered_on_import():
    for task in simplearm_gym.IMPLEMENTED_TASKS:
        assert f"SimpleARM/{task}-v0" in gym.registry
    assert sum(len(v) for v in simplearm_gym.TASKS.values()) == 16


def test_gymnasium_entry_point_is_declared():
    eps = [e for e in entry_points(group="gymnasium.envs") if e.value.startswith("simplearm_gym")]
    assert eps and eps[0].load() is simplearm_gym.register_all


def test_module_prefixed_id_imports_the_package():
    code = "import gymnasium as gym, sys; gym.make('simplearm_gym:SimpleARM/SwingXtimes-v0'); print('ok')"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.stdout.strip().endswith("ok"), out.stderr[-2000:]


def test_importing_the_package_does_not_import_the_simulator():
    code = "import sys, simplearm_gym; print('mani_skill' in sys.modules, 'sapien' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.split() == ["False", "False"]


def test_setup_script_is_idempotent():
    for _ in range(2):  # the first run brings the environment up to date; the second changes nothing
        out = subprocess.run(
            ["bash", str(ROOT / "scripts" / "setup.sh")], capture_output=True, text=True, timeout=900, cwd=ROOT
        )
        assert out.returncode == 0, out.stderr[-2000:]
    assert "already installed" in out.stdout and "up to date" in out.stdout, out.stdout


def test_cli_lists_tasks_and_documents_demo():
    out = subprocess.run(
        [sys.executable, "-m", "simplearm_gym.cli", "tasks"], capture_output=True, text=True, timeout=120
    )
    names = [t for suite in simplearm_gym.TASKS.values() for t in suite]
    assert len(names) == 16 and all(t in out.stdout for t in names)
    assert "(planned)" not in out.stdout  # all sixteen are implemented
    out = subprocess.run(
        [sys.executable, "-m", "simplearm_gym.cli", "demo", "--help"], capture_output=True, text=True, timeout=120
    )
    assert "--executor" in out.stdout and "--agents" in out.stdout


def test_every_task_class_agrees_with_the_task_table():
    from simplearm_gym.envs.registration import TASK_TABLE, task_class

    for info in TASK_TABLE:
        cls = task_class(info.name)
        assert (cls.__name__, cls.task_name, cls.suite) == (info.cls, info.name, info.suite)
