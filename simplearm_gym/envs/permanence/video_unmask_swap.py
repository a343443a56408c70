"""VideoUnmaskSwap: follow a cube's container through swaps shown in a video.

**Task Description:**
A video plays at reset while the robot holds still: for 32 steps the containers are off the table
and the three cubes are visible; at step 32 identical containers come down over them; from step 64
pairs of containers swap places (50 steps each, along two lanes 7 cm apart), with the cubes taken
away during the swaps and back under their moved containers afterwards.  The robot must then lift
the container hiding the instructed colour (two picks: put it down and lift the one hiding a second
colour).

**Randomizations:**
- layout: 4 containers at (-0.05, -0.1), (-0.05, 0.1), (0.1, 0.1), (0.1, -0.1); 3 containers (easy)
  in a triangle (-0.05, -0.1), (-0.05, 0.1), (0.1, 0) or a line (0, -0.15), (0, 0.15), (0, 0); the
  whole layout rotated about the origin by an angle uniform in [0, 2 pi); each container within
  +-4.25 cm of its point, 2 cm gap, random yaw in [0, 90 deg)
- which colours (red, green, blue) go under containers 0-2; a fourth container is always empty
- swaps: the first two start from different containers among 0-2, the third from one of the others;
  each swaps with the container nearest to it when it starts
- counts per difficulty: easy 3 containers, 1-2 swaps, 1-2 picks; medium 4, 1-2, 1; hard 4, 2-3, 2

**Success Conditions:**
- the container hiding the first colour lifted above 15 cm; with two picks, that container put down
  and then the one hiding the second colour lifted
- fails as soon as a wrong container is lifted above 15 cm during a pick or put-down subgoal

**Memory:**
entity-container binding formed from the demonstration video and carried through 1-3 swaps in it.

**RoboMME defects fixed:**
- the layout rotation passes degrees (0, 180) to a function that expects radians (7); here the
  angle is drawn uniformly in radians over the full turn, which is what that code does in effect.
"""

from __future__ import annotations

import numpy as np

from .containers import ContainerTask

COUNTS = {
    "easy": dict(containers=3, swaps=(1, 2), picks=(1, 2)),
    "medium": dict(containers=4, swaps=(1, 2), picks=(1, 1)),
    "hard": dict(containers=4, swaps=(2, 3), picks=(2, 2)),
}


class VideoUnmaskSwapEnv(ContainerTask):
    task_name = "VideoUnmaskSwap"
    memory = "entity-container binding from the video, through swaps"
    max_decisions = 12
    counts = COUNTS
    video = True

    def place_containers(self, rng, n):
        self.place_layout(rng, lambda: self._rotated_layout(rng, n))

    @staticmethod
    def _rotated_layout(rng, n):
        if n == 4:
            points = [(-0.05, -0.1), (-0.05, 0.1), (0.1, 0.1), (0.1, -0.1)]
        elif rng.random() < 0.5:
            points = [(-0.05, -0.1), (-0.05, 0.1), (0.1, 0.0)]
        else:
            points = [(0.0, -0.15), (0.0, 0.15), (0.0, 0.0)]
        a = rng.uniform(0, 2 * np.pi)
        rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        return [tuple(rot @ np.asarray(p)) for p in points]

    def instruction_opening(self):
        return "watch the video carefully"
