"""MemoryWrapper: it earns state from observations alone and rewrites what history determines."""
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from simplearm_gym.memory.agent import MECHANISMS, SimpleARMMemory
from simplearm_gym.memory.stores import CANDIDATE, REACQUIRED, UNCERTAIN, VERIFIED, EntityStore, ProgressStore, \
    Trace, TrajectoryStore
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


@pytest.mark.parametrize("task,episode", [("ButtonUnmaskSwap", 3), ("SwingXtimes", 3), ("PatternLock", 3)])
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
    elif task == "SwingXtimes":
        assert state["swings"] == params["n_swings"]
    else:
        assert state["route"] == params["moves"]


def test_memory_code_imports_no_simulator_and_names_no_task():
    code = ("import sys\n"
            "class Block:\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name.split('.')[0] in ('mani_skill', 'sapien', 'mplib'):\n"
            "            raise ImportError('blocked: ' + name)\n"
            "sys.meta_path.insert(0, Block())\n"
            "import simplearm_gym.memory.agent, simplearm_gym.wrappers.memory\n"
            "print('ok')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "ok", out.stderr[-2000:]
    import simplearm_gym

    names = [t for suite in simplearm_gym.TASKS.values() for t in suite]
    for path in (ROOT / "simplearm_gym" / "memory").glob("*.py"):
        text = path.read_text()
        assert not [n for n in names if n in text], path


def test_empty_spec_passes_everything_through_and_says_so_once(env_factory):
    env = MemoryWrapper(env_factory("SwingXtimes", composer="current_view"))
    obs, info = env.reset(seed=8, options={"instruction": "do something nice"})
    assert info["memory"]["subgoal"] == info["memory"]["proposal"]
    assert "not understood" in info["memory"]["note"]
    obs, _, _, _, info = env.step(obs["subgoal"])
    assert not info["memory"]["rewritten"] and "note" not in info["memory"]


def test_bad_options_and_missing_keys_are_explained():
    with pytest.raises(ValueError, match="accepted mechanisms"):
        SimpleARMMemory(disable=("telepathy",))
    with pytest.raises(ValueError, match="accepted"):
        SimpleARMMemory(access="sometimes")
    with pytest.raises(KeyError, match="adapter"):
        SimpleARMMemory().reset({"front_rgb": np.zeros((4, 4, 3), np.uint8)}, [])
    assert set(MECHANISMS) >= {"binding", "count", "route", "flow", "gates"}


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
    env = MemoryWrapper(env_factory("PatternLock", composer="current_view"), memory_vector=True)
    obs, info = env.reset(seed=12)
    assert obs["memory"].shape == (24,) and env.observation_space.contains(obs)
    assert obs["memory"][17] == 1.0  # a verified route
    obs, *_ = env.step(obs["subgoal"])
    assert env.observation_space["memory"].contains(obs["memory"])


def test_offline_replay_gives_the_identical_trace_without_a_simulator(env_factory, tmp_path):
    """Record an episode (observations, frames, executed subgoals), then replay it through the
    memory in a process where mani_skill and sapien cannot be imported."""
    import pickle

    env = MemoryWrapper(env_factory("SwingXtimes", composer="current_view"))
    obs, info = env.reset(seed=21)
    steps = [(None, {k: v for k, v in obs.items()}, info["frames"], info["memory"]["proposal"])]
    done = False
    while not done and len(steps) < 6:
        action = obs["subgoal"]
        obs, _, term, trunc, info = env.step(action)
        steps.append((action, dict(obs), info["frames"], info["memory"]["proposal"]))
        done = term or trunc
    live = [{k: v for k, v in e.items()} for e in env.memory.trace.events]
    path = tmp_path / "episode.pkl"
    path.write_bytes(pickle.dumps(steps))
    code = f"""
import sys, pickle, json
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('mani_skill', 'sapien', 'mplib'):
            raise ImportError('blocked: ' + name)
sys.meta_path.insert(0, Block())
from simplearm_gym.memory.agent import SimpleARMMemory
from simplearm_gym.subgoal import parse_subgoal
steps = pickle.loads(open({str(path)!r}, 'rb').read())
mem = SimpleARMMemory()
for i, (action, obs, frames, proposal) in enumerate(steps):
    if i == 0:
        mem.reset(obs, frames)
    else:
        mem.observe(parse_subgoal(action), frames)
    mem.rewrite(parse_subgoal(proposal), obs)
print(json.dumps(mem.trace.events))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    import json

    assert json.loads(out.stdout) == json.loads(json.dumps(live))
