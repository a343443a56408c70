"""Run one episode of a task with each built-in composer, print the outcome, save an mp4 of each.

python examples/run_composers.py --task ButtonUnmaskSwap --episode 0 --out videos
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import simplearm_gym  # noqa: F401  (registers SimpleARM/<Task>-v0)
from simplearm_gym.video import write_video


def run_episode(env, episode: int):
    obs, info = env.reset(options={"episode": episode})
    frames = list(info["frames"])
    print(f"  instruction: {obs['instruction']}")
    done = False
    while not done:
        print(f"  -> {obs['subgoal']}")
        obs, _, terminated, truncated, info = env.step(obs["subgoal"])  # execute the proposed subgoal
        frames += info["frames"]
        done = terminated or truncated
    return info, frames


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="ButtonUnmaskSwap")
    ap.add_argument("--episode", type=int, default=0, help="episode index in the split")
    ap.add_argument("--split", default="val")
    ap.add_argument("--executor", default="fast", choices=["fast", "motion_planning"])
    ap.add_argument("--composers", nargs="+", default=["current_view", "oracle"])
    ap.add_argument("--out", default="videos")
    a = ap.parse_args(argv)
    results = {}
    for composer in a.composers:
        env = gym.make(f"SimpleARM/{a.task}-v0", composer=composer, executor=a.executor, split=a.split)
        t0 = time.time()
        print(f"{a.task} episode {a.episode} ({a.split}), composer={composer}, executor={a.executor}")
        info, frames = run_episode(env, a.episode)
        path = write_video(frames, f"{a.out}/{a.task}_{a.split}{a.episode}_{composer}_{a.executor}.mp4")
        print(
            f"  status={info['status']} decisions={info['decisions']} steps={info['elapsed_steps']} "
            f"time={time.time() - t0:.1f}s video={path}"
        )
        results[composer] = info["status"]
        env.close()
    return results


if __name__ == "__main__":
    main()
