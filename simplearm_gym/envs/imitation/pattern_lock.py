"""PatternLock: retrace with the stick the grid pattern the demonstration traced.

**Task Description:**
A grid of identical grey targets lies on the table.  The demonstration moves the stick tip from a
start node through a sequence of neighbouring nodes; touched targets flash red for 40 steps and the
tip leaves a faint trail that fades within 40 steps.  The agent starts with the tip above the start
node and must retrace the same moves in order.

**Randomizations:**
- grid size: easy 3x3, medium 4x4, hard 5x5 (10 cm spacing, centred at (-0.1, 0), rows along x)
- the pattern: a random simple path over 8-connected neighbours between a random start and end, with
  2-4 (easy), 3-5 (medium) or 4-8 (hard) nodes; one of two instruction templates

**Success Conditions:**
- each move reaches the next node (tip within 1 cm horizontally, z < 0.1); after the video, the
  touched targets end with exactly the pattern's nodes in order
- fails as soon as the tip touches a target other than the expected or the previous one

**Memory:**
an ordered procedure: the route of moves traced in the demonstration and the progress through it.
"""

from __future__ import annotations

import numpy as np

from ..base import CurrentView, PlanStep
from ..events import Flash, Trail, set_actor_pose
from ..scene import build_sphere_marker, build_target
from ...subgoal import Subgoal
from .stick import StickTask

GRID = {"easy": 3, "medium": 4, "hard": 5}
NODES = {"easy": (2, 4), "medium": (3, 5), "hard": (4, 8)}
SPACING = 0.10
CENTER = np.array([-0.1, 0.0])
TARGET_RADIUS = 0.02
FLASH_HOLD = 40
MAX_GRID = 5
N_TRAIL = 24
MOVE_NAMES = {
    (1, 0): "forward",
    (-1, 0): "backward",
    (0, 1): "left",
    (0, -1): "right",
    (1, 1): "forward-left",
    (1, -1): "forward-right",
    (-1, 1): "backward-left",
    (-1, -1): "backward-right",
}


def sample_pattern(rng: np.random.Generator, size: int, lo: int, hi: int) -> list[tuple[int, int]]:
    """A random simple path over 8-connected grid neighbours, by randomised depth-first search."""
    cells = [(r, c) for r in range(size) for c in range(size)]
    while True:
        start = cells[int(rng.integers(len(cells)))]
        end = cells[int(rng.integers(len(cells)))]
        if start == end:
            continue
        path, seen = [start], {start}

        def dfs(node):
            if node == end:
                return True
            nbrs = [(node[0] + dr, node[1] + dc) for dr, dc in MOVE_NAMES]
            nbrs = [n for n in nbrs if 0 <= n[0] < size and 0 <= n[1] < size and n not in seen]
            for k in rng.permutation(len(nbrs)):
                n = nbrs[k]
                seen.add(n)
                path.append(n)
                if dfs(n):
                    return True
                path.pop()
            return False

        if dfs(start) and lo <= len(path) <= hi:
            return path


