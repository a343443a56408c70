"""State maintainers, one per kind of record the specification asks for.

Each module watches every frame (``frame``), the subgoals that were executed (``executed``), and,
when structured access says the proposal has a field it determines (``wants``), resolves that field
(``read``).  A module returns a rewritten :class:`~simplearm_gym.subgoal.Subgoal`, or ``None`` to
abstain (state not verified, or the recalled entity cannot be grounded in the current view).
Modules are chosen from the specification alone (``from_spec``); none knows which task it is in.
Each registers itself with :func:`~simplearm_gym.memory.registry.memory_module` and reports its
state as a frozen record (``State``, from ``snapshot``).
"""

from __future__ import annotations

import bisect
import dataclasses
import re
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..subgoal import DEFAULT_PHRASES, POINT_VERBS, Subgoal
from .perception import FlowTracker, detect, nearest
from .registry import memory_module
from .stores import REACQUIRED, UNCERTAIN, VERIFIED, MAX_RECOVERIES

HOLD_WIDTH = (0.01, 0.075)  # gripper opening while it holds a cube or a handle
DIRS = {
    (1, 0): "forward",
    (-1, 0): "backward",
    (0, 1): "left",
    (0, -1): "right",
    (1, 1): "forward-left",
    (1, -1): "forward-right",
    (-1, 1): "backward-left",
    (-1, -1): "backward-right",
}
ORD = ("zeroth", "first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth", "tenth")


def holding(frame) -> bool:
    w = float(np.asarray(frame["gripper"]).reshape(-1)[0])
    return HOLD_WIDTH[0] < w < HOLD_WIDTH[1]


def ee(frame) -> np.ndarray:
    return np.asarray(frame["ee_pose"], dtype=np.float64)[:3]


class Module:
    name = ""  # unique among the registered modules
    mechanisms: tuple[str, ...] = ()  # the ablation switches (MECHANISMS) it is built by or consults
    kinds: tuple[str, ...] = ()  # what it needs detected in each frame
    State: type | None = None  # the frozen dataclass that snapshot() returns

    def __init__(self, ctx):
        self.ctx = ctx

    @classmethod
    def from_spec(cls, ctx, spec, disabled: frozenset) -> "Module | None":
        """An instance when the specification asks for what this module keeps, else None."""
        return None

    def link(self, modules: list["Module"]) -> None:
        """Find the other modules of the episode this one works with (called once all are built)."""

    def frame(self, frame: dict, blobs: list) -> None:
        pass

    def executed(self, subgoal: Subgoal, frames: list) -> None:
        pass

    def wants(self, proposal: Subgoal) -> bool:
        return False

    def read(self, proposal: Subgoal, view: list) -> Subgoal | None:
        return None

    def snapshot(self):
        """The module's state now, as its ``State`` record."""
        raise NotImplementedError

    def state(self) -> dict:
        snap = self.snapshot()
        return {f.name: getattr(snap, f.name) for f in dataclasses.fields(snap)}

    def vector(self, state: dict) -> dict[str, float]:
        """Values for the memory-vector slots it registered (``state``: this episode's whole state)."""
        return {}


def relations_of(spec, disabled) -> tuple:
    """The specification's entity relations, none when the binding mechanism is disabled."""
    return () if "binding" in disabled else tuple(spec.relations)


def relation(spec, disabled, kind: str):
    return next((r for r in reversed(relations_of(spec, disabled)) if r.relation == kind), None)


def counter(spec, event: str):
    return next((c for c in reversed(spec.counters) if c.event == event), None)


def procedure(spec, kind: str):
    return next((p for p in spec.procedures if p.kind == kind), None)


class CounterModule(Module):
    """A module that counts the events of one of the specification's counters (``event``); it is
    built when the specification has that counter and the count mechanism is on.  ``colored``: it is
    also given the colour of the object handled (the first coloured relation)."""

    event = ""
    colored = False

    @classmethod
    def from_spec(cls, ctx, spec, disabled):
        c = counter(spec, cls.event)
        if c is None or "count" in disabled:
            return None
        if cls.colored:
            return cls(ctx, c, next((r.colors[0] for r in spec.relations if r.colors), None))
        return cls(ctx, c)


def progress_slots(count, target) -> dict[str, float]:
    if count is None or not target:
        return {}
    return {"count_progress": min(1.0, count / target), "count_done": float(count >= target)}


# ------------------------------------------------------------------------------------------ binding
@dataclass(frozen=True)
class BindingState:
    binding: dict  # colour -> the track of the container that hides it (None: not yet bound)
    tracks: dict  # track id -> world xy
    picks_done: int


