"""Recorded episodes: what the memory saw, saved as ``.npz`` and replayed with no simulator.

An episode is a list of steps, each ``{"obs", "frames", "proposal", "executed"}``: the observation
the memory read, the frames recorded since the previous step (``info["frames"]``), the proposed
subgoal's text and the subgoal that was executed to get here (``None`` at reset).  The file holds
only arrays (``allow_pickle=False`` loads it), so it is safe to share.

Values are stored losslessly but compactly: each key's arrays are stacked over the episode's
observations (and, separately, its frames); images are stored as differences from the previous
one, which are mostly zero while the scene stands still, depth that is a whole number of
millimetres (as simulators and RoboMME render it) as 16-bit millimetres, and every array
LZMA-compressed (about half of what the ``.npz`` format's own zlib leaves).  A loaded episode is
identical, array for array, to the one saved; a column that would not come back identical is kept
as it was.
"""

from __future__ import annotations

import json
import lzma
from pathlib import Path

import numpy as np

from ..subgoal import parse_subgoal
from .agent import SimpleARMMemory

FORMAT = "simplearm-episode/2"
FORMATS = ("simplearm-episode/1", FORMAT)


def _is_scalar(value) -> bool:
    return isinstance(value, (str, bool, int, float, np.generic)) or (isinstance(value, np.ndarray) and value.ndim == 0)


def _encode(stack: np.ndarray) -> tuple[str, np.ndarray]:
    """The most compact of the lossless encodings of ``stack`` (values over time, axis 0)."""
    if stack.dtype == np.uint8 and stack.ndim >= 3:
        return "delta", np.diff(stack, axis=0, prepend=np.zeros_like(stack[:1]))  # wraps modulo 256
    if (
        stack.dtype == np.float32
        and stack.size
        and np.all(np.isfinite(stack))
        and stack.min() >= 0
        and stack.max() <= 65.535
    ):
        mm = np.round(stack * 1000).astype(np.uint16)
        # bit for bit (-0.0 would come back as 0.0)
        if np.array_equal((mm.astype(np.float32) / np.float32(1000.0)).view(np.uint32), stack.view(np.uint32)):
            return "mm_delta", np.diff(mm, axis=0, prepend=np.zeros_like(mm[:1]))
    return "raw", stack


def _decode(encoding: str, data: np.ndarray) -> np.ndarray:
    if encoding == "delta":
        return np.cumsum(data, axis=0, dtype=np.uint8)
    if encoding == "mm_delta":
        return np.cumsum(data, axis=0, dtype=np.uint16).astype(np.float32) / np.float32(1000.0)
    return data


def _pack_records(prefix: str, records: list[dict], arrays: dict, scalars: dict) -> dict:
    """Store ``records`` (dicts with the same or different keys) column by column; returns each
    column's encoding."""
    encodings = {}
    keys = list(dict.fromkeys(k for r in records for k in r))
    for key in keys:
        if "/" in key:
            raise ValueError(f"key {key!r} may not contain '/'")
        values = [r[key] for r in records if key in r]
        if all(_is_scalar(v) for v in values):
            scalars[f"{prefix}/{key}"] = [np.asarray(v).item() for v in values]
            continue
        values = [np.asarray(v) for v in values]
        odd = next((v for v in values if v.dtype == object), None)
        if odd is not None:
            raise TypeError(
                f"{prefix} entry {key!r} holds {type(odd.flat[0]).__name__ if odd.size else 'None'} values;"
                " a recorded episode holds numbers, text and arrays of numbers only"
            )
        if len({(v.shape, v.dtype.str) for v in values}) == 1:
            stack = np.stack(values)
            encoding, data = _encode(stack)
            if encoding != "raw" and not np.array_equal(_decode(encoding, data), stack):
                encoding, data = "raw", stack
            arrays[f"{prefix}/{key}"] = data
            encodings[key] = encoding
        else:
            for i, v in enumerate(values):
                arrays[f"{prefix}/{key}/{i}"] = v
            encodings[key] = "separate"
    return encodings


def _unpack_records(prefix: str, keys_of: list[list[str]], data, scalars: dict, encodings: dict) -> list[dict]:
    columns = {}
    for key, encoding in encodings.items():
        if encoding != "separate":
            columns[key] = iter(_decode(encoding, data[f"{prefix}/{key}"]))
    for key in {k for ks in keys_of for k in ks} - set(columns) - set(encodings):
        columns[key] = iter(scalars[f"{prefix}/{key}"])
    seen: dict[str, int] = {}
    records = []
    for ks in keys_of:
        record = {}
        for k in ks:
            if encodings.get(k) == "separate":
                value = data[f"{prefix}/{k}/{seen.get(k, 0)}"]
                record[k] = value.item() if value.ndim == 0 else value  # scalars come back as scalars
            else:
                record[k] = next(columns[k])
            seen[k] = seen.get(k, 0) + 1
        records.append(record)
    return records