class PatternLockEnv(StickTask):
    task_name = "PatternLock"
    memory = "ordered route (demonstrated moves) with a progress index"
    max_decisions = 12

    def build_scene(self):
        for i in range(MAX_GRID * MAX_GRID):
            self.add_object(f"node_{i}", "target", build_target(self.scene, f"node_{i}", TARGET_RADIUS, 0.005, "grey"))
            self.add_object(
                f"flash_{i}", "marker", build_target(self.scene, f"flash_{i}", TARGET_RADIUS, 0.005, "flash_red")
            )
        for i in range(N_TRAIL):
            self.add_object(f"trail_{i}", "marker", build_sphere_marker(self.scene, f"trail_{i}"))

    def initialize_task(self, rng, difficulty):
        self.size = GRID[difficulty]
        lo, hi = NODES[difficulty]
        self.pattern = sample_pattern(rng, self.size, lo, hi)
        self.nodes = []
        offset = (self.size - 1) / 2
        for r in range(self.size):
            for c in range(self.size):
                name = f"node_{r * self.size + c}"
                xy = CENTER + SPACING * np.array([r - offset, c - offset])
                set_actor_pose(self.objects[name].entity, [xy[0], xy[1], 0.0])
                self.nodes.append(name)
        self.node_of = {cell: f"node_{cell[0] * self.size + cell[1]}" for cell in self.pattern}
        self.flashes = {
            n: Flash(
                self.objects[f"flash_{n.split('_')[1]}"].entity, self.objects[n].entity, FLASH_HOLD, z_offset=0.0006
            )
            for n in self.nodes
        }
        self.trail = Trail([self.objects[f"trail_{i}"].entity for i in range(N_TRAIL)], lifetime=40, every=2)
        self.moves = [MOVE_NAMES[(b[0] - a[0], b[1] - a[1])] for a, b in zip(self.pattern, self.pattern[1:])]
        self.touches: list[str] = []
        self._touching: set[str] = set()
        self.swing_qpos = None
        templates = [
            "watch the video carefully, then use the stick attached to the robot to retrace the same pattern",
            "watch the video carefully, then use the stick attached to the robot to retrace the same "
            "pattern shown in the video",
        ]
        self.instruction = templates[int(rng.integers(2))]
        self.params = dict(grid=self.size, pattern=[list(p) for p in self.pattern], moves=list(self.moves))

    # ---------------------------------------------------------------- demonstration
    def demonstration(self):
        start = self.position(self.node_of[self.pattern[0]])
        return [(lambda ex: self._tip_to(ex, start), False)] + [
            (Subgoal(f"move_{m.replace('-', '_')}", f"move {m}"), True) for m in self.moves
        ]

    def touchable(self):
        return self.nodes

    def _move_step(self, i: int) -> PlanStep:
        expected = self.node_of[self.pattern[i + 1]]
        previous = self.node_of[self.pattern[i]]
        name = f"move {self.moves[i]}"
        last = i == len(self.moves) - 1
        pattern = [self.node_of[c] for c in self.pattern]

        def reached():
            return bool(self.touches) and self.touches[-1] == expected

        def failure():
            if any(n not in (expected, previous) for n in self._touching):
                return True
            # the last move: the touched targets must end with the whole pattern, in order
            return last and reached() and self.touches[-len(pattern) :] != pattern

        return PlanStep(name, name, f"move_{self.moves[i].replace('-', '_')}", success=reached, failure=failure)

    def build_plan(self):
        return [self._move_step(i) for i in range(len(self.moves))]

    def oracle_state(self):
        return {
            "pattern": [list(p) for p in self.pattern],
            "moves": list(self.moves),
            "touches": list(self.touches),
            "route_index": self.stage,
        }

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        targets = view.of_kind("target")
        if not targets or view.tcp_floor_pixel is None:
            return Subgoal("wait", "remain static")
        pix = np.array([t.pixel for t in targets], dtype=float)
        here = pix[np.argmin(np.linalg.norm(pix - np.array(view.tcp_floor_pixel), axis=1))]
        spacing = np.sort(np.linalg.norm(pix - here, axis=1))[1] if len(pix) > 1 else 30.0
        options = []
        for (dx, dy), name in MOVE_NAMES.items():
            # forward (+x) is towards the front camera: image down; left (+y) is image right
            d = np.array([dx, dy], dtype=float)
            d /= np.linalg.norm(d)
            for p in pix:
                v = p - here
                dist = np.linalg.norm(v)
                if 0 < dist < 1.6 * spacing and (v @ d) / dist > 0.92:
                    options.append(name)
                    break
        if not options:
            return Subgoal("wait", "remain static")
        move = options[int(rng.integers(len(options)))]  # the route is history: guess a move
        return Subgoal(f"move_{move.replace('-', '_')}", f"move {move}")
