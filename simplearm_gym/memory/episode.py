"""Recorded episodes: what the memory saw, saved as ``.npz`` and replayed with no simulator.

An episode is a list of steps, each ``{"obs", "frames", "proposal", "executed"}``: the observation
the memory read, the frames recorded since the previous step (``info["frames"]``), the proposed
subgoal's text and the subgoal that was executed to get here (``None`` at reset).  The file holds
only arrays (``allow_pickle=False`` loads it), so it is safe to share.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..subgoal import parse_subgoal
from .agent import SimpleARMMemory

FORMAT = "simplearm-episode/1"


def _pack(prefix: str, values: dict, arrays: dict) -> None:
    for key, value in values.items():
        if "/" in key:
            raise ValueError(f"key {key!r} may not contain '/'")
        arrays[f"{prefix}/{key}"] = np.asarray(value)


def _unpack(arr: np.ndarray):
    if arr.ndim:
        return arr
    value = arr.item()
    return value  # str, bool, int or float, as it was recorded


def save_episode(path: str | Path, steps: list[dict]) -> Path:
    """Write recorded steps to ``path`` (``.npz``, compressed)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    meta = {"format": FORMAT, "steps": []}
    for i, step in enumerate(steps):
        _pack(f"s{i}/obs", step["obs"], arrays)
        for j, frame in enumerate(step["frames"]):
            _pack(f"s{i}/f{j}", frame, arrays)
        meta["steps"].append({"frames": len(step["frames"]), "proposal": step["proposal"],
                              "executed": step["executed"], "obs_keys": list(step["obs"]),
                              "frame_keys": [list(f) for f in step["frames"]]})
    arrays["meta"] = np.asarray(json.dumps(meta))
    with path.open("wb") as f:
        np.savez_compressed(f, **arrays)
    return path


def load_episode(path: str | Path) -> list[dict]:
    """Read the steps that :func:`save_episode` wrote."""
    with np.load(Path(path), allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        if meta.get("format") != FORMAT:
            raise ValueError(f"{path} is not a recorded episode (format {meta.get('format')!r}, expected {FORMAT!r})")
        steps = []
        for i, s in enumerate(meta["steps"]):
            obs = {k: _unpack(data[f"s{i}/obs/{k}"]) for k in s["obs_keys"]}
            frames = [{k: _unpack(data[f"s{i}/f{j}/{k}"]) for k in keys} for j, keys in enumerate(s["frame_keys"])]
            steps.append({"obs": obs, "frames": frames, "proposal": s["proposal"], "executed": s["executed"]})
    return steps


def replay_episode(episode, **memory_kwargs) -> SimpleARMMemory:
    """Run the memory over a recorded episode (a path or the steps) and return it, trace and state.

    The calls are those :class:`~simplearm_gym.wrappers.memory.MemoryWrapper` makes live, in the same
    order, so the trace is identical to the live one.
    """
    steps = load_episode(episode) if isinstance(episode, (str, Path)) else episode
    memory = SimpleARMMemory(**memory_kwargs)
    for i, step in enumerate(steps):
        if i == 0:
            memory.reset(step["obs"], step["frames"])
        else:
            executed = parse_subgoal(step["executed"]) if step["executed"] else None
            memory.observe(executed, step["frames"])
        memory.rewrite(parse_subgoal(step["proposal"]), step["obs"])
    return memory
