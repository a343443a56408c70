"""ButtonUnmaskSwap: remember which container hides which cube through swaps you do not watch.

**Task Description:**
The robot must first press both buttons, then lift the container that hides the cube of the
instructed colour (hard: put it down and lift the one hiding a second colour).  During the robot's
first 32 steps the containers are off the table and the three cubes are visible; at step 32 the
identical containers come down over them, and from step 64 pairs of containers swap places (50 steps
each) while the robot is busy with the buttons.

**Randomizations:**
- button positions: (-0.2, -0.1) and (-0.2, 0.1), each +-2.5 cm
- layout: 4 containers at (0, -0.1 + o1), (0, 0.1 + o1), (0.1, 0.1 + o2), (0.1, -0.1 + o2), o1, o2 in
  [0, 0.1]; or 3 containers in a triangle or a line; each +-4.25 cm, 2 cm gap,
  random yaw in [0, 90 deg)
- which colours (red, green, blue) go under containers 0-2; container 3 is always empty
- swaps: the first two start from different containers among 0-2, the third from one of the others;
  each swaps with the container nearest to it when it starts
- counts per difficulty: easy 3 containers, 1-2 swaps, 1-2 picks; medium 4, 1-2, 1; hard 4, 2-3, 2

**Success Conditions:**
- both buttons pressed (either order), then the container hiding the first colour lifted above
  15 cm; with two picks, that container put down and then the one hiding the second colour lifted
- fails as soon as a wrong container is lifted above 15 cm during a pick or put-down subgoal

**Memory:**
entity-container binding formed live in the first 32 steps and carried through 1-3 swaps, plus
progress (how many buttons are pressed already).
"""
from __future__ import annotations

import numpy as np

from ..base import CurrentView, PlanStep, SimpleARMTask
from ..events import HideObjects, SwapObjects, set_actor_pose
from ..sampling import Footprint, sample_placements
from ..scene import (CONTAINER_INNER_HALF, CONTAINER_REST_Z, CONTAINER_WALL, HIDDEN_CUBE_HALF_SIZE,
                     build_container, build_cube)
from ...subgoal import Subgoal
from ...memory.language import read_instruction

CUBE_COLORS = ("red", "green", "blue")
COUNTS = {"easy": dict(containers=3, swaps=(1, 2), picks=(1, 2)),
          "medium": dict(containers=4, swaps=(1, 2), picks=(1, 1)),
          "hard": dict(containers=4, swaps=(2, 3), picks=(2, 2))}
REVEAL_END = 32
SWAP_START, SWAP_LENGTH = 64, 50
OUTER_HALF = CONTAINER_INNER_HALF + CONTAINER_WALL


