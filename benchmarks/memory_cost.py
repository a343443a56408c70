"""What the memory costs: time per frame (median, p95) and its share of an episode's wall time.

    python benchmarks/memory_cost.py --episodes 3 --executors fast motion_planning

Runs val episodes with MemoryWrapper around the current-view composer, timing the memory's own
work (frames, access, rewrite) separately from the environment's.  One process, one core.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import simplearm_gym  # noqa: E402,F401
from simplearm_gym.memory.agent import SimpleARMMemory  # noqa: E402
from simplearm_gym.wrappers.memory import MemoryWrapper  # noqa: E402


class TimedMemory(SimpleARMMemory):
    def __init__(self, **kw):
        super().__init__(**kw)
        self.frame_times: list[float] = []
        self.total = 0.0

    def _frame(self, frame):
        t = time.perf_counter()
        super()._frame(frame)
        dt = time.perf_counter() - t
        self.frame_times.append(dt)
        self.total += dt

    def rewrite(self, proposal, obs):
        t = time.perf_counter()
        out = super().rewrite(proposal, obs)
        self.total += time.perf_counter() - t
        return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=list(simplearm_gym.IMPLEMENTED_TASKS))
    ap.add_argument("--executors", nargs="+", default=["fast", "motion_planning"])
    ap.add_argument("--episodes", type=int, default=3)
    a = ap.parse_args()
    print("| task | executor | frames | memory ms/frame median | p95 | memory s/episode | episode s | share |")
    print("|---|---|---|---|---|---|---|---|")
    for task in a.tasks:
        for ex in a.executors:
            env = MemoryWrapper(gym.make(f"SimpleARM/{task}-v0", composer="current_view", executor=ex, split="val"))
            mem = TimedMemory()
            env.memory = mem
            wall = 0.0
            for k in range(a.episodes):
                t0 = time.perf_counter()
                obs, info = env.reset(options={"episode": k})
                done = False
                while not done:
                    obs, _, term, trunc, info = env.step(obs["subgoal"])
                    done = term or trunc
                wall += time.perf_counter() - t0
            ft = np.array(mem.frame_times) * 1000
            print(
                f"| {task} | {ex} | {len(ft)} | {np.median(ft):.2f} | {np.percentile(ft, 95):.2f} | "
                f"{mem.total / a.episodes:.2f} | {wall / a.episodes:.1f} | {100 * mem.total / wall:.1f}% |"
            )
            env.close()


if __name__ == "__main__":
    main()
