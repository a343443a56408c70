"""Episodes per minute of the evaluation harness against the number of workers, per backend.

    python benchmarks/eval_throughput.py --workers 1 2 --backends local ray --episodes 8

Each measurement runs the same small protocol (``--tasks`` x ``--agents``, one seed, ``--episodes``
test episodes) into a fresh results file, timing the whole run: worker start-up and environment
creation included, as a user would see it.  Prints one row per (backend, workers) and the speed-up
over the first row of the same backend.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", nargs="+", type=int, default=[1, 2])
    ap.add_argument("--backends", nargs="+", default=["local"], choices=["local", "ray"])
    ap.add_argument("--tasks", nargs="+", default=["SwingXtimes", "ButtonUnmaskSwap"])
    ap.add_argument("--agents", nargs="+", default=["nomem", "memory"])
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args()
    from simplearm_gym.eval.protocol import Protocol
    from simplearm_gym.eval.runner import execute

    protocol = Protocol(tasks=tuple(a.tasks), agents=tuple(a.agents), seeds=(a.seed,), episodes=a.episodes)
    n = len(protocol.jobs())
    print(f"protocol: {', '.join(protocol.tasks)} x {', '.join(protocol.agents)} x {a.episodes} episodes = {n}")
    print("| backend | workers | episodes | wall (s) | episodes/min | speed-up | successes | errors |")
    print("|---|---|---|---|---|---|---|---|")
    outcomes = {}
    for backend in a.backends:
        first = None
        for w in a.workers:
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.time()
                rows = execute(
                    protocol,
                    Path(tmp) / "r.jsonl",
                    workers=w,
                    ray_address="local" if backend == "ray" else None,
                    progress=False,
                )
                wall = time.time() - t0
            rate = 60 * len(rows) / wall
            first = first or rate
            outcomes[(backend, w)] = {(r["task"], r["agent"], r["episode"]): r["status"] for r in rows}
            errors = [r for r in rows if r["status"] == "error"]
            print(
                f"| {backend} | {w} | {len(rows)} | {wall:.0f} | {rate:.1f} | {rate / first:.2f}x | "
                f"{sum(r['success'] for r in rows)} | {len(errors)} |"
            )
            if errors:  # a rate of episodes that did not run means nothing: say why
                print(f"  first error: {errors[0]['error']}\n{errors[0].get('traceback', '')}")
    ref = next(iter(outcomes.values()))
    same = all(o == ref for o in outcomes.values())
    print(f"per-episode outcomes identical across all runs: {same}")


if __name__ == "__main__":
    main()