class ButtonUnmaskSwapEnv(SimpleARMTask):
    task_name = "ButtonUnmaskSwap"
    suite = "Permanence"
    memory = "entity-container binding through swaps, plus progress"
    max_decisions = 16

    # ---------------------------------------------------------------- scene
    def build_scene(self):
        for side in ("left", "right"):
            self.add_button(f"button_{side}")
        self._build_containers_and_cubes(4)

    def _build_containers_and_cubes(self, n_containers: int):
        for i in range(n_containers):
            self.add_object(f"container_{i}", "container", build_container(self.scene, f"container_{i}"),
                            half_size=CONTAINER_REST_Z, rest_z=CONTAINER_REST_Z)
        for c in CUBE_COLORS:
            self.add_object(f"cube_{c}", "cube", build_cube(self.scene, f"cube_{c}", c, HIDDEN_CUBE_HALF_SIZE),
                            color=c, half_size=HIDDEN_CUBE_HALF_SIZE)

    # ---------------------------------------------------------------- episode
    def initialize_task(self, rng, difficulty):
        counts = COUNTS[difficulty]
        n = counts["containers"]
        self.n_swaps = int(rng.integers(counts["swaps"][0], counts["swaps"][1] + 1))
        self.n_picks = int(rng.integers(counts["picks"][0], counts["picks"][1] + 1))
        for side, y in (("left", -0.1), ("right", 0.1)):
            xy = np.array([-0.2, y]) + rng.uniform(-0.025, 0.025, 2)
            set_actor_pose(self.objects[f"button_{side}"].entity, [xy[0], xy[1], 0.0])
        self._place_containers(rng, lambda: self._layout(rng, n))
        self._assign_cubes(rng)
        second = (f", finally pick up another container hiding the {self.pick_colors[1]} cube"
                  if self.n_picks == 2 else "")
        self.instruction = (f"first press both buttons on the table, then pick up the container hiding the "
                            f"{self.pick_colors[0]} cube{second}")
        self.params = dict(n_containers=n, n_swaps=self.n_swaps, n_picks=self.n_picks,
                           pick_colors=list(self.pick_colors))

    def _place_containers(self, rng, draw_layout):
        """Jitter each layout point into a container footprint; redraw the layout until all fit."""
        layout = draw_layout()
        while True:
            try:
                feet = sample_placements(rng, [self._jitter(p) for p in layout], min_gap=0.02)
                break
            except RuntimeError:
                layout = draw_layout()
        self.containers = [f"container_{i}" for i in range(len(feet))]
        for name, fp in zip(self.containers, feet):
            self.place_on_table(name, fp.xy, fp.yaw)

    def _assign_cubes(self, rng):
        """Shuffle the colours under containers 0-2; the instruction asks for the first one or two."""
        colors = list(rng.permutation(CUBE_COLORS))
        self.binding = {c: f"container_{i}" for i, c in enumerate(colors)}  # colour -> container
        self.pick_colors = colors[:2][: self.n_picks]
        self._put_cubes_under_containers()
        self.pressed: list[str] = []
        self._was_pressed = {b: False for b in self.button_names()}
        self.lifted: str | None = None

    def button_names(self) -> list[str]:
        return [n for n in ("button_left", "button_right", "button") if n in self.objects]

    def _layout(self, rng, n):
        if n == 4:
            o1, o2 = rng.uniform(0, 0.1, 2)
            return [(0, -0.1 + o1), (0, 0.1 + o1), (0.1, 0.1 + o2), (0.1, -0.1 + o2)]
        a, b, c = rng.uniform(0, 0.1, 3)
        if rng.random() < 0.5:
            return [(-0.05 + a, -0.15), (-0.05 + b, 0.15), (0.05 + c, 0.0)]
        return [(-0.05 + a, -0.15), (-0.05 + b, 0.15), (-0.05 + c, 0.0)]

    @staticmethod
    def _jitter(point):
        def propose(rng):
            xy = np.asarray(point) + rng.uniform(-0.0425, 0.0425, 2)
            return Footprint(xy, half=(OUTER_HALF, OUTER_HALF), yaw=float(rng.uniform(0, np.pi / 2)))
        return propose

    def _put_cubes_under_containers(self):
        for color, cont in self.binding.items():
            p = self.position(cont)
            self.place_on_table(f"cube_{color}", p[:2], 0.0)

    def build_events(self):
        events = [HideObjects(0, REVEAL_END, objects=[self.objects[c].entity for c in self.containers])]
        for j in range(self.n_swaps):
            start = SWAP_START + SWAP_LENGTH * j
            events.append(SwapObjects(start, start + SWAP_LENGTH, blocking=True,
                                      choose_pair=self._swap_chooser(j), lane_offset=0.07))
        self._swap_starts = []
        return events

    def _swap_chooser(self, j):
        def choose(task):
            hiding = [self.binding[c] for c in sorted(self.binding)]
            used = list(self._swap_starts)
            if j < 2:
                pool = [c for c in hiding if c not in used]
            else:
                pool = [c for c in self.containers if c not in used]
            first = pool[int(self.rng.integers(len(pool)))]
            self._swap_starts.append(first)
            p = self.position(first)[:2]
            others = [c for c in self.containers if c != first]
            partner = min(others, key=lambda c: np.linalg.norm(self.position(c)[:2] - p))
            return self.objects[first].entity, self.objects[partner].entity
        return choose

    def on_tick(self, t):
        swapping = any(isinstance(e, SwapObjects) and e.active(t) for e in self.events)
        if swapping:
            for c in CUBE_COLORS:
                self.park(self.objects[f"cube_{c}"].entity)
        elif any(isinstance(e, SwapObjects) and t == e.end for e in self.events):
            self._put_cubes_under_containers()
        for b in self.button_names():
            now = self.button_pressed(b)
            if now and not self._was_pressed[b] and b not in self.pressed:
                self.pressed.append(b)
            self._was_pressed[b] = now

    # ---------------------------------------------------------------- judging
    def _lifted_containers(self):
        return [c for c in self.containers if self.container_lifted(c)]

    def _wrong_lift(self, allowed: str):
        return lambda: any(c != allowed for c in self._lifted_containers())

    def _next_button(self):
        remaining = [b for b in ("button_right", "button_left") if b not in self.pressed]
        return (remaining[0],) if remaining else ("button_left",)

    def build_plan(self):
        return [
            PlanStep("press the first button", "press the first button at <>", "press",
                     success=lambda: len(self.pressed) >= 1, ground=self._next_button),
            PlanStep("press the second button", "press the second button at <>", "press",
                     success=lambda: len(self.pressed) >= 2, ground=self._next_button),
        ] + self._pick_plan()

    def _pick_plan(self):
        """Lift the container of each instructed colour, putting the previous one down between."""
        plan = []
        for k, color in enumerate(self.pick_colors):
            cont = self.binding[color]
            if k > 0:
                prev = self.binding[self.pick_colors[k - 1]]
                plan.append(PlanStep("put down the container", "put down the container", "put_down",
                                     success=lambda prev=prev: self.container_put_down(prev),
                                     failure=self._wrong_lift(prev)))
            plan.append(PlanStep(f"pick up the container that hides the {color} cube",
                                 f"pick up the container at <> that hides the {color} cube", "pick",
                                 success=lambda cont=cont: self.container_lifted(cont),
                                 failure=self._wrong_lift(cont), ground=(cont,)))
        return plan

    def oracle_state(self):
        return {"bindings": dict(self.binding), "buttons_pressed": list(self.pressed),
                "container_positions": {c: self.position(c)[:2].round(4).tolist() for c in self.containers}}

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        colors = list(read_instruction(instruction).colors)
        if view.holding == "container":
            return Subgoal("put_down", "put down the container")
        buttons = sorted(view.of_kind("button"), key=lambda o: o.pixel[1])  # image left to right
        containers = view.of_kind("container")
        options = []
        if len(buttons) == 2:
            # the oracle's "first" button is at +y, i.e. image right
            options += [Subgoal("press", "press the first button at <>", (buttons[1].pixel,)),
                        Subgoal("press", "press the second button at <>", (buttons[0].pixel,))]
        if containers and colors:
            options.append(guess_container_pick(colors, containers, rng))
        if not options:
            return Subgoal("wait", "remain static")
        return options[int(rng.integers(len(options)))]


def guess_container_pick(colors, containers, rng: np.random.Generator) -> Subgoal:
    """A memoryless pick: which colour is due and which container hides it are history, so both are
    drawn among the instructed colours and the visible containers."""
    color = colors[int(rng.integers(len(colors)))]
    pick = containers[int(rng.integers(len(containers)))]
    return Subgoal("pick", f"pick up the container at <> that hides the {color} cube", (pick.pixel,))
