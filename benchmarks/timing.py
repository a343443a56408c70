"""Timings on this machine: reset, subgoal step and episode per executor, and rendering rate.

    python benchmarks/timing.py --tasks ButtonUnmaskSwap SwingXtimes PatternLock --episodes 3

All figures come from one process run one after another, so the executor ratios compare like with
like.  Episodes are val-split episodes 0..N-1 run with the oracle composer.
"""

from __future__ import annotations

import argparse
import statistics as st
import time

import gymnasium as gym

import simplearm_gym  # noqa: F401


def time_task(task: str, executor: str, episodes: int) -> dict:
    t0 = time.perf_counter()
    env = gym.make(f"SimpleARM/{task}-v0", composer="oracle", executor=executor, split="val")
    make_s = time.perf_counter() - t0
    resets, steps, eps, frames, sim_steps = [], [], [], 0, 0
    for k in range(episodes):
        t_ep = time.perf_counter()
        t0 = time.perf_counter()
        obs, info = env.reset(options={"episode": k})
        resets.append(time.perf_counter() - t0)
        frames += len(info["frames"])
        done = False
        while not done:
            t0 = time.perf_counter()
            obs, _, term, trunc, info = env.step(obs["subgoal"])
            steps.append(time.perf_counter() - t0)
            frames += len(info["frames"])
            done = term or trunc
        sim_steps += info["elapsed_steps"]
        eps.append(time.perf_counter() - t_ep)
    base = env.unwrapped
    t0 = time.perf_counter()
    n_render = 20
    for _ in range(n_render):
        base.task.capture()
    render_s = (time.perf_counter() - t0) / n_render
    env.close()
    return dict(
        task=task,
        executor=executor,
        make=make_s,
        reset=st.mean(resets),
        step=st.mean(steps),
        episode=st.mean(eps),
        frames=frames / len(eps),
        clock=sim_steps / len(eps),
        render=render_s,
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=["ButtonUnmaskSwap", "SwingXtimes", "PatternLock"])
    ap.add_argument("--executors", nargs="+", default=["fast", "motion_planning"])
    ap.add_argument("--episodes", type=int, default=3)
    a = ap.parse_args()
    rows = [time_task(t, x, a.episodes) for t in a.tasks for x in a.executors]
    print(f"\noracle composer, val episodes 0..{a.episodes - 1}, one process")
    print(
        "| task | executor | make (s) | reset (s) | subgoal step (s) | episode (s) | frames/episode | "
        "control steps/episode | render both cameras (ms) | frames/s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['task']} | {r['executor']} | {r['make']:.1f} | {r['reset']:.2f} | {r['step']:.2f} | "
            f"{r['episode']:.1f} | {r['frames']:.0f} | {r['clock']:.0f} | {1000 * r['render']:.0f} | "
            f"{1 / r['render']:.1f} |"
        )
    for t in a.tasks:
        by = {r["executor"]: r for r in rows if r["task"] == t}
        if "fast" in by and "motion_planning" in by:
            print(
                f"{t}: motion planning / fast episode time = "
                f"{by['motion_planning']['episode'] / by['fast']['episode']:.1f}x"
            )


if __name__ == "__main__":
    main()
