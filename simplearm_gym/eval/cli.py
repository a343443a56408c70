"""``simplearm eval`` (also ``python -m simplearm_gym.eval``): run the protocol, write the results file."""

from __future__ import annotations

import argparse
import os
import sys
import time

from .agents import ABLATIONS, MAIN_AGENTS
from .protocol import DEFAULT_SEEDS

EPILOG = f"""agents: {" ".join(MAIN_AGENTS)}; ablations: {" ".join(ABLATIONS)}; also recent<K>, keyframes<B>.
'main' stands for the main agents, 'ablations' for all ablations.

example (the paper's protocol on one suite, resumable):
  simplearm eval --tasks Counting --agents main --workers 2 --out results/eval/counting.jsonl
  simplearm report results/eval/counting.jsonl --out results/eval/report

the real RoboMME benchmark (multi_choice; run in RoboMME's venv; agents nomem, memory, oracle and the
ablations; 'main' stands for those three; --split test for the final table only, develop on train/val):
  .venv-robomme/bin/python -m simplearm_gym.eval --env robomme --tasks all --agents main --split test \
      --episodes 10 --workers 2 --out results/eval/robomme.jsonl
"""


def add_eval_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument(
        "--env",
        default="simplearm",
        choices=["simplearm", "robomme"],
        help="our ManiSkill tasks (default), or the real RoboMME benchmark in its multi_choice "
        "action space (needs RoboMME's venv)",
    )
    ap.add_argument(
        "--max-decisions",
        type=int,
        default=60,
        help="RoboMME only: most multi_choice commands per episode (status max_decisions past it)",
    )
    ap.add_argument(
        "--tasks",
        nargs="+",
        default=["all"],
        help="task names, suite names (Counting, Permanence, Reference, Imitation) or 'all'",
    )
    ap.add_argument("--agents", nargs="+", default=["main"], help="agent names (see below), 'main', 'ablations'")
    ap.add_argument("--split", default="test", choices=["train", "val", "test"])
    ap.add_argument("--seeds", nargs="+", type=int, default=list(DEFAULT_SEEDS), help="policy seeds")
    ap.add_argument("--episodes", type=int, default=50, help="episodes per task, from --first-episode on")
    ap.add_argument("--first-episode", type=int, default=0)
    ap.add_argument("--executor", default="fast", choices=["fast", "motion_planning"])
    ap.add_argument(
        "--noise", nargs="+", default=["clean"], help="image perturbations: clean, gauss<sigma>, bright<+-%%>"
    )
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="local worker processes (or Ray CPUs)")
    ap.add_argument(
        "--ray-address",
        default=None,
        help="run the episodes as Ray tasks: 'auto' (a running cluster), HOST:PORT, or 'local' "
        "(start one here with --workers CPUs)",
    )
    ap.add_argument("--traces", default=None, help="write each memory agent's trace under this folder")
    ap.add_argument("--out", required=True, help="results file (JSON lines); an existing one is resumed")
    ap.add_argument(
        "--skip-done",
        nargs="+",
        default=[],
        metavar="RESULTS.jsonl",
        help="other results files whose episodes count as done here (merging machines' runs)",
    )
    ap.add_argument(
        "--run-unused-ablations",
        action="store_true",
        help="also run ablations of a mechanism the episode's specification does not use (by "
        "default skipped where the memory's row shows it unused: they repeat the memory's run)",
    )
    ap.add_argument("--quiet", action="store_true", help="no progress bar")


def expand_agents(names) -> list[str]:
    out: list[str] = []
    for n in names:
        group = MAIN_AGENTS if n == "main" else ABLATIONS if n == "ablations" else (n,)
        out += [a for a in group if a not in out]
    return out


def run_eval(args) -> int:
    if getattr(args, "env", "simplearm") == "robomme":  # imports nothing of our simulator stack
        from .robomme_live import run_eval as run_robomme_eval

        return run_robomme_eval(args)
    from .protocol import Protocol, ResultsFile, row_key
    from .runner import execute, unused_ablation_keys

    try:
        protocol = Protocol(
            tasks=tuple(args.tasks),
            agents=tuple(expand_agents(args.agents)),
            seeds=tuple(args.seeds),
            episodes=args.episodes,
            split=args.split,
            executor=args.executor,
            first_episode=args.first_episode,
            noise=tuple(args.noise),
        )
    except ValueError as e:
        raise SystemExit(f"simplearm eval: {e}") from e
    n = len(protocol.jobs())
    missing = [p for p in args.skip_done if not os.path.isfile(p)]
    if missing:
        raise SystemExit(f"simplearm eval: --skip-done: no such results file: {', '.join(missing)}")
    print(
        f"{len(protocol.tasks)} tasks x {len(protocol.agents)} agents x {len(protocol.seeds)} seeds x "
        f"{protocol.episodes} episodes ({protocol.split} split, {protocol.executor} executor) = {n} episodes "
        f"-> {args.out}"
    )
    t0 = time.time()
    rows = execute(
        protocol,
        args.out,
        workers=args.workers,
        ray_address=args.ray_address,
        trace_dir=args.traces,
        progress=not args.quiet,
        log=print,
        done_elsewhere=args.skip_done,
        run_unused_ablations=args.run_unused_ablations,
    )
    jobs = protocol.jobs()
    left = [j for j in jobs if j.key not in {row_key(r) for r in rows}]
    other = [r for p in args.skip_done for r in ResultsFile(p).rows()]
    elsewhere = {row_key(r) for r in other} & {j.key for j in left}
    unused = (
        set()
        if args.run_unused_ablations
        else unused_ablation_keys([j for j in left if j.key not in elsewhere], rows + other)
    )
    print(
        f"{len(rows)}/{n} episodes recorded in {args.out}"
        + (f", {len(elsewhere)} in --skip-done files" if elsewhere else "")
        + (f", {len(unused)} unused-mechanism ablations not run" if unused else "")
        + f" ({time.time() - t0:.0f} s this run)"
    )
    from .report import success_table

    print(success_table(rows))
    return 0 if len(rows) + len(elsewhere) + len(unused) == n else 1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="simplearm eval", description=__doc__, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_eval_arguments(ap)
    return run_eval(ap.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