@memory_module(order=40, vector=("bound:0", "bound:1", "bound:2", "picks_progress"))
class BindingModule(Module):
    """Which container hides each named colour: formed when a container comes down over a cube seen
    a moment before, carried through moves and swaps by tracking the containers frame to frame
    (Lucas-Kanade flow predicts, detections correct)."""

    name = "binding"
    mechanisms = ("binding", "flow", "gates", "grounding")
    kinds = ("cube", "container")
    State = BindingState

    @classmethod
    def from_spec(cls, ctx, spec, disabled):
        rel = relation(spec, disabled, "hidden_under")
        return None if rel is None else cls(ctx, rel, spec.counters)

    def __init__(self, ctx, relation, counters):
        super().__init__(ctx)
        self.colors = list(relation.colors)
        self.tracks: dict[int, np.ndarray] = {}  # track id -> world xy
        self.pixels: dict[int, np.ndarray] = {}
        self.next_id = 0
        self.cube_seen: dict[str, tuple[np.ndarray, int]] = {}
        self.flow = FlowTracker()
        self.gate = 0.05
        self.picks_done = 0
        self.lifted_track = None

    # tracking -----------------------------------------------------------------------------
    def _associate(self, conts):
        ctx = self.ctx
        ids = list(self.tracks)
        before = {i: (self.tracks[i].copy(), self.pixels[i].copy()) for i in ids}
        if ids and "flow" not in ctx.disabled:
            pts = np.array([self.pixels[i] for i in ids])
            moved, ok = self.flow.step(ctx.current["front_rgb"], pts)
            for i, p, good in zip(ids, moved, ok):
                if good:
                    self.pixels[i] = p
                    self.tracks[i] = ctx.camera.ray_point_on_plane(p, 0.05)[:2]
        elif "flow" not in ctx.disabled:
            self.flow.step(ctx.current["front_rgb"], np.zeros((0, 2)))
        pairs = sorted(
            ((float(np.linalg.norm(self.tracks[i] - b.position[:2])), i, k) for i in ids for k, b in enumerate(conts)),
            key=lambda x: x[0],
        )
        used_t, used_b, ambiguous = set(), set(), False
        for d, i, k in pairs:
            if d > self.gate or i in used_t or k in used_b:
                continue
            rivals = [dd for dd, ii, kk in pairs if kk == k and ii != i and ii not in used_t and dd < self.gate]
            if rivals and min(rivals) - d < 0.01:
                ambiguous = True
            used_t.add(i)
            used_b.add(k)
            self.tracks[i] = conts[k].position[:2].copy()
            self.pixels[i] = np.array(conts[k].centroid)
        for i in ids:  # not seen in this frame (occluded by the arm): stay where it was last seen
            if i not in used_t:
                self.tracks[i], self.pixels[i] = before[i]
        for k, b in enumerate(conts):
            if k not in used_b and all(np.linalg.norm(b.position[:2] - t) > 0.06 for t in self.tracks.values()):
                self.tracks[self.next_id] = b.position[:2].copy()
                self.pixels[self.next_id] = np.array(b.centroid)
                self.next_id += 1
        return ambiguous

    def frame(self, frame, blobs):
        ctx = self.ctx
        conts = [b for b in blobs if b.kind == "container"]
        cubes = {b.color: b for b in blobs if b.kind == "cube"}
        ambiguous = self._associate(conts)
        store = ctx.entities
        for c in self.colors:
            rec = store.get(f"cube:{c}")
            if c in cubes:
                pos, seen = cubes[c].position, self.cube_seen.get(c, (None, 0))[1] + 1
                self.cube_seen[c] = (pos, seen)
                if rec is None or rec.status != VERIFIED:
                    store.write(
                        f"cube:{c}",
                        "hidden",
                        gate=seen >= 2 or "gates" in ctx.disabled,
                        evidence="cube seen",
                        status="candidate",
                        position=pos,
                    )
            elif c in self.cube_seen and (rec is None or rec.bearer is None):
                pos, seen = self.cube_seen[c]
                cover = min(self.tracks, key=lambda i: np.linalg.norm(self.tracks[i] - pos[:2]), default=None)
                if cover is not None:
                    d = float(np.linalg.norm(self.tracks[cover] - pos[:2]))
                    gate = (d < 0.03 and seen >= 2) or "gates" in ctx.disabled
                    store.write(
                        f"cube:{c}",
                        "hidden",
                        gate=gate,
                        evidence=f"container came down over it ({d:.3f} m)",
                        status=VERIFIED,
                        bearer=cover,
                        position=pos,
                    )
            if rec is not None and rec.bearer is not None:
                if ambiguous and rec.status == VERIFIED:
                    store.mark(rec.key, UNCERTAIN, "two containers compete for one detection")
                elif not ambiguous and rec.status == UNCERTAIN:
                    if rec.recoveries < MAX_RECOVERIES:
                        self.gate *= 1.25
                        store.mark(rec.key, REACQUIRED, "unambiguous association again")
                rec.position = np.r_[self.tracks.get(rec.bearer, rec.position[:2]), 0.0]

    def executed(self, subgoal, frames):
        if subgoal.verb != "pick" or not frames:
            return
        held = [f for f in frames if holding(f)]  # the arm may have started higher than it lifts
        top = max(held, key=lambda f: ee(f)[2]) if held else None
        if top is not None and ee(top)[2] > 0.14:
            xy = ee(frames[0])[:2] if not subgoal.point else self.ctx.camera.ray_point_on_plane(subgoal.point, 0.06)[:2]
            tid = min(self.tracks, key=lambda i: np.linalg.norm(self.tracks[i] - xy), default=None)
            bound = {
                self.ctx.entities.get(f"cube:{c}").bearer: c
                for c in self.colors
                if self.ctx.entities.get(f"cube:{c}") is not None
            }
            due = self.colors[min(self.picks_done, len(self.colors) - 1)]
            ok = tid is not None and bound.get(tid) == due
            if self.ctx.progress.add("lifts", gate=ok, evidence=f"lifted the container bound to {bound.get(tid)}"):
                self.picks_done += 1

    # reading ------------------------------------------------------------------------------
    def wants(self, proposal):
        return proposal.verb == "pick" and bool(re.search(r"container|hid(?:es|ing)", proposal.phrase))

    def due_color(self):
        return self.colors[min(self.picks_done, len(self.colors) - 1)] if self.colors else None

    def pick_subgoal(self, view):
        color = self.due_color()
        rec = self.ctx.entities.get(f"cube:{color}")
        if rec is None or rec.bearer is None or rec.status not in (VERIFIED, REACQUIRED):
            self.ctx.trace.log("abstain", module=self.name, reason=f"no verified binding for {color}")
            return None
        where = self.tracks.get(rec.bearer)
        blob = None
        if "grounding" not in self.ctx.disabled:
            blob = nearest(view, where, "container", 0.05)
            if blob is None:  # partly hidden behind the arm: look again for smaller pieces of it
                cur = self.ctx.current
                pieces = detect(cur["front_rgb"], cur["front_depth"], self.ctx.camera, kinds=("container",), min_area=2)
                blob = nearest(pieces, where, "container", 0.06)
                if blob is not None:
                    self.ctx.trace.log("recovery", module=self.name, reason="re-grounded a partly hidden container")
                elif self._occluded(where):  # something nearer (the arm) hides the place: trust the track
                    px = self.ctx.camera.project(np.r_[where, 0.06])
                    self.ctx.trace.log("recovery", module=self.name, reason="place hidden by the arm; using the track")
                    return Subgoal("pick", f"pick up the container at <> that hides the {color} cube", (px,))
        if blob is None:
            if "grounding" in self.ctx.disabled and where is not None:
                px = self.ctx.camera.project(np.r_[where, 0.05])
                return Subgoal("pick", f"pick up the container at <> that hides the {color} cube", (px,))
            self.ctx.trace.log("abstain", module=self.name, reason=f"container of {color} not found in view")
            return None
        return Subgoal("pick", f"pick up the container at <> that hides the {color} cube", (blob.pixel,))

    def _occluded(self, where) -> bool:
        """Is the container's place hidden behind something well above it (the arm)?"""
        cam, cur = self.ctx.camera, self.ctx.current
        px = cam.project(np.r_[where, 0.06])
        if px is None:
            return False
        h, w = cur["front_depth"].shape[:2]
        y, x = min(max(px[0], 0), h - 1), min(max(px[1], 0), w - 1)
        return float(cam.heights(cur["front_depth"])[y, x]) > 0.1

    def read(self, proposal, view):
        return self.pick_subgoal(view)

    def snapshot(self):
        return BindingState(
            {
                c: (self.ctx.entities.get(f"cube:{c}").bearer if self.ctx.entities.get(f"cube:{c}") else None)
                for c in self.colors
            },
            {i: t for i, t in self.tracks.items()},
            self.picks_done,
        )

    def vector(self, state):
        binding = state.get("binding") or {}
        out = {f"bound:{i}": float(binding[c] is not None) for i, c in enumerate(list(binding)[:3])}
        if binding:
            out["picks_progress"] = min(1.0, state.get("picks_done", 0) / len(binding))
        return out


