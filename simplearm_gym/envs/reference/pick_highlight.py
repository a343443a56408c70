"""PickHighlight: pick up every cube that was highlighted for a while, and only those.

**Task Description:**
Cubes of random colours lie on the table next to a button.  The robot must first press the button,
then pick up every cube that had a white disc under it; the discs show only from step 10 to step 100
of the robot's own interaction, and colours repeat, so after step 100 a highlighted cube looks just
like a same-coloured distractor.  Between picks the cube is put back on the table.  With the second
instruction template the robot must finally press the button again.

**Randomizations:**
- button at (-0.2 +- 0.05, 0 +- 0.2)
- cubes: 3 (easy), 4 (medium) or 6 (hard), each colour drawn independently from red, blue, green, in
  x in [-0.28, 0.08], y in [-0.18, 0.18], random yaw, at least 4 cm apart
- highlighted cubes: 1 (easy), 2 (medium) or 3 (hard), chosen at random; one of two templates

**Success Conditions:**
- the button pressed, then every highlighted cube picked (lifted above 5 cm) at least once, in any
  order; with "press the button again", a final press after that
- fails when a cube is picked before the first press, or when a cube that was not highlighted is
  picked

**Memory:**
entity-mark relations: which cubes carried a transient highlight, kept after it disappears and
carried along when a cube is picked and put back; a progress counter of highlighted cubes picked.

**RoboMME defects fixed:**
- the button subgoal's failure check was evaluated once, when the list was built, so picking a cube
  before pressing was never penalised; here it fails;
- success was tested outside the subgoal chain, so neither press was required; here the first press
  is required, and the final press when the instruction asks for it;
- the template's typo "highlighteted" is kept, since it is the benchmark's instruction text.
"""

from __future__ import annotations

import numpy as np

from ..base import CurrentView, PlanStep, SimpleARMTask
from ..events import HighlightObject
from ..language import ordinal
from ..sampling import Footprint, sample_placements
from ..scene import CUBE_HALF_SIZE, build_cube, build_disc
from ...subgoal import Subgoal
from ...memory.language import read_instruction

COLORS = ("red", "blue", "green")
N_CUBES = {"easy": 3, "medium": 4, "hard": 6}
N_TARGETS = {"easy": 1, "medium": 2, "hard": 3}
MAX_CUBES = 6
HIGHLIGHT_START, HIGHLIGHT_END = 10, 100
HIGHLIGHT_RADIUS = 0.05
ON_DISC_PX = 14  # a cube whose pixel lies this close to a disc's stands on it
TEMPLATES = (
    "first press the button, then pick up all cubes that have been highlighteted with white areas on the table",
    "first press the button, then pick up all highlighted cubes, finally press the button again to stop",
)


