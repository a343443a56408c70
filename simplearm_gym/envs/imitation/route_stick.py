"""RouteStick: walk the stick tip along the demonstrated route, circling each obstacle the same way.

**Task Description:**
Five grey targets and four coloured slabs alternate along a line on the table.  The demonstration
moves the stick tip from a start target to a neighbouring one, and on, for L legs; each leg goes
around the slab in between, clockwise or counterclockwise, along a quadratic Bezier curve whose
control point lies 20 cm to one side of the chord.  Touched targets flash red for 40 steps and the
tip leaves a faint trail.  The agent starts with the tip above the start target and must walk the
same legs in order, each to the same neighbour and around the slab the same way.

**Randomizations:**
- the line: nine slots 7 cm apart at R(theta) (-0.1, 0.07 (i - 4)), theta ~ U[-30, 30] degrees about
  the world origin; targets (radius 2 cm) on the even slots, slabs (10 cm tall, 3 cm thick along
  the line, 6 cm across) on the odd slots
- each slab's colour: a random hue away from pure red, green, blue, the flash red and the targets'
  purple (perception must not take a slab for a cube or a flash), random saturation and value
- the route: a random walk of L moves between neighbouring targets from a random start; easy
  L = 2-3 and medium L = 4-5 without immediate backtracking (unless forced at a line end), hard
  L = 4-7 with backtracking allowed; each leg clockwise or counterclockwise 50/50
- one of two instruction templates

**Success Conditions:**
- a leg is done when the tip comes within 3 cm of the next target below z = 0.15; at that moment
  the mean signed cross product of the tip's xy trace since the previous leg, taken against the
  chord, decides the way round: positive (the path bulged to the left of the chord, the slab on
  its right) is clockwise, negative counterclockwise, and near zero (the tip went through the slab,
  not around it) is neither; a way round other than the demonstrated one fails the episode
- touching any target other than the next or the one the leg started from (1 cm, z < 0.1) fails
- success when all L legs are done

**Memory:**
an ordered procedure: the legs of the demonstrated route (which neighbour, which way round) and the
progress through them.  At any target both neighbours and both ways round are possible, and in
hard a revisited target can be left differently on different visits.

**RoboMME differences:**
- RoboMME falls back to easy whenever no difficulty is passed; ours takes the
  episode's difficulty from the split (or ``seed % 3``) like every other task.
- The odd slots' targets that RoboMME hides under the table are not built: nothing can touch them
  without going through a slab.
- Targets lie on the table (disc top at 5 mm) rather than at z = 0.01, so that a lit target reads
  as flat for perception.
- The demonstration's legs are 9 straight segments through the Bezier curve (45 control steps),
  then a 5-step dwell; the unrecorded return home is 30 steps (not 200) and 30 back to the start
  pose: the flashes and the trail fade within 40 steps, and the clock budget is kept for the
  motion-planning executor.
"""

from __future__ import annotations

import colorsys

import numpy as np
import sapien

from ..base import CurrentView, PlanStep
from ..events import Flash, Trail, set_actor_pose
from ..scene import build_sphere_marker, build_stick_obstacle, build_target
from ...subgoal import DEFAULT_PHRASES, Subgoal
from .stick import StickTask

N_SLOTS = 9
N_TARGETS = 5
SLOT_SPACING = 0.07
LINE_POINT = np.array([-0.1, 0.0])  # slot i sits at R(theta) (LINE_POINT + (0, spacing (i - 4)))
MAX_TILT = np.deg2rad(30)
TARGET_RADIUS = 0.02
MOVES = {"easy": (2, 3), "medium": (4, 5), "hard": (4, 7)}
BACKTRACKING = {"easy": False, "medium": False, "hard": True}
FLASH_HOLD = 40
ARRIVE_RADIUS, ARRIVE_Z = 0.03, 0.15
#: mean signed area (m^2) below which a trace went through the slab: around it, the mean is ~0.009
MIN_TURN = 1e-3
N_TRAIL = 24
ROTATIONS = ("clockwise", "counterclockwise")
#: Hue bands (degrees) the slabs may take: at least 15 degrees clear of perception's red (and flash
#: red), green and blue hue windows and of the targets' purple; with a saturation below the cube
#: predicate's floor (0.75) a slab is never taken for a cube
SLAB_HUES = ((25, 85), (155, 205), (305, 335))
SLAB_SATURATION = (0.45, 0.7)