# ------------------------------------------------------------------------------------------ presses
@dataclass(frozen=True)
class PressState:
    buttons_pressed: int
    target: int | None


@memory_module(order=10, vector=("count_progress", "count_done"))
class PressModule(CounterModule):
    """How many distinct buttons have been pressed: a press counts when an executed press took the
    closed gripper down to a button's height at a place not pressed before."""

    name = "press_count"
    mechanisms = ("count", "gates")
    kinds = ("button",)
    State = PressState
    event = "button_press"

    def link(self, modules):
        # after the presses, the picks of the containers the binding found
        binding = next((m for m in modules if isinstance(m, BindingModule)), None)
        if binding is not None and self.next_stage is None:
            self.next_stage = binding.pick_subgoal

    def __init__(self, ctx, counter, next_stage=None):
        super().__init__(ctx)
        self.target = counter.target or 1
        self.buttons: list[np.ndarray] = []  # known button places (world xy), from press proposals
        self.pressed: list[np.ndarray] = []
        self.next_stage = next_stage

    def frame(self, frame, blobs):
        for b in blobs:
            if (
                b.kind == "button"
                and b.area >= 40
                and all(np.linalg.norm(b.position[:2] - k) > 0.04 for k in self.buttons)
            ):
                self.ctx.entities.write(
                    f"button:{len(self.buttons)}",
                    "button",
                    gate=True,
                    evidence="grey cap seen",
                    status=VERIFIED,
                    position=b.position,
                )
                self.buttons.append(b.position[:2].copy())

    def executed(self, subgoal, frames):
        if subgoal.verb != "press" or not frames:
            return
        low = min(frames, key=lambda f: ee(f)[2])
        xy = ee(low)[:2]
        new = all(np.linalg.norm(xy - p) > 0.04 for p in self.pressed)
        gate = ee(low)[2] < 0.045 or "gates" in self.ctx.disabled
        if new and self.ctx.progress.add(
            "button_press", gate=gate, evidence=f"gripper down to {ee(low)[2]:.3f} m", value=xy
        ):
            self.pressed.append(xy)

    @property
    def done(self):
        return len(self.pressed) >= self.target

    def wants(self, proposal):
        return proposal.verb in ("press", "pick", "put_down")

    def read(self, proposal, view):
        if not self.done:
            if proposal.verb == "put_down":
                return None
            free = [b for b in self.buttons if all(np.linalg.norm(b - p) > 0.04 for p in self.pressed)]
            if proposal.verb == "press" and proposal.point:
                xy = self.ctx.camera.ray_point_on_plane(proposal.point, 0.03)[:2]
                if all(np.linalg.norm(xy - p) > 0.04 for p in self.pressed):
                    return proposal  # a button not pressed yet: the proposal stands
            if not free:
                self.ctx.trace.log("abstain", module=self.name, reason="no unpressed button known")
                return None
            blob = nearest(view, free[0], "button", 0.04)
            px = blob.pixel if blob is not None else self.ctx.camera.project(np.r_[free[0], 0.03])
            word = ORD[len(self.pressed) + 1] if self.target > 1 else ""
            phrase = f"press the {word} button at <>".replace("  ", " ") if word else "press the button at <>"
            return Subgoal("press", phrase, (px,))
        if proposal.verb == "press" and self.next_stage is not None:
            return self.next_stage(view)
        return proposal

    def snapshot(self):
        return PressState(len(self.pressed), self.target)

    def vector(self, state):
        return progress_slots(len(self.pressed), self.target)


# ------------------------------------------------------------------------------------------ swings
@dataclass(frozen=True)
class SwingState:
    swings: int
    sides_reached: list  # the target zones the held cube entered, in order ("right", "left", ...)
    target: int | None


@memory_module(order=11, vector=("count_progress", "count_done"))
class SwingModule(CounterModule):
    """How many right->left swings the held cube has made: a visit counts when the holding gripper
    enters a target's zone and (gate) the target flashes there."""

    name = "swing_count"
    mechanisms = ("count", "gates")
    kinds = ("target", "flash", "button", "cube")  # the cube: to pick it again after a premature press
    State = SwingState
    event = "swing"
    colored = True

    def __init__(self, ctx, counter, color):
        super().__init__(ctx)
        self.target = counter.target or 1
        self.color = color
        self.targets: dict[str, np.ndarray] = {}
        self.inside: str | None = None
        self.visits: list[str] = []
        self.put_down = False
        self.buttons: list[np.ndarray] = []

    def frame(self, frame, blobs):
        if not self.buttons:
            self.buttons = [b.position[:2].copy() for b in blobs if b.kind == "button" and b.area >= 40][:1]
        tg = [b for b in blobs if b.kind in ("target", "flash") and b.area >= 40]
        if len(self.targets) < 2 and len([b for b in tg if b.kind == "target"]) >= 2:
            two = sorted([b for b in tg if b.kind == "target"], key=lambda b: -b.area)[:2]
            two = sorted(two, key=lambda b: b.position[1])
            self.ctx.entities.write(
                "target:right",
                "waypoint",
                gate=True,
                evidence="grey disc, smaller y",
                status=VERIFIED,
                position=two[0].position,
            )
            self.ctx.entities.write(
                "target:left",
                "waypoint",
                gate=True,
                evidence="grey disc, larger y",
                status=VERIFIED,
                position=two[1].position,
            )
            self.targets = {"right": two[0].position[:2], "left": two[1].position[:2]}
        if not self.targets:
            return
        p = ee(frame)
        for side, xy in self.targets.items():
            d = float(np.linalg.norm(p[:2] - xy))
            if self.inside == side and (d > 0.045 or p[2] > 0.3):
                self.inside = None
            if self.inside is None and d < 0.035 and p[2] < 0.14 and holding(frame):
                flash = any(b.kind == "flash" and np.linalg.norm(b.position[:2] - xy) < 0.04 for b in blobs)
                if self.ctx.progress.add(
                    f"visit_{side}",
                    gate=flash or "gates" in self.ctx.disabled,
                    evidence="held cube over the target" + (" and it flashes" if flash else ""),
                ):
                    self.visits.append(side)
                    self.inside = side

    def executed(self, subgoal, frames):
        if subgoal.verb == "put_down" and frames and not holding(frames[-1]) and self.swings >= self.target:
            self.put_down = True

    @property
    def swings(self) -> int:
        n, last = 0, None
        for v in self.visits:
            if v == "left" and last == "right":
                n += 1
            last = v
        return n

    def wants(self, proposal):
        # "remain static" with the cube in hand is a stop-or-repeat decision too
        return proposal.verb in ("move_to", "put_down", "pick", "press", "wait")

    def _move(self, side, view):
        xy = self.targets.get(side)
        if xy is None:
            return None
        blob = nearest(view, xy, "target", 0.05) or nearest(view, xy, "flash", 0.05)
        px = blob.pixel if blob is not None else self.ctx.camera.project(np.r_[xy, 0.0])
        k = self.swings + 1
        return Subgoal(
            "move_to", f"move to the top of the {side}-side target at <> for the {ORD[min(k, 10)]} time", (px,)
        )

    def read(self, proposal, view):
        if not self.targets:
            self.ctx.trace.log("abstain", module=self.name, reason="targets not located yet")
            return None
        cur = self.ctx.current
        last = self.visits[-1] if self.visits else None
        if holding(cur):
            if last == "right":
                return self._move("left", view)
            if self.swings < self.target:
                return self._move("right", view)
            return Subgoal(
                "put_down", f"put the {self.color} cube on the table" if self.color else "put the cube on the table"
            )
        if self.swings >= self.target and self.put_down:
            if proposal.verb == "press":
                return proposal
            if self.buttons:
                return Subgoal(
                    "press", "press the button at <>", (self.ctx.camera.project(np.r_[self.buttons[0], 0.03]),)
                )
            self.ctx.trace.log("abstain", module=self.name, reason="no button seen yet")
            return None
        if proposal.verb in ("press", "wait") and self.swings < self.target:  # too early: swing the cube first
            color = f"{self.color} " if self.color else ""
            return pick_cube(self.ctx, view, self.color, f"pick up the {color}cube at <>", self.name)
        return proposal

    def snapshot(self):
        return SwingState(self.swings, list(self.visits), self.target)

    def vector(self, state):
        return progress_slots(self.swings, self.target)


