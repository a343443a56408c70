"""What the four container tasks share: identical containers over coloured cubes, lifted by colour.

:class:`ContainerTask` builds the containers and cubes, places them, binds a colour to each of the
first three containers, covers the cubes at step 32 (the reveal), runs the swaps a task asks for,
tracks the button presses, and judges the picks: the container hiding each instructed colour lifted
in turn, a wrong one lifted failing the episode.  Each task (``button_unmask.py``,
``button_unmask_swap.py``, ``video_unmask.py``, ``video_unmask_swap.py``) subclasses it once and
says only how its containers and buttons are laid out, what the instruction says and which presses
come before the picks.
"""

from __future__ import annotations

import numpy as np

from ..base import CurrentView, PlanStep, SimpleARMTask
from ..events import HideObjects, SwapObjects
from ..sampling import Footprint, sample_placements
from ..scene import (
    CONTAINER_INNER_HALF,
    CONTAINER_REST_Z,
    CONTAINER_WALL,
    HIDDEN_CUBE_HALF_SIZE,
    build_container,
    build_cube,
)
from ...memory.language import read_instruction
from ...subgoal import Subgoal

CUBE_COLORS = ("red", "green", "blue")
REVEAL_END = 32  # the containers come down over the cubes at this step
SWAP_START, SWAP_LENGTH = 64, 50
OUTER_HALF = CONTAINER_INNER_HALF + CONTAINER_WALL
SWAP_LANE = 0.07  # the two containers of a swap pass each other on lanes this far apart