def sample_route(rng: np.random.Generator, n_targets: int, lo: int, hi: int, backtracking: bool) -> list[int]:
    """A random walk over neighbouring targets: target indices, start first, ``lo``-``hi`` moves."""
    moves = int(rng.integers(lo, hi + 1))
    route = [int(rng.integers(n_targets))]
    for _ in range(moves):
        here = route[-1]
        options = [k for k in (here - 1, here + 1) if 0 <= k < n_targets]
        if not backtracking and len(route) >= 2 and len(options) > 1:
            options = [k for k in options if k != route[-2]]  # no going back unless at a line end
        route.append(options[int(rng.integers(len(options)))])
    return route


def slab_color(rng: np.random.Generator) -> tuple[float, float, float]:
    widths = np.array([b - a for a, b in SLAB_HUES], dtype=float)
    band = SLAB_HUES[int(rng.choice(len(SLAB_HUES), p=widths / widths.sum()))]
    hue = rng.uniform(*band) / 360.0
    return colorsys.hsv_to_rgb(hue, rng.uniform(*SLAB_SATURATION), rng.uniform(0.6, 0.9))


def signed_turn(trace: np.ndarray, start: np.ndarray, end: np.ndarray) -> float:
    """Mean cross product of the trace's points against the chord start -> end (m^2): positive
    when the trace lies to the left of the chord."""
    if not len(trace):
        return 0.0
    chord = end - start
    rel = trace - start
    return float(np.mean(chord[0] * rel[:, 1] - chord[1] * rel[:, 0]))


