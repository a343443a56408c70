"""The ``simplearm`` command.

    simplearm demo [--task ButtonUnmaskSwap] [--episode 3] [--executor fast] [--agents nomem memory oracle]
    simplearm tasks
    simplearm eval --tasks all --agents main ablations --out results/eval/results.jsonl
    simplearm report results/eval/results.jsonl --out results/eval
    simplearm record --task ButtonUnmaskSwap --episode 3 --agent memory --out results/videos
    simplearm rl train --tasks ButtonUnmaskSwap --agents all --seeds 0 1 2 --out results/rl
    simplearm rl report results/rl

``demo`` runs the same episode once per agent: ``nomem`` (the memoryless current-view composer
alone), ``memory`` (that composer under MemoryWrapper) and ``oracle`` (the privileged composer),
prints each decision, the memory's reads and the outcomes, and writes one mp4 per agent (plus the
memory's trace as JSON lines).

``eval`` runs the evaluation protocol (tasks x agents x policy seeds x episodes, resumable),
``report`` turns results files into the paper's tables and figures, ``record`` saves an episode as
an mp4 with the memory's view drawn on it; ``rl train`` / ``rl report`` train and report the
stable-baselines3 baselines at the subgoal level (``simplearm_gym.rl``).
"""

from __future__ import annotations

import argparse
import sys
import time


AGENTS = ("nomem", "memory", "oracle")


def _make(agent: str, args):
    import gymnasium as gym

    import simplearm_gym  # noqa: F401
    from simplearm_gym.wrappers.memory import MemoryWrapper

    if agent not in AGENTS:
        raise SystemExit(f"unknown agent {agent!r}; accepted: {', '.join(AGENTS)}")
    composer = "oracle" if agent == "oracle" else "current_view"
    env = gym.make(f"SimpleARM/{args.task}-v0", composer=composer, executor=args.executor, split=args.split)
    return MemoryWrapper(env) if agent == "memory" else env


def _describe_memory(record: dict) -> str | None:
    if record.get("note"):
        return record["note"]
    if not record.get("read"):
        return None
    if record.get("rewritten"):
        return f"memory rewrote '{record['proposal']}' -> '{record['subgoal']}'"
    if record.get("abstained"):
        return f"memory abstained ({', '.join(record['abstained'])}): proposal kept"
    return "memory read: proposal confirmed"


def _rollout(env, episode: int, echo=print):
    obs, info = env.reset(options={"episode": episode})
    frames = list(info["frames"])
    echo(f"  instruction: {obs['instruction']}")
    done = False
    while not done:
        said = _describe_memory(info.get("memory", {}))
        if said:
            echo(f"     [{said}]")
        echo(f"  -> {obs['subgoal']}")
        obs, _, terminated, truncated, info = env.step(obs["subgoal"])
        frames += info["frames"]
        done = terminated or truncated
    return info, frames


def demo(args) -> int:
    from simplearm_gym.video import write_video

    outcomes = []
    for agent in args.agents:
        env = _make(agent, args)
        t0 = time.time()
        print(f"{args.task} {args.split} episode {args.episode}: agent={agent}, executor={args.executor}")
        info, frames = _rollout(env, args.episode)
        stem = f"{args.out}/{args.task}_{args.split}{args.episode}_{agent}_{args.executor}"
        path = write_video(frames, stem + ".mp4")
        extra = ""
        if agent == "memory":
            extra = f"  trace: {env.export_trace(stem + '_trace.jsonl')}"
        print(
            f"  status={info['status']}  decisions={info['decisions']}  control steps={info['elapsed_steps']}  "
            f"{time.time() - t0:.1f} s  video: {path}{extra}"
        )
        outcomes.append((agent, info["status"], info["decisions"]))
        env.close()
    print("\noutcomes: " + ", ".join(f"{a}={s} ({d} decisions)" for a, s, d in outcomes))
    return 0


def tasks(args) -> int:
    import simplearm_gym

    from .envs.registration import EXTRA_TASKS

    for suite, names in simplearm_gym.TASKS.items():
        marks = [f"{n}{'' if n in simplearm_gym.IMPLEMENTED_TASKS else ' (planned)'}" for n in names]
        print(f"{suite}: {', '.join(marks)}")
    if EXTRA_TASKS:
        print(f"extra (ours, beyond the benchmark): {', '.join(EXTRA_TASKS)}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="simplearm", description="SimpleARM memory tasks on ManiSkill3")
    sub = ap.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="the same episode without memory, with MemoryWrapper and with the oracle")
    d.add_argument("--task", default="ButtonUnmaskSwap")
    d.add_argument("--episode", type=int, default=3, help="episode index in the split")
    d.add_argument("--split", default="val", choices=["train", "val", "test"])
    d.add_argument("--executor", default="fast", choices=["fast", "motion_planning"])
    d.add_argument("--agents", nargs="+", default=list(AGENTS), choices=AGENTS)
    d.add_argument("--out", default="videos")
    d.set_defaults(fn=demo)
    t = sub.add_parser("tasks", help="list the tasks by suite")
    t.set_defaults(fn=tasks)
    from .eval import cli as eval_cli

    e = sub.add_parser(
        "eval",
        help="run the evaluation protocol into a resumable results file",
        description=eval_cli.__doc__,
        epilog=eval_cli.EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    eval_cli.add_eval_arguments(e)
    e.set_defaults(fn=eval_cli.run_eval)
    r = sub.add_parser("report", help="tables and figures from results files", add_help=False)
    r.set_defaults(fn=None, module="report")
    v = sub.add_parser("record", help="an episode as mp4 with the memory's view drawn on it", add_help=False)
    v.set_defaults(fn=None, module="record")
    sub.add_parser("rl", help="train the RL baselines (stable-baselines3) and report them", add_help=False)
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "rl":
        from .rl import cli as rl_cli

        return rl_cli.main(argv[1:])
    if argv and argv[0] in ("report", "record"):  # their own parsers, so that --help shows their options
        import importlib

        return importlib.import_module(f"simplearm_gym.eval.{argv[0]}").main(argv[1:])
    args = ap.parse_args(argv)
    return args.fn(args)


if __name__ == "__main__":
    sys.exit(main())
