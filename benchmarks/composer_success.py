"""Success of the built-in composers over a split's episodes, per task and executor.

    python benchmarks/composer_success.py --tasks ButtonUnmaskSwap SwingXtimes PatternLock \
        --executor fast --episodes 30 --composers oracle current_view --workers 2

Prints a table (success rate with a Wilson 95% interval, mean decisions, seconds per episode, and
for memory agents the share of episodes whose state matched the oracle at every decisive read) and
writes one JSON line per episode to --out; a run given the same --out resumes where it stopped.
The oracle and the memoryless composer run with ``frame_interval=0`` (only decision frames are
rendered): their outcome does not depend on the frames in between (tested), and rendering is most
of an episode's cost.  (``simplearm eval`` is the full protocol with seeds, baselines and a report;
this script keeps the composer names of the earlier results files.)
``--noise gauss5 gauss10 bright+20 bright-20`` repeats the sweep with perturbed images (the memory
sees them; the built-in composers and the simulator do not).
"""
from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time


from simplearm_gym.eval.stats import wilson  # noqa: E402


def make_agent_env(task, agent, executor, split, noise="clean"):
    """``oracle`` and ``current_view`` are composers; ``memory`` is the current-view composer under
    MemoryWrapper, ``memory-no-<mechanism>`` an ablation and ``memory-always`` unstructured access."""
    import gymnasium as gym
    import simplearm_gym  # noqa: F401

    composer = agent if agent in ("oracle", "current_view") else "current_view"
    # the built-in composers read only the frame they decide on: rendering the others changes nothing
    frames = 0 if agent in FRAMELESS else None
    env = gym.make(f"SimpleARM/{task}-v0", composer=composer, executor=executor, split=split, frame_interval=frames)
    if noise != "clean":
        from simplearm_gym.wrappers.noise import ImageNoise, parse_noise

        env = ImageNoise(env, **parse_noise(noise))
    if agent.startswith("memory"):
        from simplearm_gym.wrappers.memory import MemoryWrapper

        disable = (agent[len("memory-no-"):],) if agent.startswith("memory-no-") else ()
        env = MemoryWrapper(env, disable=disable, access="always" if agent == "memory-always" else "structured")
    return env


def run_one(args):
    from simplearm_gym.eval.accuracy import AccuracyMeter

    task, composer, executor, split, episode, noise = args
    key = (task, composer, executor, split, noise)
    env = _ENVS.get(key)
    if env is None:
        env = _ENVS[key] = make_agent_env(task, composer, executor, split, noise)
    t0 = time.time()
    obs, info = env.reset(options={"episode": episode})
    meter = AccuracyMeter(task)
    meter.update(info)
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(obs["subgoal"])
        meter.update(info)
        done = term or trunc
    state = info.get("memory", {}).get("state")
    return dict(task=task, composer=composer, executor=executor, split=split, episode=episode, noise=noise,
                memory_state=state, seed=info["episode_seed"], difficulty=info["difficulty"], status=info["status"],
                success=info["status"] == "success", decisions=info["decisions"], steps=info["elapsed_steps"],
                fail_reason=info["oracle"]["fail_reason"], seconds=round(time.time() - t0, 2),
                **(meter.summary() if composer.startswith("memory") else {}))


def row_key(r: dict) -> tuple:
    return (r["task"], r["composer"], r["executor"], r["split"], r["episode"], r.get("noise", "clean"))


_ENVS: dict = {}
FRAMELESS = ("oracle", "current_view")  # agents that read no frame but the one they decide on


def expand_tasks(names):
    from simplearm_gym.eval.protocol import expand_tasks as expand

    try:
        return expand(names)
    except ValueError as e:
        raise SystemExit(f"--tasks: {e}") from e


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=["ButtonUnmaskSwap", "SwingXtimes", "PatternLock"],
                    help="task names, suite names (Counting, Permanence, Reference, Imitation) or 'all'")
    ap.add_argument("--composers", nargs="+", default=["oracle", "current_view"],
                    help="oracle, current_view, memory, memory-no-<mechanism>, memory-always")
    ap.add_argument("--executor", default="fast", choices=["fast", "motion_planning"])
    ap.add_argument("--split", default="val")
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--workers", type=int, default=max(1, (os.cpu_count() or 2)))
    ap.add_argument("--first-episode", type=int, default=0)
    ap.add_argument("--noise", nargs="+", default=["clean"], help="clean, gauss<sigma>, bright<+-percent>")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    a.tasks = expand_tasks(a.tasks)
    episodes = range(a.first_episode, a.first_episode + a.episodes)
    # episode-major order, so that a run stopped early has covered every configuration evenly
    jobs = [(t, c, a.executor, a.split, k, n) for k in episodes for n in a.noise for t in a.tasks for c in a.composers]
    rows = []
    if a.out and os.path.exists(a.out):  # resume: keep finished episodes, run only the others
        with open(a.out) as f:
            done = [json.loads(line) for line in f if line.strip()]
        keys = {row_key(r) for r in done}
        wanted = set(jobs)
        rows = [r for r in done if row_key(r) in wanted]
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
          f"split={a.split}, episodes {episodes.start}..{episodes.stop - 1}")
    print("| task | composer | images | success | 95% CI | memory accurate | mean decisions | s/episode | failures |")
    print("|---|---|---|---|---|---|---|---|---|")
    for t, c, n in [(t, c, n) for n in a.noise for t in a.tasks for c in a.composers]:
        rs = [r for r in rows if r["task"] == t and r["composer"] == c and r.get("noise", "clean") == n]
        k = sum(r["success"] for r in rs)
        lo, hi = wilson(k, len(rs))
        statuses = {}
        for r in rs:
            if not r["success"]:
                statuses[r["status"]] = statuses.get(r["status"], 0) + 1
        scored = [r["memory_accurate"] for r in rs if r.get("memory_accurate") is not None]
        acc = f"{sum(scored)}/{len(scored)}" if scored else "-"
        print(f"| {t} | {c} | {n} | {k}/{len(rs)} = {100 * k / max(1, len(rs)):.0f}% | "
              f"[{100 * lo:.0f}, {100 * hi:.0f}] | {acc} | "
              f"{sum(r['decisions'] for r in rs) / max(1, len(rs)):.1f} | "
              f"{sum(r['seconds'] for r in rs) / max(1, len(rs)):.1f} | {statuses or '-'} |")


if __name__ == "__main__":
    main()