class PickHighlightEnv(SimpleARMTask):
    task_name = "PickHighlight"
    suite = "Reference"
    memory = "entity-mark relations (which cubes were highlighted) and a progress counter"
    max_decisions = 20

    def build_scene(self):
        self.add_button()
        for c in COLORS:  # colours repeat: a pool per colour, the unused ones parked
            for i in range(MAX_CUBES):
                name = f"cube_{c}_{i}"
                self.add_object(name, "cube", build_cube(self.scene, name, c), color=c, half_size=CUBE_HALF_SIZE)
        for k in range(max(N_TARGETS.values())):
            self.add_object(
                f"highlight_{k}", "target", build_disc(self.scene, f"highlight_{k}", HIGHLIGHT_RADIUS), color="white"
            )

    def initialize_task(self, rng, difficulty):
        n = N_CUBES[difficulty]
        colors = [COLORS[int(rng.integers(3))] for _ in range(n)]
        used = {c: 0 for c in COLORS}
        self.cubes = []
        for c in colors:
            self.cubes.append(f"cube_{c}_{used[c]}")
            used[c] += 1
        placed = [self.place_button(rng)]
        feet = sample_placements(rng, [self._cube_proposal] * n, placed=placed, min_gap=0.04)
        for name, fp in zip(self.cubes, feet):
            self.place_on_table(name, fp.xy, fp.yaw)
        picks = rng.permutation(n)[: N_TARGETS[difficulty]]
        self.targets = [self.cubes[i] for i in sorted(picks)]
        self.press_again = bool(rng.integers(2))
        self.instruction = TEMPLATES[int(self.press_again)]
        self.picked_ever: list[str] = []
        self._was_picked = {c: False for c in self.cubes}
        self.params = dict(
            n_cubes=n, targets=[self.objects[t].color for t in self.targets], press_again=self.press_again
        )

    @staticmethod
    def _cube_proposal(rng):
        xy = np.array([-0.1, 0.0]) + rng.uniform([-0.18, -0.18], [0.18, 0.18])
        return Footprint(xy, half=(CUBE_HALF_SIZE, CUBE_HALF_SIZE), yaw=float(rng.uniform(0, np.pi / 2)))

    def build_events(self):
        return [
            HighlightObject(
                HIGHLIGHT_START,
                HIGHLIGHT_END,
                marker=self.objects[f"highlight_{k}"].entity,
                target=self.objects[t].entity,
            )
            for k, t in enumerate(self.targets)
        ]

    def on_tick(self, t):
        if not hasattr(self, "_was_picked"):
            return
        for c in self.cubes:  # picks counted on rising edges, whenever they happen
            now = self.picked(c)
            if now and not self._was_picked[c] and c not in self.picked_ever:
                self.picked_ever.append(c)
            self._was_picked[c] = now

    # ---------------------------------------------------------------- judging
    def _targets_picked(self) -> int:
        return sum(t in self.picked_ever for t in self.targets)

    def _wrong_pick(self) -> bool:
        return any(c not in self.targets for c in self.picked_ever)

    def _next_target(self):
        return tuple([t for t in self.targets if t not in self.picked_ever][:1])

    def build_plan(self):
        pressed = lambda: self.button_pressed("button")  # noqa: E731
        plan = [
            PlanStep(
                "press the button",
                "press the button at <>",
                "press",
                success=pressed,
                failure=lambda: bool(self.picked_ever),
                ground=("button",),
            )
        ]
        n = len(self.targets)
        for i in range(1, n + 1):
            word = "" if n == 1 else f"{ordinal(i)} "
            color = self._target_color(i - 1)
            plan.append(
                PlanStep(
                    f"pick up the {word}highlighted cube, which is {color}",
                    f"pick up the {word}highlighted cube at <>, which is {color}",
                    "pick",
                    success=lambda i=i: self._targets_picked() >= i,
                    failure=self._wrong_pick,
                    ground=self._next_target,
                )
            )
            if i < n or self.press_again:
                plan.append(
                    PlanStep(
                        "place the cube onto the table",
                        "place the cube onto the table",
                        "put_down",
                        success=lambda: self.held_object() is None and all(self.dropped(c) for c in self.cubes),
                        failure=self._wrong_pick,
                    )
                )
        if self.press_again:
            plan.append(
                PlanStep(
                    "press the button again to stop",
                    "press the button at <> again to stop",
                    "press",
                    success=pressed,
                    failure=self._wrong_pick,
                    ground=("button",),
                )
            )
        return plan

    def _target_color(self, k: int) -> str:
        """The colour named by the k-th pick: that of the k-th target the oracle will take."""
        return self.objects[self.targets[k]].color

    def oracle_state(self):
        return {
            "highlighted": {t: self.position(t)[:2].round(4).tolist() for t in self.targets},
            "highlighted_picked": [t for t in self.targets if t in self.picked_ever],
            "picked": list(self.picked_ever),
            "cube_colors": {c: self.objects[c].color for c in self.cubes},
        }

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        if view.holding == "cube":
            return Subgoal("put_down", "place the cube onto the table")
        cubes, buttons, discs = view.of_kind("cube"), view.of_kind("button"), view.of_kind("target")
        marked = [c for c in cubes if any(np.hypot(*np.subtract(c.pixel, d.pixel)) < ON_DISC_PX for d in discs)]
        options = []
        if buttons:  # whether the button was pressed already, and whether all are done: history
            options.append(Subgoal("press", "press the button at <>", (buttons[0].pixel,)))
        pool = marked or cubes  # a highlight in view shows a target; which were picked is history
        if pool:
            cube = pool[int(rng.integers(len(pool)))]
            many = read_instruction(instruction).has_lemma("all", "every", "each")
            word = f"{ordinal(int(rng.integers(1, 4)))} " if many and rng.random() < 0.5 else ""
            options.append(
                Subgoal("pick", f"pick up the {word}highlighted cube at <>, which is {cube.color}", (cube.pixel,))
            )
        if not options:
            return Subgoal("wait", "remain static")
        return options[int(rng.integers(len(options)))]
