"""The core install (``pip install simplearm-gym``, no ``[sim]``): the memory, the wrappers and the
evaluation code import and run with the simulator stack absent.

Each test runs a subprocess whose ``sys.meta_path`` starts with a finder that refuses the
simulator's packages (and the other sim-only ones), as if they were not installed, and records every
attempt to import one.  The scenario is a RoboMME-format environment drawn with numpy (a top-down
camera over an orange table: a grey button, two grey containers, a blue cube that one of them comes
down over in the conditioning video), wrapped with ``MemoryWrapper(adapter="robomme", composer=...)``.
It uses only what gymnasium 0.29 offers, so the same file also checks a RoboMME-like environment
(gymnasium 0.29.1, numpy 1.26.4, no mani-skill): run it there with pytest.
"""

from __future__ import annotations

import ast
import json
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: What the core must never import: the simulator stack and the packages only the tasks, executors,
#: videos, progress bars, plots and Ray use.
BLOCKED = (
    "mani_skill",
    "sapien",
    "torch",
    "mplib",
    "transforms3d",
    "imageio",
    "imageio_ffmpeg",
    "matplotlib",
    "tqdm",
    "ray",
)
BLOCKER = f"""
import sys
class SimulatorBlocker:
    attempts = []  # (blocked module, the module whose code asked for it)
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in {BLOCKED!r}:
            frame = sys._getframe(1)
            while frame and frame.f_globals.get('__name__', '').startswith(('importlib', '_frozen_importlib')):
                frame = frame.f_back
            self.attempts.append((name, frame.f_globals.get('__name__', '') if frame else ''))
            raise ModuleNotFoundError(f"No module named {{name!r}} (blocked: core install)", name=name)
        return None
BLOCK = SimulatorBlocker()
sys.meta_path.insert(0, BLOCK)
"""
INSTRUCTION = "first press the button, then pick up the container hiding the blue cube"


