"""``simplearm rl``: train the RL baselines and report them.

    simplearm rl train --tasks ButtonUnmaskSwap SwingXtimes PatternLock --agents all --seeds 0 1 2 \\
        --steps 512 --envs 2 --out results/rl
    simplearm rl report results/rl --out results/rl

``train`` runs every (seed, task, agent) not finished yet in ``--out`` (a finished run has a
``summary.json``; an interrupted one resumes from its last checkpoint), ``--jobs`` runs at a time,
each over ``--envs`` environment processes.  ``report`` writes the learning curves (PNG) and the
final-success and throughput tables (markdown).
"""

from __future__ import annotations

import argparse
import sys
import time

from .agents import LEARNED, REFERENCES, RL_AGENTS, rl_agent


def _expand_agents(names: list[str]) -> list[str]:
    out: list[str] = []
    for n in names:
        group = RL_AGENTS if n == "all" else LEARNED if n == "learned" else REFERENCES if n == "references" else (n,)
        for a in group:
            rl_agent(a)  # a clear error for an unknown name
            if a not in out:
                out.append(a)
    return out


def _expand_tasks(names: list[str]) -> list[str]:
    from ..eval.protocol import expand_tasks

    return list(expand_tasks(names))


def _one(job):
    from .train import train_run

    task, agent, seed, kw = job
    return train_run(task, agent, seed, **kw)


def train_main(args) -> int:
    try:
        agents, tasks = _expand_agents(args.agents), _expand_tasks(args.tasks)
    except ValueError as e:
        raise SystemExit(f"simplearm rl train: {e}") from e
    if args.steps < 1 or args.envs < 1 or args.jobs < 1 or args.eval_episodes < 1:
        raise SystemExit("simplearm rl train: --steps, --envs, --jobs and --eval-episodes must be positive integers")
    from .wrappers import IMAGE_SIZES

    if args.image_size is not None and args.image_size not in IMAGE_SIZES:
        raise SystemExit(
            f"simplearm rl train: --image-size {args.image_size} not accepted; "
            f"accepted: {IMAGE_SIZES.start}..{IMAGE_SIZES.stop - 1}"
        )
    stacked = [a for a in agents if rl_agent(a).stack]
    if args.image_size is not None and stacked:
        raise SystemExit(
            f"simplearm rl train: --image-size is not offered for {', '.join(stacked)} (stacked images); "
            "leave them out or drop --image-size"
        )
    kw = {
        "steps": args.steps,
        "out": args.out,
        "envs": args.envs,
        "eval_episodes": args.eval_episodes,
        "executor": args.executor,
        "image_size": args.image_size,
    }
    # every agent on a seed before the next seed
    jobs = [(t, a, s, kw) for s in args.seeds for t in tasks for a in agents]
    print(
        f"{len(tasks)} tasks x {len(agents)} agents x {len(args.seeds)} seeds = {len(jobs)} runs of {args.steps} "
        f"environment steps ({args.envs} envs each, {args.jobs} at a time) -> {args.out}"
    )
    t0 = time.time()
    if args.jobs == 1:
        summaries = [_one(j) for j in jobs]
    else:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        # not a multiprocessing.Pool: its daemonic workers could not start the runs' env processes
        with ProcessPoolExecutor(args.jobs, mp_context=mp.get_context("spawn")) as pool:
            summaries = list(pool.map(_one, jobs))
    print(f"{len(summaries)} runs done in {time.time() - t0:.0f} s")
    from .report import final_table

    print(final_table(summaries))
    return 0


def report_main(args) -> int:
    from .report import write_report

    try:
        path = write_report(args.results, args.out)
    except ValueError as e:
        raise SystemExit(f"simplearm rl report: {e}") from e
    print(f"wrote {path}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="simplearm rl", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = ap.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train the RL agents (resumable)")
    t.add_argument(
        "--tasks",
        nargs="+",
        default=["ButtonUnmaskSwap", "SwingXtimes", "PatternLock"],
        help="task names, suite names or 'all'",
    )
    t.add_argument(
        "--agents", nargs="+", default=["all"], help=f"{', '.join(RL_AGENTS)}; or 'all', 'learned', 'references'"
    )
    t.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    t.add_argument("--steps", type=int, default=512, help="environment steps (subgoal decisions) per run")
    t.add_argument("--envs", type=int, default=2, help="environment processes per run (SubprocVecEnv)")
    t.add_argument("--jobs", type=int, default=1, help="runs at a time")
    t.add_argument("--eval-episodes", type=int, default=10, help="test-split episodes measured after training")
    t.add_argument("--executor", default="fast", choices=["fast", "motion_planning"])
    t.add_argument(
        "--image-size",
        type=int,
        default=None,
        help="also observe the current view as an S x S image (SB3's CNN; 36..256; not with ppo-stackK)",
    )
    t.add_argument("--out", default="results/rl", help="folder of the runs")
    r = sub.add_parser("report", help="learning curves and tables from a folder of runs")
    r.add_argument("results", help="folder of the runs (simplearm rl train --out)")
    r.add_argument("--out", default=None, help="where to write report.md and the PNGs (default: the results folder)")
    args = ap.parse_args(argv)
    return train_main(args) if args.command == "train" else report_main(args)


if __name__ == "__main__":
    sys.exit(main())