# ------------------------------------------------------------------------------------------ grip events
class GripWatch:
    """Grasps and releases seen in proprioception: the gripper closing on something (its opening
    comes to rest at an object's width) and opening again."""

    def __init__(self):
        self.was_holding = False

    def update(self, frame) -> str | None:
        now = holding(frame)
        event = None if now == self.was_holding else ("grasp" if now else "release")
        self.was_holding = now
        return event


def button_press(ctx, buttons: list, view, phrase: str = "press the button at <>", module: str = "") -> Subgoal | None:
    """A press of the first known button, grounded in the current view (else its remembered place)."""
    if not buttons:
        ctx.trace.log("abstain", module=module, reason="no button seen yet")
        return None
    blob = nearest(view, buttons[0], "button", 0.04)
    px = blob.pixel if blob is not None else ctx.camera.project(np.r_[buttons[0], 0.03])
    return Subgoal("press", phrase, (px,))


def pick_cube(ctx, view, color: str | None, phrase: str, module: str = "") -> Subgoal | None:
    """A pick of the cube of ``color`` (any cube if None) in the current view; None, logged, if none is seen."""
    cubes = [b for b in view if b.kind == "cube" and (color is None or b.color == color)]
    if not cubes:
        ctx.trace.log("abstain", module=module, reason="the cube is not in view")
        return None
    return Subgoal("pick", phrase, (cubes[0].pixel,))


def remember_buttons(buttons: list, blobs) -> None:
    for b in blobs:
        if b.kind == "button" and b.area >= 40 and all(np.linalg.norm(b.position[:2] - k) > 0.04 for k in buttons):
            buttons.append(b.position[:2].copy())


# ------------------------------------------------------------------------------------------ pick and place
@dataclass(frozen=True)
class PickPlaceState:
    placements: int
    target: int | None


@memory_module(order=12, vector=("count_progress", "count_done"))
class PickPlaceModule(CounterModule):
    """How many pick-and-place cycles are done: a cycle counts when the hand lets go low over the
    target (proprioception) and (gate) the cube, where it can be seen, lies on the target."""

    name = "pick_place_count"
    mechanisms = ("count", "gates")
    kinds = ("cube", "target", "button")
    State = PickPlaceState
    event = "pick_place"
    colored = True

    def __init__(self, ctx, counter, color):
        super().__init__(ctx)
        # None: the scene shows the target and it is not read yet (:meth:`set_target`)
        self.target = counter.target if counter.target_source == "scene" else counter.target or 1
        self.color = color
        self.goal: np.ndarray | None = None  # the target's place (world xy)
        self.buttons: list[np.ndarray] = []
        self.grip = GripWatch()
        self.pending: np.ndarray | None = None  # a release over the target, waiting for a look

    def frame(self, frame, blobs):
        remember_buttons(self.buttons, blobs)
        targets = sorted((b for b in blobs if b.kind == "target" and b.area >= 30), key=lambda b: -b.area)
        if self.goal is None and targets:
            self.goal = targets[0].position[:2].copy()
            self.ctx.entities.write(
                "target:0", "target", gate=True, evidence="flat disc", status=VERIFIED, position=targets[0].position
            )
        cubes = [b for b in blobs if b.kind == "cube" and (self.color is None or b.color == self.color)]
        if self.grip.update(frame) == "release" and self.goal is not None:
            hand = ee(frame)
            over = float(np.linalg.norm(hand[:2] - self.goal)) < 0.05 and hand[2] < 0.12
            self.pending = hand if over else None
            if not over:
                self.ctx.trace.log(
                    "write_rejected",
                    store="progress",
                    counter="pick_place",
                    evidence=f"let go {np.linalg.norm(hand[:2] - self.goal):.3f} m from the target",
                )
        elif self.pending is not None and not self.grip.was_holding:
            on = [b for b in cubes if np.linalg.norm(b.position[:2] - self.goal) < 0.05]
            off = [b for b in cubes if np.linalg.norm(b.position[:2] - self.goal) >= 0.05]
            if on or not off or "gates" in self.ctx.disabled:
                self.ctx.progress.add(
                    "pick_place",
                    gate=True,
                    evidence="let go over the target"
                    + (" and the cube lies on it" if on else " (the cube hidden by the hand)"),
                )
            else:
                self.ctx.progress.add("pick_place", gate=False, evidence="the cube lies off the target")
            self.pending = None

    @property
    def cycles(self) -> int:
        return self.ctx.progress.count("pick_place")

    def set_target(self, n: int, evidence: str) -> None:
        """The number of cycles to make, when another module reads it from the scene."""
        if n != self.target:
            self.target = n
            self.ctx.trace.log("write", store="progress", counter="pick_place", target=n, evidence=evidence)

    def wants(self, proposal):
        return proposal.verb in ("pick", "press", "wait", "put_down")

    def read(self, proposal, view):
        if holding(self.ctx.current):  # the cube goes onto the target, also when the arm hides it
            if self.goal is None:
                return None
            blob = nearest(view, self.goal, "target", 0.05)
            px = blob.pixel if blob is not None else self.ctx.camera.project(np.r_[self.goal, 0.0])
            color = f"{self.color} " if self.color else ""
            return Subgoal("place", f"place the {color}cube onto the target at <>", (px,))
        if proposal.verb == "put_down":
            return None
        if self.target is None:
            self.ctx.trace.log("abstain", module=self.name, reason="how many cycles is not known yet")
            return None
        if self.cycles >= self.target:
            if proposal.verb == "press":
                return proposal
            return button_press(self.ctx, self.buttons, view, "press the button at <> to stop", self.name)
        k = ORD[min(self.cycles + 1, 10)]
        color = f"{self.color} " if self.color else ""
        phrase = f"pick up the {color}cube at <> for the {k} time"
        if proposal.verb == "pick" and proposal.point:
            return Subgoal("pick", phrase, proposal.points)
        return pick_cube(self.ctx, view, self.color, phrase, self.name)

    def snapshot(self):
        return PickPlaceState(self.cycles, self.target)

    def vector(self, state):
        return progress_slots(self.cycles, self.target)


