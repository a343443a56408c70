"""MemoryWrapper: it earns state from observations alone and rewrites what history determines."""

import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from simplearm_gym.memory.agent import MECHANISMS, SimpleARMMemory
from simplearm_gym.memory.stores import (
    CANDIDATE,
    REACQUIRED,
    UNCERTAIN,
    VERIFIED,
    EntityStore,
    ProgressStore,
    Trace,
    TrajectoryStore,
)
from simplearm_gym.memory.syntax import reader_name
from simplearm_gym.wrappers.memory import MemoryWrapper

ROOT = Path(__file__).resolve().parent.parent


class Poison:
    """Stands in for info['oracle']: any use of it fails the test."""

    def __getattr__(self, name):
        raise AssertionError(f"the memory read info['oracle'] ({name})")

    def __getitem__(self, key):
        raise AssertionError(f"the memory read info['oracle'][{key!r}]")

    def __iter__(self):
        raise AssertionError("the memory iterated info['oracle']")


class HideOracle(gym.Wrapper):
    """Moves info['oracle'] aside, puts a Poison in its place and drops the task's name."""

    def _swap(self, info):
        info = dict(info)
        self.oracle = info.pop("oracle")
        info.pop("task", None)
        info["oracle"] = Poison()
        return info

    def reset(self, **kw):
        obs, info = self.env.reset(**kw)
        return obs, self._swap(info)

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        return obs, r, term, trunc, self._swap(info)


def run(env, **reset):
    obs, info = env.reset(**reset)
    records = [info["memory"]]
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(obs["subgoal"])
        records.append(info["memory"])
        done = term or trunc
    return info, records


#: one hard validation episode per task, live; the default tier holds one task per suite (every memory
#: module is also replayed there from its recorded episode, tests/test_episodes.py), the slow tier
#: the rest
MEMORY_EPISODES = (("SwingXtimes", 3), ("ButtonUnmaskSwap", 3), ("PickHighlight", 3), ("PatternLock", 3))
SLOW_MEMORY_EPISODES = (
    ("VideoUnmaskSwap", 3),
    ("PickXtimes", 3),
    ("BinFill", 7),
    ("StopCube", 3),
    ("VideoRepick", 1),
    ("VideoPlaceOrder", 7),
    ("MoveCube", 2),
    ("InsertPeg", 3),
    ("RouteStick", 3),
    ("VideoUnmask", 3),
    ("ButtonUnmask", 7),
    ("VideoPlaceButton", 7),
)


@pytest.mark.parametrize(
    "task,episode", [*MEMORY_EPISODES, *(pytest.param(*p, marks=pytest.mark.slow) for p in SLOW_MEMORY_EPISODES)]
)
def test_memory_solves_a_hard_episode_without_the_oracle(env_factory, task, episode):
    base = env_factory(task, composer="current_view", split="val")
    hidden = HideOracle(base)
    env = MemoryWrapper(hidden)
    info, records = run(env, options={"episode": episode})
    oracle = hidden.oracle
    assert info["status"] == "success", (records[-1], oracle)
    assert any(r["rewritten"] for r in records)
    state = records[-1]["state"]
    params = oracle["params"]
    if task == "ButtonUnmaskSwap":
        assert state["buttons_pressed"] == 2 and state["picks_done"] == params["n_picks"]
    elif task == "ButtonUnmask":
        assert state["buttons_pressed"] == 1 and state["picks_done"] == params["n_picks"]
    elif task in ("VideoUnmask", "VideoUnmaskSwap"):
        assert state["picks_done"] == params["n_picks"] and all(v is not None for v in state["binding"].values())
    elif task == "SwingXtimes":
        assert state["swings"] == params["n_swings"]
    elif task == "PickXtimes":
        assert state["placements"] == params["n_repeats"]
    elif task == "BinFill":  # the tally is earned in the agent's own frames, cubes appearing or not
        assert state["tally"] == params["quota"] and oracle["tally"] == {**oracle["tally"], **params["quota"]}
    elif task == "StopCube":  # k-1 visits counted when the press was timed, and timed from them
        timed = [r for r in records if "at step" in r["subgoal"]][0]
        assert timed["state"]["visits"] == params["stop_visit"] - 1
        assert abs(timed["state"]["next_visit_step"] - params["visit_step"]) <= params["move_interval"] / 15
    elif task == "PickHighlight":  # every highlighted cube remembered after the discs went, and picked
        assert len(state["marks"]) == len(params["targets"]) == state["marks_picked"]
        assert sorted(m["color"] for m in state["marks"]) == sorted(params["targets"])
    elif task == "VideoRepick":  # followed through the video's swaps, then counted
        assert params["n_swaps"] > 0 and state["repicks"] == params["n_repeats"]
    elif task == "VideoPlaceButton":  # two placements with the press between, read from the video
        assert state["placements"] == 2 and state["press_after"] == [1] and params["swap"]
    elif task == "MoveCube":  # the hook read from the video, the proposal's verb made to follow it
        assert state["manner"] == params["manner"] == "peg_push"
    elif task == "VideoPlaceOrder":
        assert state["placements"] == params["sequence_length"] and state["press_after"] == [params["press_after"]]
    elif task == "RouteStick":  # every leg: the neighbour and the way round the slab
        assert state["route"] == params["legs"] and state["route_index"] == len(params["legs"])
    elif task == "InsertPeg":  # the end of the peg the video grasped (by its place) and the side it went in from
        remembered = np.asarray(state["grasped_end_xy"])
        nearest = min(oracle["end_positions"], key=lambda n: np.linalg.norm(remembered - oracle["end_positions"][n]))
        assert nearest == oracle["grasp_link"] and state["insertion_side"] == params["side"]
    else:
        assert state["route"] == params["moves"]


