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

from ..events import HideObjects, SwapObjects
from .button_unmask_swap import REVEAL_END, SWAP_LENGTH, SWAP_START, ButtonUnmaskSwapEnv

COUNTS = {"easy": dict(containers=3, swaps=(1, 2), picks=(1, 2)),
          "medium": dict(containers=4, swaps=(1, 2), picks=(1, 1)),
          "hard": dict(containers=4, swaps=(2, 3), picks=(2, 2))}


class VideoUnmaskSwapEnv(ButtonUnmaskSwapEnv):
    task_name = "VideoUnmaskSwap"
    memory = "entity-container binding from the video, through swaps"
    max_decisions = 12
    n_buttons = 0
    counts = COUNTS

    def build_scene(self):
        self._build_containers_and_cubes(4)

    def initialize_task(self, rng, difficulty):
        counts = self.counts[difficulty]
        n = counts["containers"]
        self.n_swaps = int(rng.integers(counts["swaps"][0], counts["swaps"][1] + 1))
        self.n_picks = int(rng.integers(counts["picks"][0], counts["picks"][1] + 1))
        self._place_layout(rng, n)
        self._assign_cubes(rng)
        self.instruction = self.video_instruction()
        self.params = dict(n_containers=n, n_swaps=self.n_swaps, n_picks=self.n_picks,
                           pick_colors=list(self.pick_colors))

    def _place_layout(self, rng, n):
        self._place_containers(rng, lambda: self._rotated_layout(rng, n))

    def _rotated_layout(self, rng, n):
        if n == 4:
            points = [(-0.05, -0.1), (-0.05, 0.1), (0.1, 0.1), (0.1, -0.1)]
        elif rng.random() < 0.5:
            points = [(-0.05, -0.1), (-0.05, 0.1), (0.1, 0.0)]
        else:
            points = [(0.0, -0.15), (0.0, 0.15), (0.0, 0.0)]
        a = rng.uniform(0, 2 * np.pi)
        rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        return [tuple(rot @ np.asarray(p)) for p in points]

    def video_instruction(self) -> str:
        second = (f", finally pick up another container hiding the {self.pick_colors[1]} cube"
                  if self.n_picks == 2 else "")
        return f"watch the video carefully, then pick up the container hiding the {self.pick_colors[0]} cube{second}"

    def build_events(self):
        events = [HideObjects(0, REVEAL_END, objects=[self.objects[c].entity for c in self.containers])]
        for j in range(self.n_swaps):
            start = SWAP_START + SWAP_LENGTH * j
            events.append(SwapObjects(start, start + SWAP_LENGTH, choose_pair=self._swap_chooser(j), lane_offset=0.07))
        self._swap_starts = []
        return events

    def demonstration(self):
        # the robot holds still while the video runs: reveal, drop, then the swaps
        hold = SWAP_START + SWAP_LENGTH * self.n_swaps + 1
        return [(lambda ex: ex.idle(hold), True)]

    def build_plan(self):
        return self._pick_plan()