# ------------------------------------------------------------------------------------------ deposits
@dataclass(frozen=True)
class DepositState:
    tally: dict  # colour -> cubes put into the bin
    quota: dict  # colour -> cubes asked for


@memory_module(order=13, vector=("count_progress", "count_done"))
class DepositModule(CounterModule):
    """The tally per colour of cubes put into the bin: a deposit counts when the hand lets go of a cube
    of a colour seen in its grasp and (gate) no cube of that colour lies there afterwards (what goes
    into the bin leaves the table)."""

    name = "deposit_count"
    mechanisms = ("count", "gates")
    kinds = ("cube", "button")
    State = DepositState
    SEEN_FRAMES = 30  # how far back a grasp looks for the cube under the fingers (a reach and descent)

    event = "deposit"

    def __init__(self, ctx, counter):
        super().__init__(ctx)
        self.quota = dict(counter.per_color) or {}
        self.buttons: list[np.ndarray] = []
        self.grip = GripWatch()
        self.held_color: str | None = None
        self.pending: tuple[str, np.ndarray] | None = None
        self.recent: list = []  # blobs of the last frame
        self.seen: deque = deque(maxlen=self.SEEN_FRAMES)  # the cubes of the latest frames
        self.places: dict[str, list[np.ndarray]] = {}  # where cubes of each colour were last seen

    def frame(self, frame, blobs):
        remember_buttons(self.buttons, blobs)
        cubes = [b for b in blobs if b.kind == "cube"]
        event = self.grip.update(frame)
        hand = ee(frame)
        for color in {b.color for b in cubes}:
            self.places[color] = [b.position[:2] for b in cubes if b.color == color]
        if event == "grasp":
            for color, places in self.places.items():  # the one taken is no longer where it lay
                self.places[color] = [p for p in places if np.linalg.norm(p - hand[:2]) > 0.03]
            near = min(cubes, key=lambda b: np.linalg.norm(b.position - hand), default=None)
            if near is None or np.linalg.norm(near.position - hand) >= 0.04:
                # the hand hides what it closes on, often for the whole descent: the cube last seen
                # right below the fingers in the frames before, if any
                near = next(
                    (
                        b
                        for seen in reversed(self.seen)
                        for b in seen
                        if np.linalg.norm(b.position[:2] - hand[:2]) < 0.04
                    ),
                    None,
                )
            self.held_color = near.color if near is not None else None
        elif event == "release":
            self.pending = (self.held_color, hand) if self.held_color else None
            self.held_color = None
        elif self.pending is not None and not self.grip.was_holding and hand[2] > self.pending[1][2] + 0.02:
            self._settle(cubes)
        self.recent = blobs
        self.seen.append(cubes)

    def executed(self, subgoal, frames):
        # a placing step is over: the cube it let go of has landed by now, whether or not the hand rose
        if self.pending is not None and not self.grip.was_holding and subgoal.verb == "place":
            self._settle([b for b in self.recent if b.kind == "cube"])

    def _settle(self, cubes) -> None:
        color, at = self.pending
        left = [b for b in cubes if b.color == color and np.linalg.norm(b.position[:2] - at[:2]) < 0.06]
        self.ctx.progress.add(
            f"deposit_{color}",
            gate=not left or "gates" in self.ctx.disabled,
            evidence=f"let go of a {color} cube"
            + (" and it is gone from the table" if not left else ", and it still lies there"),
            value=at[:2],
        )
        self.pending = None

    def tally(self) -> dict:
        return {c: self.ctx.progress.count(f"deposit_{c}") for c in self.quota}

    def needed(self) -> list[str]:
        return [c for c, n in self.quota.items() if self.ctx.progress.count(f"deposit_{c}") < n]

    def wants(self, proposal):
        return proposal.verb in ("pick", "press", "wait")

    def read(self, proposal, view):
        if holding(self.ctx.current):
            return None
        needed = self.needed()
        if not needed:
            return (
                proposal if proposal.verb == "press" else button_press(self.ctx, self.buttons, view, module=self.name)
            )
        asked = re.search(r"\b(red|green|blue) cube", proposal.phrase)
        cubes = [b for b in view if b.kind == "cube" and b.color in needed]
        if proposal.verb == "pick" and proposal.point and (asked is None or asked.group(1) in needed):
            # the proposed cube stands: it is of a colour still needed (named or not)
            fits = [
                b
                for b in cubes
                if (asked is None or b.color == asked.group(1))
                and np.hypot(b.pixel[0] - proposal.point[0], b.pixel[1] - proposal.point[1]) < 12
            ]
            if fits:
                cubes = fits
        if not cubes:
            hidden = self._hidden_place(needed)
            if hidden is not None:  # seen there before, and the arm stands in front of it now
                color, xy = hidden
                k = ORD[min(self.ctx.progress.count(f"deposit_{color}") + 1, 10)]
                self.ctx.trace.log("recovery", module=self.name, reason=f"a {color} cube hidden by the arm")
                return Subgoal(
                    "pick", f"pick up the {k} {color} cube at <>", (self.ctx.camera.project(np.r_[xy, 0.02]),)
                )
            return Subgoal("wait", "remain static")  # not on the table (yet): cubes may appear later
        pick = cubes[0]
        k = ORD[min(self.ctx.progress.count(f"deposit_{pick.color}") + 1, 10)]
        return Subgoal("pick", f"pick up the {k} {pick.color} cube at <>", (pick.pixel,))

    def _hidden_place(self, colors):
        cam, cur = self.ctx.camera, self.ctx.current
        heights = cam.heights(cur["front_depth"])
        h, w = heights.shape[:2]
        for color in colors:
            for xy in self.places.get(color, []):
                px = cam.project(np.r_[xy, 0.02])
                if px is not None and 0 <= px[0] < h and 0 <= px[1] < w and float(heights[px[0], px[1]]) > 0.08:
                    return color, xy
        return None

    def snapshot(self):
        return DepositState(self.tally(), dict(self.quota))

    def vector(self, state):
        return progress_slots(sum(self.tally().values()), sum(self.quota.values()))