def save_episode(path: str | Path, steps: list[dict], *, drop_keys=()) -> Path:
    """Write recorded steps to ``path`` (``.npz``).  ``drop_keys`` leaves those observation and frame
    entries out (the memory reads no wrist image, for instance)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    drop = set(drop_keys)
    obs = [{k: v for k, v in s["obs"].items() if k not in drop} for s in steps]
    frames = [{k: v for k, v in f.items() if k not in drop} for s in steps for f in s["frames"]]
    arrays: dict[str, np.ndarray] = {}
    scalars: dict[str, list] = {}
    meta = {
        "format": FORMAT,
        "steps": [],
        "scalars": scalars,
        "encodings": {
            "obs": _pack_records("obs", obs, arrays, scalars),
            "frames": _pack_records("frames", frames, arrays, scalars),
        },
    }
    at = 0
    for step, o in zip(steps, obs):
        n = len(step["frames"])
        meta["steps"].append(
            {
                "frames": n,
                "proposal": step["proposal"],
                "executed": step["executed"],
                "obs_keys": list(o),
                "frame_keys": [list(f) for f in frames[at : at + n]],
            }
        )
        at += n
    meta["arrays"] = {name: [a.dtype.str, list(a.shape)] for name, a in arrays.items()}
    packed = {
        name: np.frombuffer(lzma.compress(np.ascontiguousarray(a).tobytes()), dtype=np.uint8)
        for name, a in arrays.items()
    }
    packed["meta"] = np.asarray(json.dumps(meta))
    with path.open("wb") as f:
        np.savez(f, **packed)
    return path


class _Unpacked:
    """The arrays of a format-2 file, decompressed on access."""

    def __init__(self, data, layout: dict):
        self.data, self.layout = data, layout

    def __getitem__(self, name: str) -> np.ndarray:
        dtype, shape = self.layout[name]
        raw = bytearray(lzma.decompress(self.data[name].tobytes()))  # writable, as np.load's arrays are
        return np.frombuffer(raw, dtype=np.dtype(dtype)).reshape(shape)


def load_episode(path: str | Path) -> list[dict]:
    """Read the steps that :func:`save_episode` wrote."""
    with np.load(Path(path), allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        if meta.get("format") not in FORMATS:
            raise ValueError(
                f"{path} is not a recorded episode (format {meta.get('format')!r}, expected one of {list(FORMATS)})"
            )
        if meta["format"] == FORMATS[0]:
            return _load_v1(data, meta)
        scalars, enc = meta["scalars"], meta["encodings"]
        data = _Unpacked(data, meta["arrays"])
        obs = _unpack_records("obs", [s["obs_keys"] for s in meta["steps"]], data, scalars, enc["obs"])
        frames = _unpack_records(
            "frames", [k for s in meta["steps"] for k in s["frame_keys"]], data, scalars, enc["frames"]
        )
    steps, at = [], 0
    for s, o in zip(meta["steps"], obs):
        steps.append(
            {"obs": o, "frames": frames[at : at + s["frames"]], "proposal": s["proposal"], "executed": s["executed"]}
        )
        at += s["frames"]
    return steps


def _load_v1(data, meta) -> list[dict]:
    def value(arr):
        return arr if arr.ndim else arr.item()

    steps = []
    for i, s in enumerate(meta["steps"]):
        obs = {k: value(data[f"s{i}/obs/{k}"]) for k in s["obs_keys"]}
        frames = [{k: value(data[f"s{i}/f{j}/{k}"]) for k in keys} for j, keys in enumerate(s["frame_keys"])]
        steps.append({"obs": obs, "frames": frames, "proposal": s["proposal"], "executed": s["executed"]})
    return steps


def replay_episode(episode, **memory_kwargs) -> SimpleARMMemory:
    """Run the memory over a recorded episode (a path or the steps) and return it, trace and state.

    The calls are those :class:`~simplearm_gym.wrappers.memory.MemoryWrapper` makes live, in the same
    order, so the trace is identical to the live one.
    """
    return replay_records(episode, **memory_kwargs)[0]


def replay_records(episode, **memory_kwargs) -> tuple[SimpleARMMemory, list[dict]]:
    """:func:`replay_episode`, also returning the memory's record of every decision (what
    ``info["memory"]`` held live, less the trace)."""
    steps = load_episode(episode) if isinstance(episode, (str, Path)) else episode
    memory = SimpleARMMemory(**memory_kwargs)
    records = []
    for i, step in enumerate(steps):
        if i == 0:
            memory.reset(step["obs"], step["frames"])
        else:
            executed = parse_subgoal(step["executed"]) if step["executed"] else None
            memory.observe(executed, step["frames"])
        records.append(memory.rewrite(parse_subgoal(step["proposal"]), step["obs"])[1])
    return memory, records