def test_memory_code_imports_no_simulator_and_names_no_task():
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('mani_skill', 'sapien', 'mplib'):\n"
        "            raise ImportError('blocked: ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import simplearm_gym.memory.agent, simplearm_gym.wrappers.memory\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "ok", out.stderr[-2000:]
    import simplearm_gym

    names = [t for suite in simplearm_gym.TASKS.values() for t in suite]
    for path in (ROOT / "simplearm_gym" / "memory").glob("*.py"):
        text = path.read_text()
        assert not [n for n in names if n in text], path


def test_empty_spec_passes_everything_through_and_says_so_once(env_factory):
    env = MemoryWrapper(env_factory("SwingXtimes", composer="current_view"))
    with pytest.warns(UserWarning, match=r"'do something nice' was not understood \(no task family matched\)"):
        obs, info = env.reset(seed=8, options={"instruction": "do something nice"})
    assert info["memory"]["subgoal"] == info["memory"]["proposal"]
    assert "not understood" in info["memory"]["note"]
    assert info["memory"]["spec"] == {
        "family": "",
        "summary": "none",
        "understood": False,
        "missing": "no task family matched",
        "reader": reader_name(),
    }
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # said once for the episode, at reset
        obs, _, _, _, info = env.step(obs["subgoal"])
    assert not info["memory"]["rewritten"] and "note" not in info["memory"]
    assert not info["memory"]["spec"]["understood"]
    obs, info = env.reset(seed=8)  # the task's own instruction: understood, nothing said
    assert info["memory"]["spec"]["understood"] and info["memory"]["spec"]["missing"] == ""
    assert info["memory"]["spec"]["summary"] != "none"


def test_strict_raises_on_an_instruction_it_does_not_understand(env_factory):
    from simplearm_gym.wrappers.memory import InstructionNotUnderstood

    env = MemoryWrapper(env_factory("SwingXtimes", composer="current_view"), strict=True)
    with pytest.raises(InstructionNotUnderstood, match="'do something nice' was not understood"):
        env.reset(seed=8, options={"instruction": "do something nice"})
    obs, info = env.reset(seed=8)
    assert info["memory"]["spec"]["understood"]


def test_bad_options_and_missing_keys_are_explained():
    with pytest.raises(ValueError, match="accepted mechanisms"):
        SimpleARMMemory(disable=("telepathy",))
    with pytest.raises(ValueError, match="accepted"):
        SimpleARMMemory(access="sometimes")
    with pytest.raises(KeyError, match="adapter"):
        SimpleARMMemory().reset({"front_rgb": np.zeros((4, 4, 3), np.uint8)}, [])
    assert set(MECHANISMS) >= {"binding", "count", "route", "flow", "gates"}