# ------------------------------------------------------------------------------------------ visits
@dataclass(frozen=True)
class VisitState:
    visits: int
    target: int | None
    next_visit_step: float | None  # when the next visit is due (simulator steps), once predictable
    crossings: list  # when each visit happened


@memory_module(order=14, vector=("count_progress", "count_done"))
class VisitModule(CounterModule):
    """Visits of a moving object to the target, and when the next one comes.

    The mover is the low object, of any colour, that leaves where it was first seen; the low objects
    that stay put are buttons.  A visit is a crossing of the target, timed by interpolating between
    the frames either side of it.  A back-and-forth motion is symmetric about each turn-around (the
    middle of its stay at the far end, where it may rest), so the next visit comes as long after the
    turn as the last one came before it; once two visits are seen, their spacing gives the period."""

    name = "visit_count"
    mechanisms = ("count",)
    kinds = ("block", "target")
    State = VisitState
    HORIZON = 40  # time the press once the visit is at most this many steps away
    SETTLE = 8  # steps after the first frame by which the mover has left its place
    CLEAR = 0.08  # m along the path from the target: a pass has ended (the cube's size is a few cm)
    READY = 0.04  # m: the hand is over the button (its cap is a few cm across)
    PLATEAU = 0.006  # m: samples this near the farthest point are the mover's stay at the far end

    event = "visit"

    def __init__(self, ctx, counter):
        super().__init__(ctx)
        self.target = counter.target or 1
        self.goal: np.ndarray | None = None
        self.first: tuple[int, list] | None = None  # (step, block places) of the first frame
        self.statics: list[np.ndarray] | None = None
        self.samples: list[tuple[int, np.ndarray]] = []  # (step, xy) of the mover
        self.crossings: list[float] = []
        self.turns: list[float] = []
        self.start_turn: float | None = None
        self.away = True  # the mover has gone well clear of the target since the last crossing
        self.now = 0  # the step of the latest frame (observations carry no clock)
        self.hand: np.ndarray | None = None  # where the hand was in the latest frame

    def frame(self, frame, blobs):
        t = self.now = int(frame.get("elapsed_steps", 0))
        self.hand = ee(frame)
        if self.goal is None:
            targets = sorted((b for b in blobs if b.kind == "target" and b.area >= 30), key=lambda b: -b.area)
            if targets:
                self.goal = targets[0].position[:2].copy()
                self.ctx.entities.write(
                    "target:0", "target", gate=True, evidence="flat disc", status=VERIFIED, position=targets[0].position
                )
        blocks = [b.position[:2] for b in blobs if b.kind == "block"]
        if self.first is None:
            self.first = (t, blocks)
            return
        if self.statics is None:
            if t - self.first[0] < self.SETTLE:
                return
            self.statics = [p for p in self.first[1] if any(np.linalg.norm(p - q) < 0.006 for q in blocks)]
            for i, p in enumerate(self.statics):
                self.ctx.entities.write(
                    f"button:{i}",
                    "static",
                    gate=True,
                    evidence="low object that stays put",
                    status=VERIFIED,
                    position=np.r_[p, 0.03],
                )
        movers = [q for q in blocks if all(np.linalg.norm(q - p) > 0.025 for p in self.statics)]
        if self.goal is None or not movers:
            return
        if self.samples:  # the one nearest to where the mover was: one object moves
            last = self.samples[-1][1]
            xy = min(movers, key=lambda q: np.linalg.norm(q - last))
        else:
            xy = max(movers, key=lambda q: np.linalg.norm(q - self.goal))
        self.samples.append((t, xy))
        self._update()

    def _axis(self, pts: np.ndarray) -> np.ndarray | None:
        if len(pts) < 3 or np.ptp(pts, axis=0).max() < 0.05:
            return None
        _, _, vt = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)  # not N x N: N grows every frame
        return vt[0]

    def _update(self):
        pts = np.array([p for _, p in self.samples])
        axis = self._axis(pts)
        if axis is None:
            return
        ts = [t for t, _ in self.samples]
        s = ((pts - self.goal) @ axis).tolist()
        i = len(s) - 1
        if abs(s[i]) > self.CLEAR or (i >= 1 and ts[i] - ts[i - 1] > self.SETTLE):
            self.away = True  # well clear of the target, or out of sight for a while
        crossed = i >= 1 and (s[i - 1] < 0 <= s[i] or s[i - 1] > 0 >= s[i])  # a sample on the target counts once
        if crossed and abs(s[i - 1]) < 0.2 and abs(s[i]) < 0.2:
            tc = ts[i - 1] + (ts[i] - ts[i - 1]) * abs(s[i - 1]) / (abs(s[i - 1]) + abs(s[i]))
            # a new pass only once the mover has been well clear of the target: the jitter of a
            # slow pass, or a hand in front of it, crosses back and forth within one visit
            if self.away and (not self.crossings or tc - self.crossings[-1] > 8):
                self.ctx.progress.add("visit", gate=True, evidence=f"crossed the target at step {tc:.1f}", value=tc)
                self.crossings.append(tc)
                self.away = False
        since = self.crossings[-1] if self.crossings else -np.inf
        # this excursion's samples (since the last crossing), until its turn is found
        excursion = range(bisect.bisect_right(ts, since), len(s)) if not self.turns or self.turns[-1] < since else ()
        if excursion:
            peak = max(abs(s[j]) for j in excursion)
            rose = abs(s[excursion[0]]) < peak - self.PLATEAU  # not only seen leaving where it began
            if peak > 0.12 and rose and abs(s[i]) < peak - 2 * self.PLATEAU:
                # the mover has turned back: the turn is the middle of its stay at the far end (a
                # motion may rest there before it comes back), which a back-and-forth is symmetric about
                level = peak - self.PLATEAU
                held = [j for j in excursion if abs(s[j]) >= level]
                tv = (
                    _when_level(ts, s, held[0] - 1, held[0], level) + _when_level(ts, s, held[-1] + 1, held[-1], level)
                ) / 2
                self.turns.append(tv)
                self.ctx.trace.log(
                    "write", store="progress", counter="turn", value=round(tv, 1), evidence="farthest from the target"
                )
        if (
            self.start_turn is None
            and len(s) >= 2
            and abs(s[0]) > 0.2
            and abs(s[0]) >= abs(s[1])
            and abs(s[0]) - abs(s[1]) < 0.01 * (ts[1] - ts[0])
        ):
            self.start_turn = float(self.first[0])  # it set off from rest at the first frame

    def predict(self) -> float | None:
        """The step of visit number ``target``, or None (not enough seen yet, or already past)."""
        n, k = len(self.crossings), self.target
        if n >= k:
            return None
        last = self.crossings[-1] if n else None
        if n >= 2:
            half = float(np.mean(np.diff(self.crossings)))
        elif n == 1 and self.turns and self.turns[-1] > last:
            half = 2 * (self.turns[-1] - last)
        elif n == 1 and self.start_turn is not None:
            half = 2 * (last - self.start_turn)
        else:
            return None
        nxt = 2 * self.turns[-1] - last if self.turns and self.turns[-1] > last else last + half
        return nxt + (k - n - 1) * half

    def wants(self, proposal):
        # a move (to get ready over the button, say) takes time the visit may not leave
        return proposal.verb in ("press", "wait", "move_to")

    def read(self, proposal, view):
        now = self.now
        when = self.predict()
        if proposal.verb == "move_to":
            if when is not None and when - now <= self.HORIZON:
                return self._press(proposal, view, when)
            return proposal
        if when is None:
            if len(self.crossings) >= self.target:
                self.ctx.trace.log("abstain", module=self.name, reason="the visit asked for has passed")
                return None
            return self._wait(proposal, view)
        if when - now > self.HORIZON:
            return self._wait(proposal, view)
        return self._press(proposal, view, when)

    def _wait(self, proposal, view):
        """Wait for the visit with the hand over the button: a press from elsewhere takes longer than
        ``HORIZON`` to land, so a wait with the hand away from the button becomes the move over it.
        Before the button is told apart from the mover (the first frames), the move is made only where
        the environment's commands take no point (RoboMME's do not), as the proposal or the commands on
        offer in the observation show."""
        button = self.statics[0] if self.statics else None
        offered = self.ctx.current.get("available_choices") or ()
        pointless = (proposal.verb in POINT_VERBS and not proposal.points) or any(
            str(c.get("action", "")).lower().startswith("move") and not c.get("need_parameter") for c in offered
        )
        if button is None and pointless and self.hand is not None:
            return Subgoal("move_to", "move to the top of the button to prepare")
        if button is None or self.hand is None or np.linalg.norm(self.hand[:2] - button) < self.READY:
            return Subgoal("wait", "remain static")
        blob = nearest(view, button, "block", 0.03)
        point = blob.pixel if blob is not None else self.ctx.camera.project(np.r_[button, 0.03])
        return Subgoal("move_to", "move to the top of the button at <> to prepare", (point,))

    def _press(self, proposal, view, when):
        if proposal.verb == "press" and proposal.point:
            point = proposal.point
        elif self.statics:
            blob = nearest(view, self.statics[0], "block", 0.03)
            point = blob.pixel if blob is not None else self.ctx.camera.project(np.r_[self.statics[0], 0.03])
        else:
            self.ctx.trace.log("abstain", module=self.name, reason="no button located")
            return None
        return Subgoal(
            "press", f"press the button at <> to stop the cube on the target at step {int(round(when))}", (point,)
        )

    def snapshot(self):
        when = self.predict()
        return VisitState(
            len(self.crossings),
            self.target,
            None if when is None else round(when, 1),
            [round(c, 1) for c in self.crossings],
        )

    def vector(self, state):
        return progress_slots(len(self.crossings), self.target)