def run_blocked(body: str, timeout: int = 120) -> dict:
    """Run ``body`` (which sets ``result``, a JSON-able dict) under the blocker; return ``result``
    with ``attempts`` (the blocked imports tried) and ``leaked`` (blocked packages in sys.modules)."""
    code = (
        BLOCKER + body + "\nimport json\n"
        "result['attempts'] = BLOCK.attempts\n"
        f"result['leaked'] = sorted(m for m in sys.modules if m.split('.')[0] in {BLOCKED!r})\n"
        "print('RESULT ' + json.dumps(result))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("RESULT ")]
    assert out.returncode == 0 and lines, f"rc={out.returncode}\n{out.stdout[-2000:]}\n{out.stderr[-4000:]}"
    return json.loads(lines[-1][len("RESULT ") :])


# ------------------------------------------------------------------------------ the fake RoboMME scene
# run inside the blocked subprocess (through runpy), so everything is imported here, lazily
H = W = 128
BUTTON = (40, 96)  # pixel centre; a disc of radius 6, 3 cm high
CUBE = (76, 30)  # top-left corner of the blue cube, 5 x 5 px (4 cm at 1 m) and 4 cm high: as tall as wide
UNDER = (72, 26)  # the container that comes down over the cube, 16 x 16 px, 6 cm high
OTHER = (72, 80)  # the other container


def _camera():
    import numpy as np

    K = np.array([[128.0, 0, 64], [0, 128.0, 64], [0, 0, 1]])
    E = np.array([[1.0, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 1]])  # 1 m above the table, looking down
    return K, E


def _world(pixel, height):
    """World xy of a pixel's centre at ``height`` above the table, for that camera."""
    d = 1.0 - height
    return (pixel[1] + 0.5 - 64) / 128 * d, -(pixel[0] + 0.5 - 64) / 128 * d


def _view(cube: bool, containers, ee=(0.0, 0.0, 0.5), fingers=0.04):
    """One RoboMME frame: (rgb, depth in int16 mm, eef [x, y, z, r, p, y], fingers)."""
    import numpy as np

    rgb = np.empty((H, W, 3), np.uint8)
    rgb[:] = (200, 110, 40)  # the orange table (saturated: never grey)
    depth = np.full((H, W), 1000, np.int16)
    ys, xs = np.ogrid[:H, :W]
    disc = (ys - BUTTON[0]) ** 2 + (xs - BUTTON[1]) ** 2 <= 36
    rgb[disc], depth[disc] = 150, 970
    if cube:
        rgb[CUBE[0] : CUBE[0] + 5, CUBE[1] : CUBE[1] + 5] = (20, 20, 220)
        depth[CUBE[0] : CUBE[0] + 5, CUBE[1] : CUBE[1] + 5] = 960
    for y, x in containers:
        rgb[y : y + 16, x : x + 16], depth[y : y + 16, x : x + 16] = 170, 940
    eef = np.array([*ee, np.pi, 0.0, 0.0])
    return rgb, depth[..., None], eef, np.array([fingers, fingers])


def _robomme_obs(views):
    _, E = _camera()
    return {
        "front_rgb_list": [v[0] for v in views],
        "front_depth_list": [v[1] for v in views],
        "eef_state_list": [v[2] for v in views],
        "gripper_state_list": [v[3] for v in views],
        "front_camera_extrinsic_list": [E for _ in views],
    }


def _robomme_info():
    K, _ = _camera()
    return {
        "task_goal": [INSTRUCTION, "another phrasing"],
        "status": "ongoing",
        "front_camera_intrinsic": K,
        "available_multi_choices": [
            {"label": "a", "action": "pick up the container", "need_parameter": True},
            {"label": "b", "action": "press the button", "need_parameter": True},
            {"label": "c", "action": "remain static", "need_parameter": False},
        ],
    }


def _fake_robomme(gym_env: bool):
    """RoboMME's interface (reset/step with list-valued observations), as a ``gymnasium.Env`` of the
    installed gymnasium (RoboMME's own case, on 0.29) or as a plain object (a foreign environment)."""
    import gymnasium as gym

    class FakeRoboMME(gym.Env if gym_env else object):
        metadata = {}
        observation_space = gym.spaces.Dict({})
        action_space = gym.spaces.Text(256)

        def __init__(self):
            self.actions = []

        def reset(self, *, seed=None, options=None):
            # the conditioning video: the cube seen, then a container comes down over it
            views = [_view(True, [OTHER]), _view(True, [OTHER]), _view(False, [UNDER, OTHER])]
            return _robomme_obs(views), _robomme_info()

        def step(self, action):
            self.actions.append(action)
            bx, by = _world(BUTTON, 0.03)
            views = [_view(False, [UNDER, OTHER], (bx, by, z), fingers=0.0) for z in (0.15, 0.02, 0.15)]
            views.append(_view(False, [UNDER, OTHER]))  # back home: the current view
            return _robomme_obs(views), 0.0, False, False, _robomme_info()

    return FakeRoboMME()


def core_scenario(gym_env: bool) -> dict:
    """Import the core, compile the instruction, run the memory for a reset and a step."""
    import importlib
    import pkgutil

    import simplearm_gym  # first, before gymnasium: under gymnasium < 1.0 that loads our entry point

    modules = []
    for pkg in ("memory", "wrappers", "eval"):
        for m in pkgutil.iter_modules(importlib.import_module(f"simplearm_gym.{pkg}").__path__):
            if m.name != "__main__":
                modules.append(importlib.import_module(f"simplearm_gym.{pkg}.{m.name}").__name__)
    import gymnasium as gym
    import numpy as np

    import simplearm_gym.subgoal  # noqa: F401
    from simplearm_gym.memory.spec import compile_instruction
    from simplearm_gym.wrappers.memory import MemoryWrapper
    from simplearm_gym.wrappers.robomme import RoboMMEAdapter  # noqa: F401

    spec = compile_instruction(INSTRUCTION)
    proposals = []

    def composer(obs):  # a user's composer, always wrong here: the other container, button not pressed
        proposals.append(obs["subgoal"])
        return f"pick up the container at <{OTHER[0] + 8}, {OTHER[1] + 8}>"

    env = MemoryWrapper(_fake_robomme(gym_env), adapter="robomme", composer=composer)
    obs, info = env.reset(seed=0)
    first = {
        "subgoal": obs["subgoal"],
        "rewritten": info["memory"]["rewritten"],
        "proposal": info["memory"]["proposal"],
        "verb": int(obs["subgoal_verb"]),
        "point": [int(v) for v in obs["subgoal_point"]],
        "instruction": obs["instruction"],
        "depth_dtype": str(obs["front_depth"].dtype),
        "demonstration": [f["demonstration"] for f in info["frames"]],
    }
    obs, reward, terminated, truncated, info = env.step(obs["subgoal"])
    second = {
        "subgoal": obs["subgoal"],
        "rewritten": info["memory"]["rewritten"],
        "state": {k: info["memory"]["state"][k] for k in ("buttons_pressed", "target", "binding")},
    }
    return {
        "gymnasium": gym.__version__,
        "numpy": np.__version__,
        "modules": modules,
        "registered": sum(f"SimpleARM/{t}-v0" in gym.registry for t in simplearm_gym.IMPLEMENTED_TASKS),
        "tasks": sum(len(v) for v in simplearm_gym.TASKS.values()),
        "family": spec.family,
        "counter": [spec.counters[0].event, spec.counters[0].target],
        "relation": [spec.relations[0].relation, list(spec.relations[0].colors)],
        "wrapped_directly": not hasattr(env.env, "inner"),
        "proposals": proposals,
        "reset": first,
        "step": second,
    }


def make_task_scenario() -> dict:
    import gymnasium as gym

    import simplearm_gym  # noqa: F401

    try:
        gym.make("SimpleARM/SwingXtimes-v0")
    except Exception as e:  # noqa: BLE001 - reported to the test
        return {"error": type(e).__name__, "message": str(e), "import_error": isinstance(e, ImportError)}
    return {"error": None}


def _call(function: str, *args) -> str:
    return (
        f"import runpy\nns = runpy.run_path({str(Path(__file__).resolve())!r})\nresult = ns[{function!r}](*{args!r})\n"
    )


# ------------------------------------------------------------------------------------------ tests
@pytest.mark.parametrize("gym_env", [True, False], ids=["gymnasium-env", "foreign-env"])
def test_core_imports_and_rewrites_without_the_simulator(gym_env):
    r = run_blocked(_call("core_scenario", gym_env))
    # our code never even looks for the simulator stack; the parser's own libraries probe for torch and tqdm
    # (thinc for a GPU backend, spaCy for progress bars) and go on without them
    ours = [(name, by) for name, by in r["attempts"] if by.startswith("simplearm_gym") or by == "__main__"]
    assert ours == [] and r["leaked"] == [], r
    assert {by.split(".")[0] for _, by in r["attempts"]} <= {"thinc", "spacy", "confection", "weasel"}, r
    assert {
        "simplearm_gym.memory.agent",
        "simplearm_gym.memory.spec",
        "simplearm_gym.memory.windows",
        "simplearm_gym.wrappers.memory",
        "simplearm_gym.wrappers.robomme",
        "simplearm_gym.wrappers.baselines",
        "simplearm_gym.eval.report",
        "simplearm_gym.eval.robomme",
        "simplearm_gym.eval.accuracy",
    } <= set(r["modules"])
    assert r["tasks"] == 16 and r["registered"] == 17  # the ids are registered (PickTally too); making one needs [sim]
    assert r["family"] == "unmask" and r["counter"] == ["button_press", 1]
    assert r["relation"] == ["hidden_under", ["blue"]]
    assert r["wrapped_directly"] is gym_env
    assert r["proposals"] == ["", ""]  # the adapter proposes nothing; the composer does
    # reset: the button is not pressed yet, so the pick is rewritten to the press the instruction puts first
    first = r["reset"]
    assert first["proposal"] == "pick up the container at <80, 88>"
    assert first["subgoal"] == f"press the button at <{BUTTON[0]}, {BUTTON[1]}>" and first["rewritten"]
    assert first["point"] == list(BUTTON) and first["instruction"] == INSTRUCTION
    assert first["depth_dtype"] == "float32" and first["demonstration"] == [True, True, False]
    # step: the press counted, and the pick goes to the container that came down over the blue cube
    second = r["step"]
    assert second["state"] == {"buttons_pressed": 1, "target": 1, "binding": {"blue": 1}}
    assert second["subgoal"] == f"pick up the container at <{UNDER[0] + 7}, {UNDER[1] + 7}> that hides the blue cube"
    assert second["rewritten"]


def test_making_a_task_without_the_simulator_names_the_extra():
    r = run_blocked(_call("make_task_scenario"))
    assert r["error"] == "SimulatorNotInstalled" and r["import_error"], r
    assert "simplearm-gym[sim]" in r["message"] and "SwingXtimes" in r["message"]
    assert "mani_skill" in r["message"]
    assert not [m for m in r["leaked"]], r  # the check looks for the packages, it imports none


def test_registration_module_imports_gymnasium_lazily():
    """Under gymnasium < 1.0, ``import gymnasium`` runs our ``gymnasium.envs`` entry point
    (``registration:register_all``) while gymnasium is half imported: a module-level gymnasium
    import in registration.py makes ``import simplearm_gym`` (before gymnasium) a circular import."""
    tree = ast.parse((ROOT / "simplearm_gym" / "envs" / "registration.py").read_text())
    top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    names = [a.name for n in top if isinstance(n, ast.Import) for a in n.names]
    names += [n.module for n in top if isinstance(n, ast.ImportFrom) and n.module]
    assert not [n for n in names if n.split(".")[0] in ("gymnasium",) + BLOCKED], names
    ns = runpy.run_path(str(ROOT / "simplearm_gym" / "envs" / "registration.py"))  # plain data, no simulator
    assert len(ns["TASK_MODULES"]) == 17 and sum(len(v) for v in ns["SUITES"].values()) == 16