def test_a_rewrite_pointing_off_the_image_is_dropped_and_the_proposal_stands(env_factory, monkeypatch):
    from simplearm_gym.subgoal import SLOT, Subgoal

    build = SimpleARMMemory._build_modules

    def off_image_modules(self, spec):
        mods = build(self, spec)
        for m in mods:  # every read answers with a point past the right edge
            m.read = lambda proposal, view: Subgoal(proposal.verb, f"go to {SLOT}", ((161, 260),))
        return mods

    monkeypatch.setattr(SimpleARMMemory, "_build_modules", off_image_modules)
    env = MemoryWrapper(env_factory("SwingXtimes", composer="current_view"), access="always")
    obs, info = env.reset(seed=8)
    assert info["memory"]["read"] and not info["memory"]["rewritten"]
    assert info["memory"]["subgoal"] == info["memory"]["proposal"]
    assert set(info["memory"]["abstained"]) == set(info["memory"]["modules"])
    assert any(e.get("reason") == "the rewritten point lies outside the view" for e in env.memory.trace.events)
    env.step(obs["subgoal"])  # the proposal is a valid action


@pytest.mark.slow
def test_an_ablation_that_projects_off_the_image_fails_instead_of_erroring():
    """VideoPlaceButton test episode 15 without grounding projects the remembered target past the
    image's edge; before the guard, the episode ended with a ValueError from the action check."""
    from simplearm_gym.eval.protocol import Job
    from simplearm_gym.eval.runner import run_episode

    row = run_episode(Job("VideoPlaceButton", "memory-no-grounding", 7, 15))
    assert row["status"] == "fail" and "error" not in row, row.get("error")


def test_trace_exports_as_json_lines(env_factory, tmp_path):
    import json

    env = MemoryWrapper(env_factory("PatternLock", composer="current_view"))
    obs, info = env.reset(seed=4)
    env.step(obs["subgoal"])
    path = env.export_trace(tmp_path / "trace.jsonl")
    lines = [json.loads(x) for x in path.read_text().splitlines()]
    assert lines[0]["op"] == "specify" and any(x["op"] == "read" for x in lines)


def test_stores_gate_writes_and_walk_the_lifecycle():
    trace = Trace()
    ents = EntityStore(trace)
    assert ents.write("cube:red", "hidden", gate=False, evidence="one glimpse") is None
    rec = ents.write("cube:red", "hidden", gate=True, evidence="seen twice", status=CANDIDATE)
    assert rec.status == CANDIDATE
    ents.write("cube:red", "hidden", gate=True, evidence="covered", status=VERIFIED, bearer=2)
    ents.mark("cube:red", UNCERTAIN, "ambiguous")
    ents.mark("cube:red", REACQUIRED, "clear again")
    assert ents.get("cube:red").recoveries == 1
    prog = ProgressStore(trace)
    assert not prog.add("press", gate=False, evidence="too high")
    assert prog.add("press", gate=True, evidence="down") and prog.count("press") == 1
    route = TrajectoryStore(trace)
    route.set_route(["left", "forward"], gate=True, evidence="demo")
    assert route.next == "left"
    route.advance(gate=True, evidence="arrived")
    assert route.next == "forward"
    ops = [e["op"] for e in trace.events]
    assert ops.count("write_rejected") == 2 and "recovery" in ops


def test_memory_vector_is_in_the_observation_space(env_factory):
    from simplearm_gym.memory.agent import VECTOR_SIZE

    env = MemoryWrapper(env_factory("PatternLock", composer="current_view"), memory_vector=True)
    obs, info = env.reset(seed=12)
    assert obs["memory"].shape == (VECTOR_SIZE,) and env.observation_space.contains(obs)
    assert obs["memory"][17] == 1.0  # a verified route
    obs, *_ = env.step(obs["subgoal"])
    assert env.observation_space["memory"].contains(obs["memory"])
    # a policy trained on the published 24-slot vector gets those 24 slots, in their places
    short = MemoryWrapper(env_factory("PatternLock", composer="current_view"), memory_vector=24)
    first, _ = short.reset(seed=12)
    assert first["memory"].shape == (24,) and short.observation_space["memory"].shape == (24,)
    assert first["memory"][17] == 1.0
    with pytest.raises(ValueError, match="accepted: True, False, or a number of slots from 1 to"):
        MemoryWrapper(env_factory("PatternLock", composer="current_view"), memory_vector=VECTOR_SIZE + 1)