def _when_level(ts, s, outside: int, inside: int, level: float) -> float:
    """When ``|s|`` passed ``level`` between sample ``outside`` (below it) and ``inside`` (at or above)."""
    a, b = abs(s[outside]), abs(s[inside])
    if b <= a:
        return float(ts[inside])
    return float(ts[outside] + (ts[inside] - ts[outside]) * (level - a) / (b - a))


# ------------------------------------------------------------------------------------------ routes
@dataclass(frozen=True)
class RouteState:
    route: list  # the moves, in order
    route_index: int  # how many are done


def route_slots(state) -> dict[str, float]:
    route = state.get("route")
    return {"route_progress": min(1.0, state.get("route_index", 0) / len(route)), "route_active": 1.0} if route else {}


@memory_module(order=50, vector=("route_progress", "route_active"))
class RouteModule(Module):
    """The route of moves the demonstration traced, read from the order in which targets flashed, and
    the progress along it, advanced when the tip arrives at the next node."""

    name = "grid_route"
    mechanisms = ("route", "gates")
    kinds = ("flash",)
    State = RouteState

    @classmethod
    def from_spec(cls, ctx, spec, disabled):
        return cls(ctx) if procedure(spec, "grid_route") and "route" not in disabled else None

    def __init__(self, ctx):
        super().__init__(ctx)
        self.touches: list[np.ndarray] = []
        self.pending: list[np.ndarray] = []
        self.nodes: list[np.ndarray] = []
        self.demo_done = False
        self.first_tip = None

    def frame(self, frame, blobs):
        if not frame.get("demonstration"):
            if not self.demo_done:
                self._finish_demo()
            return
        if self.first_tip is None:
            self.first_tip = ee(frame)[:2]
        # A target flashes once, when the tip touches it, and stays lit; the arm can hide it for a
        # while.  So a touch is a flash where none has been before, taken (at the frame it appeared)
        # once the next frame confirms it: a speck of image noise lasts one frame.
        flashes = [b.position[:2] for b in blobs if b.kind == "flash"]
        for f in self.pending:
            # a lit disc stands still; a blob that slid (partly hidden by the moving arm) is no evidence
            same = [q for q in flashes if np.linalg.norm(f - q) < 0.015]
            confirmed = bool(same) or "gates" in self.ctx.disabled
            if confirmed and all(np.linalg.norm(f - t) > 0.03 for t in self.touches):
                self.touches.append(same[0] if same else f)
        self.pending = [f for f in flashes if all(np.linalg.norm(f - t) > 0.03 for t in self.touches)]

    def _finish_demo(self):
        self.demo_done = True
        nodes = list(self.touches)
        if self.first_tip is not None and (not nodes or np.linalg.norm(nodes[0] - self.first_tip) > 0.03):
            nodes.insert(0, self.first_tip)
        moves, ok = [], len(nodes) >= 2
        for a, b in zip(nodes, nodes[1:]):
            d = b - a
            step = np.linalg.norm(d)
            ok &= 0.06 < step < 0.17
            key = (int(np.sign(d[0])) if abs(d[0]) > 0.04 else 0, int(np.sign(d[1])) if abs(d[1]) > 0.04 else 0)
            if key == (0, 0):
                ok = False
                continue
            moves.append(DIRS[key])
        self.nodes = nodes
        self.ctx.route.set_route(
            moves,
            gate=bool(ok) or "gates" in self.ctx.disabled,
            evidence=f"{len(nodes)} flashed targets in the demonstration",
        )

    def executed(self, subgoal, frames):
        route = self.ctx.route
        if not subgoal.verb.startswith("move_") or not frames or route.next is None:
            return
        target = self.nodes[route.index + 1] if route.index + 1 < len(self.nodes) else None
        tip = ee(frames[-1])[:2]
        gate = target is not None and np.linalg.norm(tip - target) < 0.03
        route.advance(gate=gate or "gates" in self.ctx.disabled, evidence=f"tip at {np.round(tip, 3).tolist()}")

    def wants(self, proposal):
        return proposal.verb.startswith("move_") and proposal.verb != "move_to"

    def read(self, proposal, view):
        nxt = self.ctx.route.next
        if nxt is None:
            self.ctx.trace.log("abstain", module=self.name, reason="no verified route step left")
            return None
        return Subgoal("move_" + nxt.replace("-", "_"), f"move {nxt}")

    def snapshot(self):
        return RouteState(list(self.ctx.route.route), self.ctx.route.index)

    def vector(self, state):
        return route_slots(state)


