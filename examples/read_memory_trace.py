"""Read what the memory did in an episode: its specification, writes with their evidence, reads,
rewrites and abstentions, from ``info["memory"]`` live and from the exported JSON-lines trace.

    python examples/read_memory_trace.py --task SwingXtimes --episode 0 --out traces
"""

from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path

import gymnasium as gym

import simplearm_gym  # noqa: F401
from simplearm_gym.wrappers.memory import MemoryWrapper


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="SwingXtimes")
    ap.add_argument("--episode", type=int, default=0)
    ap.add_argument("--out", default="traces")
    a = ap.parse_args(argv)
    env = MemoryWrapper(gym.make(f"SimpleARM/{a.task}-v0", composer="current_view"))
    obs, info = env.reset(options={"episode": a.episode})
    print(f"instruction: {obs['instruction']}")
    done = False
    while not done:
        record = info["memory"]  # live: this step's proposal, what the memory did, its state
        if record["rewritten"]:
            print(
                f"  step {len(env.records) - 1}: '{record['proposal']}' -> '{record['subgoal']}'  "
                f"state={record['state']}"
            )
        obs, _, terminated, truncated, info = env.step(obs["subgoal"])
        done = terminated or truncated
    print(f"status: {info['status']}")

    path = env.export_trace(Path(a.out) / f"{a.task}_{a.episode}.jsonl")
    events = [json.loads(line) for line in path.open()]
    ops = collections.Counter(e["op"] for e in events)
    print(f"trace {path}: {len(events)} events {dict(ops)}")
    spec = next(e for e in events if e["op"] == "specify")["spec"]
    print(f"  specification: family={spec['family']}, counters={spec['counters']}")
    for e in events:
        if e["op"] == "write":
            print(f"  step {e['step']} write {e.get('store')}: {e.get('evidence', '')}")
    return {"status": info["status"], "ops": dict(ops), "path": str(path)}


if __name__ == "__main__":
    main()
