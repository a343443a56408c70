"""Put MemoryWrapper under an agent you already have: your own composer and your own policy.

    python examples/wrap_your_agent.py --episodes 3

The composer here is yours (a callable that sees only the current observation and returns a subgoal
text); the environment is built with ``composer=None`` so it proposes nothing itself.  The policy
executes the subgoal's structured fields (verb id and pixel) exactly as it would without memory.
With the wrapper, the same composer and the same policy solve PatternLock, whose next move is history.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import simplearm_gym  # noqa: F401  (registers SimpleARM/<Task>-v0)
from simplearm_gym.wrappers.memory import MemoryWrapper

MOVES = ["forward", "backward", "left", "right", "forward-left", "forward-right", "backward-left", "backward-right"]


class MyComposer:
    """A composer without memory: the route the demonstration traced is gone, so it guesses a move."""

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)

    def __call__(self, obs: dict) -> str:
        return f"move {MOVES[int(self.rng.integers(len(MOVES)))]}"


def my_policy(obs: dict) -> dict:
    """Executes whatever subgoal it is given, from the structured fields of the observation."""
    return {"verb": int(obs["subgoal_verb"]), "point": np.asarray(obs["subgoal_point"], dtype=np.int64)}


def run(env, composer, episode: int, wrapped: bool) -> str:
    obs, info = env.reset(options={"episode": episode})
    done = False
    while not done:
        if wrapped:  # the wrapper called the composer and wrote the (maybe rewritten) subgoal into obs
            action = my_policy(obs)
        else:  # without it, the policy executes the composer's proposal
            action = composer(obs)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    return info["status"]


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="PatternLock")
    ap.add_argument("--episodes", type=int, default=3)
    a = ap.parse_args(argv)
    plain = gym.make(f"SimpleARM/{a.task}-v0", composer=None)
    results = {"without": [], "with": []}
    for k in range(a.episodes):
        results["without"].append(run(plain, MyComposer(k), k, wrapped=False))
        wrapped = MemoryWrapper(plain, composer=MyComposer(k))
        results["with"].append(run(wrapped, wrapped.composer, k, wrapped=True))
        print(
            f"episode {k}: your composer alone -> {results['without'][-1]}; with MemoryWrapper -> {results['with'][-1]}"
        )
    for key, statuses in results.items():
        print(f"{key} MemoryWrapper: {statuses.count('success')}/{len(statuses)} succeeded")
    plain.close()
    return results


if __name__ == "__main__":
    main()