class RouteStickEnv(StickTask):
    task_name = "RouteStick"
    memory = "ordered route (demonstrated legs and their way round the slabs) with a progress index"
    max_decisions = 14
    # the clock counts the demonstration too: with motion planning a leg takes ~120 steps, so seven
    # demonstrated and seven walked legs need ~1700 (RoboMME's 1300 counts steps after the video only)
    max_steps = 2600

    def build_scene(self):
        for k in range(N_TARGETS):
            self.add_object(
                f"target_{k}", "target", build_target(self.scene, f"target_{k}", TARGET_RADIUS, 0.005, "grey")
            )
            self.add_object(
                f"flash_{k}", "marker", build_target(self.scene, f"flash_{k}", TARGET_RADIUS, 0.005, "flash_red")
            )
        for k in range(N_TARGETS - 1):
            self.add_object(f"slab_{k}", "obstacle", build_stick_obstacle(self.scene, f"slab_{k}", "grey"))
        for i in range(N_TRAIL):
            self.add_object(f"trail_{i}", "marker", build_sphere_marker(self.scene, f"trail_{i}"))

    def initialize_task(self, rng, difficulty):
        theta = float(rng.uniform(-MAX_TILT, MAX_TILT))
        rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
        slots = [rot @ (LINE_POINT + np.array([0.0, SLOT_SPACING * (i - 4)])) for i in range(N_SLOTS)]
        self.targets = [f"target_{k}" for k in range(N_TARGETS)]
        for k, name in enumerate(self.targets):
            set_actor_pose(self.objects[name].entity, [*slots[2 * k], 0.0])
        colors = []
        yaw = theta + np.pi / 2  # the slab's thin side (its local x) along the line
        for k in range(N_TARGETS - 1):
            slab = self.objects[f"slab_{k}"].entity
            set_actor_pose(slab, [*slots[2 * k + 1], 0.0], [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)])
            colors.append(slab_color(rng))
            self._paint(slab, colors[-1])
        lo, hi = MOVES[difficulty]
        self.route = sample_route(rng, N_TARGETS, lo, hi, BACKTRACKING[difficulty])
        self.rotations = [ROTATIONS[int(rng.integers(2))] for _ in self.route[1:]]
        self.legs = []
        for (a, b), rotation in zip(zip(self.route, self.route[1:]), self.rotations):
            side = "left" if slots[2 * b][1] > slots[2 * a][1] else "right"  # left = larger world y
            self.legs.append(f"route_{side}_{rotation}")
        self.flashes = {
            n: Flash(
                self.objects[f"flash_{n.split('_')[1]}"].entity, self.objects[n].entity, FLASH_HOLD, z_offset=0.0006
            )
            for n in self.targets
        }
        self.trail = Trail([self.objects[f"trail_{i}"].entity for i in range(N_TRAIL)], lifetime=40, every=2)
        self.touches: list[str] = []
        self._touching: set[str] = set()
        self.trace: list[np.ndarray] = []
        self._trace_stage = 0
        self.turns: list[float] = []
        self.swing_qpos = None
        templates = [
            "watch the video carefully, then use the stick attached to the robot to navigate around the "
            "sticks on the table, following the same path",
            "watch the video carefully, then use the stick attached to the robot to navigate around the "
            "sticks on the table, following the same path shown in the video",
        ]
        self.instruction = templates[int(rng.integers(2))]
        self.params = dict(
            theta_deg=round(float(np.rad2deg(theta)), 2),
            route=list(self.route),
            legs=list(self.legs),
            slab_colors=np.round(colors, 3).tolist(),
        )

    @staticmethod
    def _paint(actor, rgb) -> None:
        for obj in actor._objs:
            body = obj.find_component_by_type(sapien.render.RenderBodyComponent)
            for shape in body.render_shapes:
                shape.material.set_base_color([*map(float, rgb), 1.0])

    # ---------------------------------------------------------------- demonstration
    def demonstration(self):
        start = self.position(self.targets[self.route[0]])
        return [(lambda ex: self._tip_to(ex, start), False)] + [
            (Subgoal(leg, DEFAULT_PHRASES[leg]), True) for leg in self.legs
        ]

    def touchable(self):
        return self.targets

    def after_demonstration(self):
        super().after_demonstration()
        self.trace, self._trace_stage, self.turns = [], 0, []

    # ---------------------------------------------------------------- per step
    def on_tick(self, t):
        if not hasattr(self, "flashes"):
            return
        super().on_tick(t)
        tip = self.tcp_pose()[:3]
        if self.judging:
            if self.stage != self._trace_stage:  # a leg was done on the last step: the next one starts here
                self.trace, self._trace_stage = [], self.stage
            self.trace.append(tip[:2].copy())

    def _leg_step(self, i: int) -> PlanStep:
        start, end = self.targets[self.route[i]], self.targets[self.route[i + 1]]
        clockwise = self.rotations[i] == "clockwise"
        name = DEFAULT_PHRASES[self.legs[i]]

        def arrived():
            tip = self.tcp_pose()[:3]
            return tip[2] < ARRIVE_Z and np.linalg.norm(tip[:2] - self.position(end)[:2]) < ARRIVE_RADIUS

        def turn():
            return signed_turn(np.array(self.trace).reshape(-1, 2), self.position(start)[:2], self.position(end)[:2])

        def way_round_right():
            value = turn()
            return value > MIN_TURN if clockwise else value < -MIN_TURN

        def done():
            if arrived() and way_round_right():
                self.turns.append(turn())
                return True
            return False

        def failure():
            if any(n not in (start, end) for n in self._touching):
                return True
            return arrived() and not way_round_right()

        return PlanStep(name, name, self.legs[i], success=done, failure=failure)

    def build_plan(self):
        return [self._leg_step(i) for i in range(len(self.legs))]

    def oracle_state(self):
        return {
            "route": list(self.route),
            "legs": list(self.legs),
            "touches": list(self.touches),
            "route_index": self.stage,
            "turns": [round(t, 5) for t in self.turns],
        }

    # ---------------------------------------------------------------- memoryless composer
    @staticmethod
    def propose_from_view(instruction: str, view: CurrentView, rng: np.random.Generator) -> Subgoal:
        targets = view.of_kind("target")
        if not targets or view.tcp_floor_pixel is None:
            return Subgoal("wait", "remain static")
        pix = np.array([t.pixel for t in targets], dtype=float)
        here = pix[np.argmin(np.linalg.norm(pix - np.array(view.tcp_floor_pixel), axis=1))]
        # the robot's left (+y) is the front image's right (larger column)
        sides = [side for side, sign in (("left", 1), ("right", -1)) if np.any(sign * (pix[:, 1] - here[1]) > 4)]
        if not sides:
            return Subgoal("wait", "remain static")
        # the route and the way round are history: guess among the neighbours in view and both ways
        options = [f"route_{side}_{rotation}" for side in sides for rotation in ROTATIONS]
        verb = options[int(rng.integers(len(options)))]
        return Subgoal(verb, DEFAULT_PHRASES[verb])
