"""Success of the built-in composers over a split's episodes, per task and executor.

    python benchmarks/composer_success.py --tasks ButtonUnmaskSwap SwingXtimes PatternLock \
        --executor fast --episodes 30 --composers oracle current_view --workers 2

Prints a table (success rate with a Wilson 95% interval, mean decisions, seconds per episode) and
writes one JSON line per episode to --out.
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import time


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return 0.0, 0.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def make_agent_env(task, agent, executor, split):
    """``oracle`` and ``current_view`` are composers; ``memory`` is the current-view composer under
    MemoryWrapper, ``memory-no-<mechanism>`` an ablation and ``memory-always`` unstructured access."""
    import gymnasium as gym
    import simplearm_gym  # noqa: F401

    composer = agent if agent in ("oracle", "current_view") else "current_view"
    env = gym.make(f"SimpleARM/{task}-v0", composer=composer, executor=executor, split=split)
    if agent.startswith("memory"):
        from simplearm_gym.wrappers.memory import MemoryWrapper

        disable = (agent[len("memory-no-"):],) if agent.startswith("memory-no-") else ()
        env = MemoryWrapper(env, disable=disable, access="always" if agent == "memory-always" else "structured")
    return env


def run_one(args):
    task, composer, executor, split, episode = args
    env = _ENVS.get((task, composer, executor, split))
    if env is None:
        env = make_agent_env(task, composer, executor, split)
        _ENVS[(task, composer, executor, split)] = env
    t0 = time.time()
    obs, info = env.reset(options={"episode": episode})
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(obs["subgoal"])
        done = term or trunc
    state = info.get("memory", {}).get("state")
    return dict(task=task, composer=composer, executor=executor, split=split, episode=episode, memory_state=state,
                seed=info["episode_seed"], difficulty=info["difficulty"], status=info["status"],
                success=info["status"] == "success", decisions=info["decisions"], steps=info["elapsed_steps"],
                fail_reason=info["oracle"]["fail_reason"], seconds=round(time.time() - t0, 2))


_ENVS: dict = {}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=["ButtonUnmaskSwap", "SwingXtimes", "PatternLock"])
    ap.add_argument("--composers", nargs="+", default=["oracle", "current_view"],
                    help="oracle, current_view, memory, memory-no-<mechanism>, memory-always")
    ap.add_argument("--executor", default="fast", choices=["fast", "motion_planning"])
    ap.add_argument("--split", default="val")
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--workers", type=int, default=max(1, (os.cpu_count() or 2)))
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    jobs = [(t, c, a.executor, a.split, k) for t in a.tasks for c in a.composers for k in range(a.episodes)]
    rows = []
    if a.out and os.path.exists(a.out):  # resume: keep finished episodes, run only the others
        with open(a.out) as f:
            done = [json.loads(line) for line in f if line.strip()]
        keys = {(r["task"], r["composer"], r["executor"], r["split"], r["episode"]) for r in done}
        rows = [r for r in done if (r["task"], r["composer"], r["executor"], r["split"], r["episode"]) in set(jobs)]
        jobs = [j for j in jobs if j not in keys]
        print(f"resuming: {len(rows)} episodes already in {a.out}, {len(jobs)} to run")
    t0 = time.time()
    out = open(a.out, "a") if a.out else None
    with mp.get_context("spawn").Pool(a.workers, maxtasksperchild=None) as pool:
        for row in pool.imap_unordered(run_one, jobs) if jobs else []:
            rows.append(row)
            if out:
                out.write(json.dumps(row) + "\n")
                out.flush()
    print(f"\n{len(rows)} episodes in {time.time() - t0:.0f} s with {a.workers} workers, executor={a.executor}, "
          f"split={a.split}, episodes 0..{a.episodes - 1}")
    print("| task | composer | success | 95% CI | mean decisions | s/episode | failures |")
    print("|---|---|---|---|---|---|---|")
    for t in a.tasks:
        for c in a.composers:
            rs = [r for r in rows if r["task"] == t and r["composer"] == c]
            k = sum(r["success"] for r in rs)
            lo, hi = wilson(k, len(rs))
            statuses = {}
            for r in rs:
                if not r["success"]:
                    statuses[r["status"]] = statuses.get(r["status"], 0) + 1
            print(f"| {t} | {c} | {k}/{len(rs)} = {100 * k / max(1, len(rs)):.0f}% | [{100 * lo:.0f}, {100 * hi:.0f}] | "
                  f"{sum(r['decisions'] for r in rs) / max(1, len(rs)):.1f} | "
                  f"{sum(r['seconds'] for r in rs) / max(1, len(rs)):.1f} | {statuses or '-'} |")


if __name__ == "__main__":
    main()
