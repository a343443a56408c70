"""VideoUnmask: remember from a video which container came down over which cube.

**Task Description:**
A video plays at reset while the robot holds still: for 32 steps the containers are off the table
and only the three cubes are visible; at step 32 identical containers come down over them and the
scene stays still to step 64.  The robot must then lift the container hiding the instructed colour
(hard: put it down and lift the one hiding a second colour).

**Randomizations:**
- container positions uniform in [-0.17, 0.17]^2 (world x, y), gap >= 4 cm, yaw in [0, 90 deg)
- counts per difficulty: easy 3 containers, medium 5, hard 8; one pick (easy, medium) or two (hard)
- which colours (red, green, blue) go under containers 0-2; the others are empty decoys

**Success Conditions:**
- the container hiding the first colour lifted above 15 cm; for hard, that container put down and
  then the one hiding the second colour lifted
- fails as soon as a wrong container is lifted above 15 cm during a pick or put-down subgoal

**Memory:**
entity-container binding formed from the demonstration video (the cubes seen, then covered).

**RoboMME defects fixed:**
- hard asks for 15 containers and keeps whatever fits before the first failed placement (10), so its
  count varies by seed; here hard always has 8, placed by rejection sampling (the layout is redrawn
  until all 8 fit).
"""

from __future__ import annotations

import numpy as np

from ..sampling import Footprint, sample_placements
from .containers import OUTER_HALF, ContainerTask

COUNTS = {
    "easy": dict(containers=3, swaps=(0, 0), picks=(1, 1)),
    "medium": dict(containers=5, swaps=(0, 0), picks=(1, 1)),
    "hard": dict(containers=8, swaps=(0, 0), picks=(2, 2)),
}
REGION = 0.17
MIN_GAP = 0.04
MAX_CONTAINERS = 8


def place_in_region(rng, n: int, avoid=(), region: float = REGION, min_gap: float = MIN_GAP) -> list[Footprint]:
    """``n`` container footprints uniform in the square, apart from each other and from ``avoid``."""

    def propose(rng):
        return Footprint(
            rng.uniform(-region, region, 2), half=(OUTER_HALF, OUTER_HALF), yaw=float(rng.uniform(0, np.pi / 2))
        )

    while True:
        try:
            return sample_placements(rng, [propose] * n, placed=list(avoid), min_gap=min_gap, tries=500)
        except RuntimeError:  # jammed: draw the whole layout again
            continue


class VideoUnmaskEnv(ContainerTask):
    task_name = "VideoUnmask"
    memory = "entity-container binding from the video"
    max_decisions = 12
    counts = COUNTS
    built_containers = MAX_CONTAINERS
    video = True

    def place_containers(self, rng, n):
        self.use_containers(place_in_region(rng, n))

    def instruction_opening(self):
        return "watch the video carefully"
