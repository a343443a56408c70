"""Measure the rendered colours of our scene, per object kind and colour, for the memory's detectors.

    python scripts/calibrate_colors.py --episodes 6

Renders val episodes of the implemented tasks, takes each object's pixels from the simulator's
segmentation (which only this script and the oracle may use) and prints HSV percentiles
(OpenCV convention: H in [0, 180), S and V in [0, 255]).  The memory layer's colour predicates in
``simplearm_gym/memory/colors.py`` were set from this output.
"""

from __future__ import annotations

import argparse
from collections import defaultdict

import cv2
import gymnasium as gym
import numpy as np

import simplearm_gym  # noqa: F401


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=list(simplearm_gym.IMPLEMENTED_TASKS))
    ap.add_argument("--episodes", type=int, default=6)
    a = ap.parse_args()
    samples = defaultdict(list)
    for task in a.tasks:
        env = gym.make(f"SimpleARM/{task}-v0", composer="oracle", split="val")
        base = env.unwrapped
        groups = defaultdict(list)  # the table and the robot, by entity name
        for seg_id, ent in base.task.segmentation_id_map.items():
            name = getattr(ent, "name", "")
            if "table" in name:
                groups["table"].append(seg_id)
            elif name.startswith("panda") or "camera" in name:
                groups["robot"].append(seg_id)
        for k in range(a.episodes):
            obs, info = env.reset(options={"episode": k})
            for step in range(4):
                frame = base._last_frame
                hsv = cv2.cvtColor(frame["front_rgb"], cv2.COLOR_RGB2HSV).reshape(-1, 3)
                seg = frame["_segmentation"].reshape(-1)
                for name, obj in base.task.objects.items():
                    ids = base.task._seg_index.get(name, [])
                    mask = np.isin(seg, ids)
                    if mask.sum() >= 4:
                        label = obj.kind + (f"/{obj.color}" if obj.color else "")
                        if name.startswith("flash"):
                            label = "flash"
                        samples[label].append(hsv[mask])
                for label, ids in groups.items():
                    mask = np.isin(seg, ids)
                    if mask.any():
                        samples[label].append(hsv[mask][::20])
                obs, _, term, trunc, info = env.step(obs["subgoal"])
                if term or trunc:
                    break
        env.close()
    print("| kind | pixels | H p2/p50/p98 | S p2/p50/p98 | V p2/p50/p98 |")
    print("|---|---|---|---|---|")
    for label, chunks in sorted(samples.items()):
        x = np.concatenate(chunks)
        if not len(x):
            continue
        h = x[:, 0].astype(int)
        if label.endswith("red") or label == "flash":
            h = np.where(h > 90, h - 180, h)  # red wraps around 0
        p = lambda v: "/".join(str(int(q)) for q in np.percentile(v, [2, 50, 98]))  # noqa: E731
        print(f"| {label} | {len(x)} | {p(h)} | {p(x[:, 1])} | {p(x[:, 2])} |")


if __name__ == "__main__":
    main()