class ContainerTask(SimpleARMTask):
    """The base of the container tasks (not registered itself)."""

    suite = "Permanence"
    #: difficulty -> containers, (min, max) swaps, (min, max) picks
    counts: dict = {}
    #: how many containers the scene builds (the most any difficulty places)
    built_containers = 4
    #: whether the robot waits for the swaps to end before it moves again
    swaps_block = False
    #: whether the reveal and the swaps play as a video while the robot holds still
    video = False

    # ---------------------------------------------------------------- scene
    def build_scene(self):
        for name in self.button_names_to_build():
            self.add_button(name)
        for i in range(self.built_containers):
            self.add_object(
                f"container_{i}",
                "container",
                build_container(self.scene, f"container_{i}"),
                half_size=CONTAINER_REST_Z,
                rest_z=CONTAINER_REST_Z,
            )
        for c in CUBE_COLORS:
            self.add_object(
                f"cube_{c}",
                "cube",
                build_cube(self.scene, f"cube_{c}", c, HIDDEN_CUBE_HALF_SIZE),
                color=c,
                half_size=HIDDEN_CUBE_HALF_SIZE,
            )

    def button_names_to_build(self) -> tuple[str, ...]:
        return ()

    # ---------------------------------------------------------------- episode
    def initialize_task(self, rng, difficulty):
        counts = self.counts[difficulty]
        n = counts["containers"]
        self.n_swaps = int(rng.integers(counts["swaps"][0], counts["swaps"][1] + 1))
        self.n_picks = int(rng.integers(counts["picks"][0], counts["picks"][1] + 1))
        self.place_buttons(rng)
        self.place_containers(rng, n)
        self._assign_cubes(rng)
        second = (
            f", finally pick up another container hiding the {self.pick_colors[1]} cube" if self.n_picks == 2 else ""
        )
        self.instruction = (
            f"{self.instruction_opening()}, then pick up the container hiding the {self.pick_colors[0]} cube{second}"
        )
        self.params = dict(
            n_containers=n, n_swaps=self.n_swaps, n_picks=self.n_picks, pick_colors=list(self.pick_colors)
        )

    def place_buttons(self, rng) -> None:
        """Put the buttons in place (drawn after the counts, before the containers)."""

    def place_containers(self, rng, n: int) -> None:
        raise NotImplementedError

    def instruction_opening(self) -> str:
        raise NotImplementedError

    def place_layout(self, rng, draw_layout) -> None:
        """Jitter each point of a drawn layout into a container footprint; redraw the layout until all fit."""
        layout = draw_layout()
        while True:
            try:
                feet = sample_placements(rng, [_jittered(p) for p in layout], min_gap=0.02)
                break
            except RuntimeError:
                layout = draw_layout()
        self.use_containers(feet)

    def use_containers(self, feet: list[Footprint]) -> None:
        """Place the first ``len(feet)`` containers; park the rest off the table."""
        self.containers = [f"container_{i}" for i in range(len(feet))]
        for name, fp in zip(self.containers, feet):
            self.place_on_table(name, fp.xy, fp.yaw)
        for i in range(len(feet), self.built_containers):
            self.park(self.objects[f"container_{i}"].entity)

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

    def _put_cubes_under_containers(self):
        for color, cont in self.binding.items():
            p = self.position(cont)
            self.place_on_table(f"cube_{color}", p[:2], 0.0)

    def build_events(self):
        events = [HideObjects(0, REVEAL_END, objects=[self.objects[c].entity for c in self.containers])]
        for j in range(self.n_swaps):
            start = SWAP_START + SWAP_LENGTH * j
            extra = {"blocking": True} if self.swaps_block else {}
            events.append(
                SwapObjects(
                    start, start + SWAP_LENGTH, choose_pair=self._swap_chooser(j), lane_offset=SWAP_LANE, **extra
                )
            )
        self._swap_starts = []
        return events

    def _swap_chooser(self, j):
        """The first two swaps start from different cube-hiding containers, a third from any other;
        each swaps with the container nearest to it when it starts."""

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

    def demonstration(self):
        if not self.video:
            return []  # the reveal happens in the robot's own time
        # the robot holds still while the video runs: reveal, drop, then the swaps
        hold = SWAP_START + SWAP_LENGTH * self.n_swaps + 1
        return [(lambda ex: ex.idle(hold), True)]

    # ---------------------------------------------------------------- judging
    def build_plan(self):
        return self.press_plan() + self._pick_plan()

    def press_plan(self) -> list[PlanStep]:
        """The presses that come before the picks."""
        return []

    def _lifted_containers(self):
        return [c for c in self.containers if self.container_lifted(c)]

    def _wrong_lift(self, allowed: str):
        return lambda: any(c != allowed for c in self._lifted_containers())

    def _pick_plan(self):
        """Lift the container of each instructed colour, putting the previous one down between."""
        plan = []
        for k, color in enumerate(self.pick_colors):
            cont = self.binding[color]
            if k > 0:
                prev = self.binding[self.pick_colors[k - 1]]
                plan.append(
                    PlanStep(
                        "put down the container",
                        "put down the container",
                        "put_down",
                        success=lambda prev=prev: self.container_put_down(prev),
                        failure=self._wrong_lift(prev),
                    )
                )
            plan.append(
                PlanStep(
                    f"pick up the container that hides the {color} cube",
                    f"pick up the container at <> that hides the {color} cube",
                    "pick",
                    success=lambda cont=cont: self.container_lifted(cont),
                    failure=self._wrong_lift(cont),
                    ground=(cont,),
                )
            )
        return plan

    def oracle_state(self):
        return {
            "bindings": dict(self.binding),
            "buttons_pressed": list(self.pressed),
            "container_positions": {c: self.position(c)[:2].round(4).tolist() for c in self.containers},
        }

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        return propose_pick_or_press(instruction, view, rng, [])


def _jittered(point):
    def propose(rng):
        xy = np.asarray(point) + rng.uniform(-0.0425, 0.0425, 2)
        return Footprint(xy, half=(OUTER_HALF, OUTER_HALF), yaw=float(rng.uniform(0, np.pi / 2)))

    return propose


def propose_pick_or_press(
    instruction: str, view: CurrentView, rng: np.random.Generator, presses: list[Subgoal]
) -> Subgoal:
    """The memoryless composer of the container tasks: put a held container down; otherwise one of the
    given presses or a guessed pick, drawn at random (whether a press is still due, which colour is due
    and which container hides it are all history)."""
    colors = list(read_instruction(instruction).colors)
    if view.holding == "container":
        return Subgoal("put_down", "put down the container")
    options = list(presses)
    containers = view.of_kind("container")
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
