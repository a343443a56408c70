"""The memory on recorded RoboMME episodes, offline: decisions set right, correct proposals overturned,
and the memory's cost per RoboMME frame.

    python benchmarks/robomme_replay.py data/robomme --split val [--tasks BinFill ...] [--out decisions.jsonl]

Each recorded episode (``scripts/record_robomme.py``, RoboMME's own oracle in its multi-choice mode)
is replayed twice through ``MemoryWrapper(adapter="robomme")``: once with history-blind proposals (the
oracle's command with its history-dependent part replaced by a wrong alternative) and once with the
oracle's own commands.  "set right" counts the blind proposals the memory turned into the oracle's
command; "overturned" counts the correct proposals (the oracle's, and the blind run's where nothing
depends on history) it changed into something else.  Needs no simulator.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from simplearm_gym.eval import robomme_replay as rr  # noqa: E402
from simplearm_gym.memory.agent import SimpleARMMemory  # noqa: E402


def frame_costs(folders, ours=()) -> tuple[np.ndarray, np.ndarray]:
    """Milliseconds the memory spends on each frame of the RoboMME recordings, and of our own recorded
    episodes (``MemoryWrapper(record_episode=True).save_episode``), in one run on one core."""
    from simplearm_gym.memory.episode import replay_episode

    times: list[float] = []
    original = SimpleARMMemory._frame

    def timed(self, frame):
        t = time.perf_counter()
        original(self, frame)
        times.append(time.perf_counter() - t)

    SimpleARMMemory._frame = timed
    try:
        for folder in folders:
            rr.replay(rr.load_recording(folder), "oracle")
        robomme = np.array(times) * 1000
        times.clear()
        for path in ours:
            replay_episode(path)
    finally:
        SimpleARMMemory._frame = original
    return robomme, np.array(times) * 1000


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("root", help="the recordings' folder (holds <split>/<Task>/ep<k>/)")
    ap.add_argument("--split", default="val")
    ap.add_argument("--tasks", nargs="*")
    ap.add_argument("--seed", type=int, default=0, help="draw of the wrong alternatives")
    ap.add_argument("--out", help="write every decision as JSON lines")
    ap.add_argument("--cost", action="store_true", help="also time the memory per frame")
    ap.add_argument(
        "--ours",
        nargs="*",
        default=[],
        metavar="EPISODE.npz",
        help="with --cost, also time it on these recorded episodes of our tasks, in the same run",
    )
    ap.add_argument("--cost-only", action="store_true", help="only time the memory per frame (no scoring)")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args()
    folders = rr.recording_folders(a.root, a.tasks, a.split)
    if a.cost_only:
        report_costs(folders, a.ours)
        return
    say = None if a.quiet else print
    decisions = {p: rr.replay_all(folders, p, a.seed, say) for p in ("blind", "oracle")}
    if a.out:
        with open(a.out, "w") as f:
            for p, ds in decisions.items():
                for d in ds:
                    f.write(json.dumps({"proposer": p, **d.to_dict()}) + "\n")
    blind, oracle = rr.summarize(decisions["blind"]), rr.summarize(decisions["oracle"])
    print(f"\n{len(folders)} recorded {a.split} episodes")
    print(
        "| task | episodes | decisions | blind proposals set right | correct proposals overturned (blind run) "
        "| oracle proposals overturned |"
    )
    print("|---|---|---|---|---|---|")
    tot = np.zeros(5, int)
    for task in sorted(blind):
        b, o = blind[task], oracle[task]
        print(
            f"| {task} | {b['episodes']} | {b['decisions']} | {b['set_right']}/{b['to_set_right']} | "
            f"{b['overturned']}/{b['correct_proposals']} | {o['overturned']}/{o['correct_proposals']} |"
        )
        tot += [b["set_right"], b["to_set_right"], b["overturned"], o["overturned"], o["correct_proposals"]]
    rate = 100 * tot[0] / max(1, tot[1])
    print(f"| **all** | {len(folders)} | | **{tot[0]}/{tot[1]} ({rate:.1f}%)** | {tot[2]} | {tot[3]}/{tot[4]} |")
    if a.cost:
        report_costs(folders, a.ours)


def report_costs(folders, ours) -> None:
    robomme, mine = frame_costs(folders, ours)
    for name, ms in (("RoboMME", robomme), ("our", mine)):
        if len(ms):
            print(
                f"memory cost on {name} frames: {len(ms)} frames, median {np.median(ms):.2f} ms, "
                f"p95 {np.percentile(ms, 95):.2f} ms (one core)"
            )
    if len(robomme) and len(mine):
        print(f"RoboMME / ours, median: {np.median(robomme) / np.median(mine):.2f}x")


if __name__ == "__main__":
    main()