@memory_module(order=53, vector=("route_progress", "route_active"))
class StickRouteModule(Module):
    """The legs of a route the demonstration walked around obstacles: for each leg, which neighbour it
    went to (left = larger world y) and which way round it went, and the progress along the legs.

    Where the legs start and end comes from the targets that flashed in the demonstration; the way
    round from the tip's own trace between two of them (proprioception): the mean signed cross
    product of the trace against the chord is positive when the path bulged to the chord's left,
    the obstacle on its right: clockwise.  A target may be visited more than once, so the flashes
    give the places and the trace gives the order."""

    name = "stick_route"
    mechanisms = ("route", "gates")
    kinds = ("flash",)
    State = RouteState
    ARRIVAL = 0.02  # the tip this near a flashed target (horizontally) has reached it
    SAME_TARGET = 0.03  # flashes this near one another are the same target
    START_RADIUS = 0.06  # the first frame's tip is this near the start target at most (half a leg)
    REACHED = 0.05  # an executed leg that ends this near the next target reached it (the motion may
    # stop short of the centre once the leg is done); neighbouring targets are much farther apart
    LOW = 0.15  # the tip walks the route below this height
    MIN_BULGE = 0.01  # a leg whose mean distance off its chord is below this went round nothing

    @classmethod
    def from_spec(cls, ctx, spec, disabled):
        return cls(ctx) if procedure(spec, "stick_route") and "route" not in disabled else None

    def __init__(self, ctx):
        super().__init__(ctx)
        self.tips: list[np.ndarray] = []  # the tip's xyz in each demonstration frame
        self.places: list[np.ndarray] = []  # the targets seen lit (or stood on), in the order found
        self.pending: list[np.ndarray] = []
        self.path: list[np.ndarray] = []  # the targets the legs reach, the start first
        self.turns: list[float] = []
        self.demo_done = False

    def _place_of(self, xy, radius):
        d = [np.linalg.norm(xy - p) for p in self.places]
        return int(np.argmin(d)) if d and min(d) < radius else None

    def frame(self, frame, blobs):
        if not frame.get("demonstration"):
            if not self.demo_done:
                self._finish_demo()
            return
        self.tips.append(ee(frame))
        # a flash seen on two frames in a row at the same spot is a lit target; a speck of image
        # noise, or a disc half hidden by the moving arm, does not stand still for two frames
        flashes = [b.position[:2] for b in blobs if b.kind == "flash"]
        for f in self.pending:
            same = [q for q in flashes if np.linalg.norm(f - q) < 0.015]
            if (same or "gates" in self.ctx.disabled) and self._place_of(f, self.SAME_TARGET) is None:
                self.places.append(same[0] if same else f)
        self.pending = flashes

    def _finish_demo(self):
        self.demo_done = True
        if not self.tips:
            self.ctx.route.set_route([], gate=False, evidence="no demonstration frames")
            return
        first, last = self.tips[0][:2], self.tips[-1][:2]
        # the demonstration ends with the tip standing on its last target, whose flash may have been
        # seen on one frame only, or hidden by the arm
        if self._place_of(last, self.SAME_TARGET) is None:
            near = [f for f in self.pending if np.linalg.norm(f - last) < self.SAME_TARGET]
            self.places.append(near[0] if near else last)
        # the start target lights at the first step, and the tip may be a few centimetres on its way by
        # the first frame: the start is the lit target nearest that frame's tip, within half a leg
        if self._place_of(first, self.START_RADIUS) is None:  # the arm hid the start's flash
            self.places.append(first)
        here = self._place_of(first, self.START_RADIUS)
        self.path, self.turns, legs, since = [self.places[here]], [], [], 0
        for i, tip in enumerate(self.tips):
            if tip[2] >= self.LOW:
                continue
            reached = self._place_of(tip[:2], self.ARRIVAL)
            if reached is None or reached == here:
                continue
            a, b = self.places[here], self.places[reached]
            trace = np.array([t[:2] for t in self.tips[since : i + 1]])
            chord = b - a
            turn = float(np.mean(chord[0] * (trace[:, 1] - a[1]) - chord[1] * (trace[:, 0] - a[0])))
            side = "left" if b[1] > a[1] else "right"
            legs.append(f"route_{side}_{'clockwise' if turn > 0 else 'counterclockwise'}")
            self.turns.append(turn / max(1e-9, float(np.linalg.norm(chord))))
            self.path.append(b)
            here, since = reached, i
        lengths = [float(np.linalg.norm(b - a)) for a, b in zip(self.path, self.path[1:])]
        # every leg goes round something, and between neighbours: legs of unequal length mean a
        # target was missed (two legs read as one); a route that does not end where the tip ended
        # lost the legs to a target that was never seen lit
        ok = (
            bool(legs)
            and min(abs(t) for t in self.turns) > self.MIN_BULGE
            and max(lengths) < 1.5 * min(lengths)
            and np.linalg.norm(self.path[-1] - last) < self.SAME_TARGET
        )
        self.ctx.route.set_route(
            legs,
            gate=ok or "gates" in self.ctx.disabled,
            evidence=f"{len(self.places)} flashed targets, {len(legs)} legs in the tip's trace, "
            f"mean offsets {np.round(self.turns, 3).tolist()} m",
        )

    def executed(self, subgoal, frames):
        route = self.ctx.route
        if not subgoal.verb.startswith("route_") or not frames or route.next is None:
            return
        target = self.path[route.index + 1] if route.index + 1 < len(self.path) else None
        tip = ee(frames[-1])
        gate = target is not None and np.linalg.norm(tip[:2] - target) < self.REACHED and tip[2] < self.LOW
        route.advance(gate=gate or "gates" in self.ctx.disabled, evidence=f"tip at {np.round(tip, 3).tolist()}")

    def wants(self, proposal):
        return proposal.verb.startswith("route_")

    def read(self, proposal, view):
        nxt = self.ctx.route.next
        if nxt is None:
            self.ctx.trace.log("abstain", module=self.name, reason="no verified route leg left")
            return None
        return Subgoal(nxt, DEFAULT_PHRASES[nxt])

    def snapshot(self):
        return RouteState(list(self.ctx.route.route), self.ctx.route.index)

    def vector(self, state):
        return route_slots(state)