# the default tier replays every task's recorded episode (test_episodes.py) and runs the memory with the
# simulator blocked (test_core_install.py)
@pytest.mark.slow
def test_offline_replay_gives_the_identical_trace_without_a_simulator(env_factory, tmp_path):
    """Record an episode to .npz (observations, info frames, proposals, executed subgoals), then replay
    it through the memory in a process where mani_skill, sapien and mplib cannot be imported."""
    import json

    env = MemoryWrapper(env_factory("SwingXtimes", composer="current_view"), record_episode=True)
    obs, info = env.reset(seed=21)
    done, steps = False, 0
    while not done and steps < 6:
        obs, _, term, trunc, info = env.step(obs["subgoal"])
        done, steps = term or trunc, steps + 1
    live = json.loads(json.dumps(env.memory.trace.events))
    assert any(e["op"] == "write" for e in live)
    path = env.save_episode(tmp_path / "episode.npz")
    code = f"""
import sys, json
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('mani_skill', 'sapien', 'mplib', 'torch'):
            raise ImportError('blocked: ' + name)
sys.meta_path.insert(0, Block())
from simplearm_gym.memory.episode import replay_episode
memory = replay_episode({str(path)!r})
assert not any(m.split('.')[0] in ('mani_skill', 'sapien', 'mplib') for m in sys.modules)
print(json.dumps(memory.trace.events))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    assert json.loads(out.stdout) == live


def test_recorded_episode_loads_without_pickle_and_rejects_other_files(tmp_path):
    from simplearm_gym.memory.episode import load_episode, save_episode

    frame = {"front_rgb": np.zeros((4, 4, 3), np.uint8), "demonstration": True, "elapsed_steps": 3}
    steps = [
        {
            "obs": {"instruction": "press the button", "gripper": np.array([0.04], np.float32)},
            "frames": [frame],
            "proposal": "press the button at <1, 2>",
            "executed": None,
        }
    ]
    back = load_episode(save_episode(tmp_path / "e.npz", steps))
    assert back[0]["obs"]["instruction"] == "press the button" and back[0]["frames"][0]["demonstration"] is True
    assert back[0]["frames"][0]["elapsed_steps"] == 3 and back[0]["proposal"] == steps[0]["proposal"]
    np.savez(tmp_path / "other.npz", meta=np.asarray('{"format": "x"}'))
    with pytest.raises(ValueError, match="not a recorded episode"):
        load_episode(tmp_path / "other.npz")


def _play(env, episode):
    obs, info = env.reset(options={"episode": episode})
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(obs["subgoal"])
        done = term or trunc
    return info


# which modules an ablation removes is in the default tier (test_module_registry.py)
@pytest.mark.slow
def test_disabling_the_mechanism_a_task_reads_loses_the_episode(env_factory):
    base = env_factory("PatternLock", composer="current_view")
    assert _play(MemoryWrapper(base), 1)["status"] == "success"
    info = _play(MemoryWrapper(base, disable=("route",)), 1)
    assert info["status"] == "fail" and "grid_route" not in info["memory"]["modules"]
    assert _play(MemoryWrapper(base, disable=("count", "binding")), 1)["status"] == "success"  # not read here


@pytest.mark.slow
def test_memory_keeps_its_route_under_camera_noise(env_factory):
    from simplearm_gym.wrappers.noise import ImageNoise

    info = _play(MemoryWrapper(ImageNoise(env_factory("PatternLock", composer="current_view"), sigma=10.0)), 3)
    assert info["status"] == "success"
    assert info["memory"]["state"]["route"] == info["oracle"]["moves"]  # the test reads the oracle; memory doesn't


def test_an_early_press_in_a_swing_task_becomes_a_pick_of_the_cube():
    """Before any swing the press is premature whatever the composer thinks: the memory picks the cube
    (recorded frames, no simulator)."""
    from simplearm_gym.memory.episode import load_episode
    from simplearm_gym.subgoal import parse_subgoal
    from tests.episodes import FOLDER

    first = load_episode(FOLDER / "SwingXtimes.npz")[0]
    memory = SimpleARMMemory()
    memory.reset(first["obs"], first["frames"])
    for proposal in ("press the button at <60, 150>", "remain static"):
        out, record = memory.rewrite(parse_subgoal(proposal), first["obs"])
        assert out.verb == "pick" and record["rewritten"], (proposal, out, record)
