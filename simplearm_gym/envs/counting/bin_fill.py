"""BinFill: put the instructed number of cubes of each colour into the bin, then press the button.

**Task Description:**
Cubes of up to three colours lie on the table next to a board with a square hole (the bin).  The
robot must put exactly the instructed number of cubes of each named colour into the bin and then
press the button.  A cube that drops through the hole leaves the table at once, so the current view
never shows how many have gone in; in about half of the seeds further cubes appear over time.

**Randomizations:**
- button near (-0.2, 0): x +- 0.05, y +- 0.2; board at x = 0.15 + U[-0.2, 0], y in [-0.2, 0.2], yaw
  in [-20, 20] deg
- cubes in x in [-0.28, 0.08], y in [-0.23, 0.23], random yaw, 2 cm apart, clear of the button and
  the board; per difficulty (colours present / cubes / colours asked / cubes asked): easy 1 / 4-6 /
  1 / 1-3, medium 2 / 8-10 / 1-2 / 2-4, hard 3 / 10-12 / 2-3 / 3-5; the total asked is spread at
  random over the colours asked (one may get 0 and is then not named), and each colour present has
  at least max(asked, 1) cubes
- dynamic seeds (a coin flip): the k-th cube (k >= 1) of each colour is off the table until step 50 k
- the oracle's colour order; one of two instruction templates

**Success Conditions:**
- the button is pressed once exactly the asked number of each colour is in the bin; a cube counts
  when it is dropped within 5 cm of the board centre (it falls through the hole) with the gripper
  open and at least 2 cm away
- fails when the button is pressed before the last cube is in, when the tally differs from the
  instruction once the last scheduled cube is in (checked at once, not at the press), or when a
  further cube goes in

**Memory:**
a progress counter per colour: how many cubes of each colour are already in the bin.

**RoboMME differences:**
- none in the judging (any cube satisfies a pick subgoal and the tally is
  checked once the button subgoal begins, as here);
- the oracle's "pick up the i-th {colour} cube" points at the i-th spawned cube of the colour, or,
  while the arm hides that one, at another of the colour in view (any of them will do).
"""

from __future__ import annotations

import numpy as np

from ..base import CurrentView, PlanStep, SimpleARMTask
from ..events import HideObjects, set_actor_pose
from ..language import number_word, ordinal
from ..sampling import Footprint, sample_placements
from ..scene import CUBE_HALF_SIZE, build_binfill_board, build_cube
from ...subgoal import Subgoal
from ...memory.language import read_instruction

COLORS = ("red", "blue", "green")  # the instruction's fixed order
POOL = 10  # cubes built per colour
COUNTS = {
    "easy": dict(present=1, cubes=(4, 6), asked=(1, 1), total=(1, 3)),
    "medium": dict(present=2, cubes=(8, 10), asked=(1, 2), total=(2, 4)),
    "hard": dict(present=3, cubes=(10, 12), asked=(2, 3), total=(3, 5)),
}
APPEAR_EVERY = 50
BOARD_HALF = 0.05
DEPOSIT_RADIUS = 0.05


