"""The ``simplearm`` command.

    simplearm demo [--task ButtonUnmaskSwap] [--episode 0] [--executor fast] [--out videos]
    simplearm tasks

Evaluation (``eval``, ``report``, ``record``) and RL (``rl``) arrive with their issues.
"""
from __future__ import annotations

import argparse
import sys
import time


def _rollout(env, episode: int, echo=print):
    obs, info = env.reset(options={"episode": episode})
    frames = list(info["frames"])
    echo(f"  instruction: {obs['instruction']}")
    done = False
    while not done:
        echo(f"  -> {obs['subgoal']}")
        obs, _, terminated, truncated, info = env.step(obs["subgoal"])
        frames += info["frames"]
        done = terminated or truncated
    return info, frames


def demo(args) -> int:
    import gymnasium as gym

    import simplearm_gym  # noqa: F401
    from simplearm_gym.video import write_video

    for composer in args.composers:
        env = gym.make(f"SimpleARM/{args.task}-v0", composer=composer, executor=args.executor, split=args.split)
        t0 = time.time()
        print(f"{args.task} {args.split} episode {args.episode}: composer={composer}, executor={args.executor}")
        info, frames = _rollout(env, args.episode)
        path = write_video(frames, f"{args.out}/{args.task}_{args.split}{args.episode}_{composer}_{args.executor}.mp4")
        print(f"  status={info['status']}  decisions={info['decisions']}  control steps={info['elapsed_steps']}  "
              f"{time.time() - t0:.1f} s  video: {path}")
        env.close()
    return 0


def tasks(args) -> int:
    import simplearm_gym

    for suite, names in simplearm_gym.TASKS.items():
        marks = [f"{n}{'' if n in simplearm_gym.IMPLEMENTED_TASKS else ' (planned)'}" for n in names]
        print(f"{suite}: {', '.join(marks)}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="simplearm", description="SimpleARM memory tasks on ManiSkill3")
    sub = ap.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="one episode per composer, printed and saved as mp4")
    d.add_argument("--task", default="ButtonUnmaskSwap")
    d.add_argument("--episode", type=int, default=0, help="episode index in the split")
    d.add_argument("--split", default="val", choices=["train", "val", "test"])
    d.add_argument("--executor", default="fast", choices=["fast", "motion_planning"])
    d.add_argument("--composers", nargs="+", default=["current_view", "oracle"])
    d.add_argument("--out", default="videos")
    d.set_defaults(fn=demo)
    t = sub.add_parser("tasks", help="list the tasks by suite")
    t.set_defaults(fn=tasks)
    args = ap.parse_args(argv)
    return args.fn(args)


if __name__ == "__main__":
    sys.exit(main())