class BinFillEnv(SimpleARMTask):
    task_name = "BinFill"
    suite = "Counting"
    memory = "progress counter per colour (cubes already in the bin)"
    max_decisions = 40

    def build_scene(self):
        self.add_button()
        self.add_object("board", "board", build_binfill_board(self.scene, "board"))
        for c in COLORS:
            for i in range(POOL):
                name = f"cube_{c}_{i}"
                self.add_object(name, "cube", build_cube(self.scene, name, c), color=c, half_size=CUBE_HALF_SIZE)

    def initialize_task(self, rng, difficulty):
        spec = COUNTS[difficulty]
        present = list(rng.permutation(COLORS))[: spec["present"]]
        n_asked = int(rng.integers(spec["asked"][0], spec["asked"][1] + 1))
        asked = present[:n_asked]
        total = int(rng.integers(spec["total"][0], spec["total"][1] + 1))
        split = rng.multinomial(total, [1 / n_asked] * n_asked)
        self.quota = {c: int(n) for c, n in zip(asked, split)}
        n_cubes = int(rng.integers(spec["cubes"][0], spec["cubes"][1] + 1))
        per_color = {c: max(self.quota.get(c, 0), 1) for c in present}
        for _ in range(max(0, n_cubes - sum(per_color.values()))):
            c = present[int(rng.integers(len(present)))]
            if per_color[c] < POOL:
                per_color[c] += 1
        button = self.place_button(rng)
        board_xy = np.array([0.15 + rng.uniform(-0.2, 0.0), rng.uniform(-0.2, 0.2)])
        board_yaw = float(np.deg2rad(rng.uniform(-20, 20)))
        set_actor_pose(
            self.objects["board"].entity,
            [board_xy[0], board_xy[1], 0.0],
            [np.cos(board_yaw / 2), 0, 0, np.sin(board_yaw / 2)],
        )
        placed = [button, Footprint(board_xy, half=(BOARD_HALF, BOARD_HALF), yaw=board_yaw)]
        order = [(c, i) for c in present for i in range(per_color[c])]
        order = [order[j] for j in rng.permutation(len(order))]  # spawned in shuffled order
        feet = sample_placements(rng, [self._cube_proposal] * len(order), placed=placed, min_gap=0.02)
        self.spawned = {c: [f"cube_{c}_{i}" for i in range(per_color[c])] for c in present}
        for (c, i), fp in zip(order, feet):
            self.place_on_table(f"cube_{c}_{i}", fp.xy, fp.yaw)
        self.cubes = [n for names in self.spawned.values() for n in names]
        self.dynamic = bool(rng.integers(2))
        self.tally = {c: 0 for c in COLORS}
        self.deposited: list[str] = []
        self.color_order = [c for c in rng.permutation(("blue", "red", "green")) if self.quota.get(c, 0) > 0]
        parts = [
            f"{number_word(self.quota[c])} {c} cube{'s' if self.quota[c] > 1 else ''}"
            for c in COLORS
            if self.quota.get(c, 0) > 0
        ]
        listed = parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]
        templates = [
            f"put {listed} into the bin, then press the button to stop",
            f"put {listed} into the bin and press the button to stop",
        ]
        self.instruction = templates[int(rng.integers(len(templates)))]
        self.params = dict(quota={c: n for c, n in self.quota.items() if n}, cubes=per_color, dynamic=self.dynamic)

    @staticmethod
    def _cube_proposal(rng):
        xy = np.array([-0.1, 0.0]) + rng.uniform([-0.18, -0.23], [0.18, 0.23])
        return Footprint(xy, half=(CUBE_HALF_SIZE, CUBE_HALF_SIZE), yaw=float(rng.uniform(0, np.pi / 2)))

    def build_events(self):
        if not self.dynamic:
            return []
        longest = max(len(v) for v in self.spawned.values())
        return [
            HideObjects(
                0,
                APPEAR_EVERY * k,
                objects=[self.objects[names[k]].entity for names in self.spawned.values() if len(names) > k],
            )
            for k in range(1, longest)
        ]

    # ---------------------------------------------------------------- per step
    def on_tick(self, t):
        if not hasattr(self, "tally") or not self.has_gripper:
            return
        q = self.qpos()
        if min(q[7], q[8]) <= 0.02:  # the gripper must be open
            return
        tcp = self.tcp_pose()[:3]
        board = self.position("board")[:2]
        for name in self.cubes:
            obj = self.objects[name]
            if name in self.deposited or self.is_parked(obj.entity):
                continue
            p = self.position(name)
            if (
                np.linalg.norm(p[:2] - board) <= DEPOSIT_RADIUS
                and self.dropped(name)
                and np.linalg.norm(tcp - p) >= 0.02
            ):
                self.tally[obj.color] += 1
                self.deposited.append(name)
                self.park(obj.entity)  # through the hole and off the table

    def _on_table(self, name: str) -> bool:
        return name not in self.deposited and not self.is_parked(self.objects[name].entity)

    def _next_cube(self, color: str):
        """The first spawned cube of the colour still on the table, preferring one in view (the arm
        can hide one, and any cube of the colour will do)."""

        def ground(frame):
            left = [n for n in self.spawned[color] if self._on_table(n)]
            seen = [n for n in left if frame is not None and self.centroid(n, frame["_segmentation"]) is not None]
            return tuple((seen or left)[:1])

        return ground

    def build_plan(self):
        pressed = lambda: self.button_pressed("button")  # noqa: E731
        plan, done = [], 0
        for color in self.color_order:
            for i in range(self.quota[color]):
                plan.append(
                    PlanStep(
                        f"pick up the {ordinal(i + 1)} {color} cube",
                        f"pick up the {ordinal(i + 1)} {color} cube at <>",
                        "pick",
                        success=lambda: any(self.picked(n) for n in self.cubes),
                        failure=pressed,
                        ground=self._next_cube(color),
                        ground_sees_frame=True,
                    )
                )
                done += 1
                plan.append(
                    PlanStep(
                        "put it into the bin",
                        "put it into the bin at <>",
                        "place",
                        success=lambda done=done: len(self.deposited) >= done,
                        failure=pressed,
                        ground=("board",),
                    )
                )
        total = done
        plan.append(
            PlanStep(
                "press the button",
                "press the button at <>",
                "press",
                success=pressed,
                failure=lambda: (
                    len(self.deposited) > total or any(self.tally[c] != self.quota.get(c, 0) for c in COLORS)
                ),
                ground=("button",),
            )
        )
        return plan

    def oracle_state(self):
        return {
            "tally": dict(self.tally),
            "quota": dict(self.quota),
            "on_table": {c: sum(self._on_table(n) for n in names) for c, names in self.spawned.items()},
        }

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        asked = read_instruction(instruction).color_counts
        boards, buttons = view.of_kind("board"), view.of_kind("button")
        if view.holding == "cube":
            if boards:
                return Subgoal("place", "put it into the bin at <>", (boards[0].pixel,))
            return Subgoal("wait", "remain static")
        options = []
        for color, n in asked.items():
            cubes = view.of_kind("cube", color)
            if cubes:  # which one of its colour this is, and whether any is still owed: history
                k = ordinal(int(rng.integers(1, n + 1)))
                options.append(
                    Subgoal(
                        "pick", f"pick up the {k} {color} cube at <>", (cubes[int(rng.integers(len(cubes)))].pixel,)
                    )
                )
        if buttons:
            options.append(Subgoal("press", "press the button at <>", (buttons[0].pixel,)))
        if not options:
            return Subgoal("wait", "remain static")
        return options[int(rng.integers(len(options)))]
