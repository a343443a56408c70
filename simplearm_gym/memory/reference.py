"""State maintainers for object references: which object the history singled out.

* :class:`MarkModule`: objects that carried a transient mark (a highlight disc under them), kept as
  entity-mark relations after the mark is gone, with a counter of those picked up since.
* :class:`HandledModule`: the object the demonstration handled, followed through the swaps that
  come after it among look-alikes, with a counter of the agent's own repetitions.
* :class:`PlacementModule`: the sequence of places the demonstration set an object down on, and
  where a button press fell in it, with the places followed through later moves; it resolves an
  ordinal ("the second target it was placed on") or an event-relative reference ("the target right
  before the button was pressed").

Like every module they see observations only: detections, proprioception, the demonstration flag
of a frame, and the subgoals that were executed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..subgoal import Subgoal
from .modules import GripWatch, Module, ORD, button_press, counter, ee, holding, procedure, relation, remember_buttons
from .perception import nearest
from .registry import memory_module
from .stores import VERIFIED

LIFTED_Z = 0.04  # a held cube counts as picked up once the hand has lifted it 2 cm
HIDDEN_Z = 0.08  # a place whose pixel shows something this high is hidden by the arm


class BlobTracker:
    """Identities of look-alike objects from frame to frame.

    Each track is predicted at constant velocity (on the table and in the image) and takes the
    nearest unclaimed detection of its colour within ``gate`` (nearest pairs first), and moves to it
    unless it is much smaller than the track has been seen (only a part shows).  A detection
    that two tracks' predicted pixels both fall in is two objects run together in the image, so it is
    nobody's.  A track left without a detection coasts on its velocity for a few frames and then
    stays put (the arm hides it); tracks left over have the first claim on a detection that turns up
    unexplained within ``recover``.  One held in the gripper follows the hand.  Detections far from every track
    start new tracks.
    """

    COAST = 6
    PARTIAL = 0.6  # a detection smaller than this share of the largest seen of the track is a part view
    MERGED = 1.5  # one this much larger is the track and a neighbour run together

    def __init__(self, gate: float = 0.05, spawn: float = 0.05, recover: float = 0.15, camera=None):
        self.gate, self.spawn, self.recover = gate, spawn, recover
        self.origin = None if camera is None else np.asarray(camera.origin, dtype=np.float64)
        self.xy: dict[int, np.ndarray] = {}
        self.vel: dict[int, np.ndarray] = {}
        self.px: dict[int, np.ndarray] = {}
        self.pvel: dict[int, np.ndarray] = {}
        self.color: dict[int, str | None] = {}
        self.area: dict[int, float] = {}
        self.missed: dict[int, int] = {}
        self.held: int | None = None
        self._next = 0

    def size(self, blob) -> float:
        """A detection's area as it would be at 1 m from the camera (far objects look smaller)."""
        if self.origin is None:
            return float(blob.area)
        return float(blob.area) * float(np.sum((blob.position - self.origin) ** 2))

    def _shared(self, blob, ids, guess_px) -> bool:
        y0, x0, y1, x1 = blob.bbox
        inside = [
            i
            for i in ids
            if self.color[i] == blob.color and y0 - 2 <= guess_px[i][0] <= y1 + 2 and x0 - 2 <= guess_px[i][1] <= x1 + 2
        ]
        return len(inside) >= 2

    def _claim(self, ids, blobs, guess, gate, used_t, used_b, shared) -> None:
        pairs = sorted(
            (float(np.linalg.norm(guess[i] - b.position[:2])), i, k)
            for i in ids
            for k, b in enumerate(blobs)
            if self.color[i] == b.color
        )
        for d, i, k in pairs:
            if d > gate or i in used_t or k in used_b or k in shared:
                continue
            used_t.add(i)
            used_b.add(k)
            self.missed[i] = 0
            size = self.size(blobs[k])
            if size > self.MERGED * self.area[i]:
                continue  # it and a neighbour run together in the image: the centroid is neither's
            self.area[i] = max(self.area[i], size)
            if size < self.PARTIAL * self.area[i]:
                continue  # a part of it shows (the arm or a cube covers the rest): its centre is not there
            new, new_px = blobs[k].position[:2].copy(), np.asarray(blobs[k].centroid, dtype=np.float64)
            self.vel[i] = 0.5 * self.vel[i] + 0.5 * (new - self.xy[i])
            self.pvel[i] = 0.5 * self.pvel[i] + 0.5 * (new_px - self.px[i])
            self.xy[i], self.px[i] = new, new_px

    def update(self, blobs, hand: np.ndarray | None = None) -> None:
        if self.held is not None and hand is not None:  # what shows between the fingers is the held one
            blobs = [b for b in blobs if np.linalg.norm(b.position[:2] - hand[:2]) > 0.04]
        ids = [i for i in self.xy if i != self.held]
        guess = {i: self.xy[i] + self.vel[i] for i in ids}
        guess_px = {i: self.px[i] + self.pvel[i] for i in ids}
        shared = {k for k, b in enumerate(blobs) if self._shared(b, ids, guess_px)}
        used_t, used_b = set(), set()
        self._claim(ids, blobs, guess, self.gate, used_t, used_b, shared)
        # a track lost for a while has the first claim on what turns up unexplained, farther out the
        # longer it was gone; then the tracks that found nothing in this frame alone
        gone = [i for i in ids if i not in used_t and self.missed[i] > 0]
        self._claim(gone, blobs, guess, 2 * self.recover, used_t, used_b, shared)
        lost = [i for i in ids if i not in used_t]
        self._claim(lost, blobs, guess, self.recover, used_t, used_b, shared)
        for i in ids:
            if i in used_t:
                continue
            self.missed[i] += 1
            if self.missed[i] <= self.COAST:
                self.xy[i], self.px[i] = guess[i], guess_px[i]
            else:
                self.vel[i], self.pvel[i] = np.zeros(2), np.zeros(2)
        if self.held is not None and hand is not None:
            self.xy[self.held] = hand[:2].copy()
        for k, b in enumerate(blobs):
            if (
                k in used_b
                or k in shared
                or any(np.linalg.norm(b.position[:2] - p) < self.spawn for p in self.xy.values())
            ):
                continue
            i = self._next
            self.xy[i], self.vel[i] = b.position[:2].copy(), np.zeros(2)
            self.px[i], self.pvel[i] = np.asarray(b.centroid, dtype=np.float64), np.zeros(2)
            self.color[i], self.missed[i], self.area[i] = b.color, 0, self.size(b)
            self._next += 1

    def nearest(self, xy, max_dist: float = 0.04, color: str | None = None) -> int | None:
        best, best_d = None, max_dist
        for i, p in self.xy.items():
            d = float(np.linalg.norm(p - np.asarray(xy)[:2]))
            if d < best_d and (color is None or self.color[i] == color):
                best, best_d = i, d
        return best


def _hidden(ctx, xy, z: float = 0.02) -> bool:
    """Is the place hidden behind something well above it (the arm) in the current view?"""
    cam, cur = ctx.camera, ctx.current
    px = cam.project(np.r_[xy, z])
    if px is None:
        return False
    heights = cam.heights(cur["front_depth"])
    h, w = heights.shape[:2]
    return 0 <= px[0] < h and 0 <= px[1] < w and float(heights[px[0], px[1]]) > HIDDEN_Z


def _ground(ctx, view, xy, kind: str, color: str | None = None, z: float = 0.02, radius: float = 0.035):
    """The pixel of the object remembered at ``xy``: its detection in the current view, else its
    projected place when the arm hides it; None when it is visibly not there."""
    cands = [b for b in view if b.kind == kind and (color is None or b.color == color)]
    blob = nearest(cands, xy, kind, radius) if "grounding" not in ctx.disabled else None
    if blob is not None:
        return blob.pixel
    if "grounding" in ctx.disabled or _hidden(ctx, xy, z):
        if "grounding" not in ctx.disabled:
            ctx.trace.log("recovery", module="reference", reason="place hidden by the arm; using the memory")
        return ctx.camera.project(np.r_[xy, z])
    return None


# ------------------------------------------------------------------------------------------ marks
@dataclass(frozen=True)
class MarkState:
    marks: list  # the verified marks: colour, place (world xy), picked
    marks_picked: int
    highlight_phase: str  # before | shown | over


@memory_module(order=20)
class MarkModule(Module):
    """Cubes that stood on a highlight disc while it showed: a mark is written when the same cube is
    seen on a disc in two frames, and kept after the discs are gone; a pick of a marked cube counts
    once the hand lifts it, and where it is put back becomes the mark's place."""

    name = "marks"
    mechanisms = ("binding", "count", "gates", "grounding")
    kinds = ("cube", "target", "button")
    State = MarkState
    ON_DISC = 0.035  # a cube this close (horizontally) to a disc's centre stands on it
    GONE_AFTER = 3  # frames without any disc after which the highlights are over

    @classmethod
    def from_spec(cls, ctx, spec, disabled):
        c = counter(spec, "pick_marked")
        return cls(ctx, c) if c is not None and relation(spec, disabled, "highlighted") is not None else None

    def __init__(self, ctx, counter):
        super().__init__(ctx)
        self.press_when_done = counter.then == "press_button"
        self.marks: list[dict] = []  # color, xy, seen, picked
        self.buttons: list[np.ndarray] = []
        self.grip = GripWatch()
        self.recent: list = []
        self.in_hand: int | None = None
        self.lifted = False
        self.phase = "before"  # before | shown | over
        self._without = 0

    def frame(self, frame, blobs):
        remember_buttons(self.buttons, blobs)
        cubes = [b for b in blobs if b.kind == "cube"]
        discs = [b for b in blobs if b.kind == "target" and b.area >= 40]
        if discs:
            self.phase, self._without = "shown", 0
        elif self.phase == "shown":
            self._without += 1
            if self._without >= self.GONE_AFTER:
                self.phase = "over"
                self.ctx.trace.log("write", store="entity", key="highlights", evidence="no disc in view any more")
        for d in discs:
            on = nearest(cubes, d.position, "cube", self.ON_DISC)
            if on is not None:
                self._see_mark(on)
        self._grip(frame, cubes)
        self.recent = cubes

    def _see_mark(self, cube):
        for k, m in enumerate(self.marks):
            if m["color"] == cube.color and np.linalg.norm(m["xy"] - cube.position[:2]) < 0.03:
                m["seen"] += 1
                m["xy"] = cube.position[:2].copy()
                if m["seen"] == 2 or (m["seen"] == 1 and "gates" in self.ctx.disabled):
                    self.ctx.entities.write(
                        f"mark:{k}",
                        "highlighted",
                        gate=True,
                        evidence="on a disc in two frames",
                        status=VERIFIED,
                        position=np.r_[m["xy"], 0.02],
                    )
                return
        self.marks.append({"color": cube.color, "xy": cube.position[:2].copy(), "seen": 1, "picked": False})
        if "gates" in self.ctx.disabled:
            self._see_mark(cube)

    def verified(self) -> list[int]:
        need = 1 if "gates" in self.ctx.disabled else 2
        return [k for k, m in enumerate(self.marks) if m["seen"] >= need]

    def _grip(self, frame, cubes):
        event, hand = self.grip.update(frame), ee(frame)
        if event == "grasp":  # the mark right under the closing fingers, unless a cube of another colour is there
            pool = self.recent or cubes  # where the cubes lay before the fingers closed
            took = nearest(pool, hand, "cube", 0.04)
            near = sorted((float(np.linalg.norm(self.marks[k]["xy"] - hand[:2])), k) for k in self.verified())
            k = near[0][1] if near and near[0][0] < 0.035 else None
            self.in_hand = k if k is not None and (took is None or took.color == self.marks[k]["color"]) else None
            self.lifted = False
        elif event == "release":
            if self.in_hand is not None:  # put back: the mark moves with it
                self.marks[self.in_hand]["xy"] = hand[:2].copy()
            self.in_hand = None
        elif self.grip.was_holding and not self.lifted and hand[2] > LIFTED_Z:
            self.lifted = True
            k = self.in_hand
            ok = k is not None and not self.marks[k]["picked"] and "count" not in self.ctx.disabled
            if self.ctx.progress.add(
                "pick_marked",
                gate=ok,
                evidence="lifted a marked cube" if k is not None else "lifted a cube with no mark",
            ):
                self.marks[k]["picked"] = True

    def wants(self, proposal):
        return proposal.verb in ("pick", "press", "wait")

    def read(self, proposal, view):
        if holding(self.ctx.current):
            return None
        marks = self.verified()
        left = [k for k in marks if not self.marks[k]["picked"]]
        if not marks:
            if self.phase == "before" and proposal.verb in ("pick", "wait"):
                return Subgoal("wait", "remain static")  # nothing marked yet: a pick now is a guess
            self.ctx.trace.log("abstain", module=self.name, reason="no mark verified")
            return None
        if not left:
            if self.press_when_done:
                return (
                    proposal
                    if proposal.verb == "press"
                    else button_press(self.ctx, self.buttons, view, "press the button at <> again to stop", self.name)
                )
            return proposal
        m = self.marks[left[0]]
        px = _ground(self.ctx, view, m["xy"], "cube", m["color"])
        if px is None:
            self.ctx.trace.log("abstain", module=self.name, reason=f"the marked {m['color']} cube is not in view")
            return None
        word = "" if len(marks) == 1 else f"{ORD[min(len(marks) - len(left) + 1, 10)]} "
        return Subgoal("pick", f"pick up the {word}highlighted cube at <>, which is {m['color']}", (px,))

    def snapshot(self):
        marks = [{key: self.marks[k][key] for key in ("color", "xy", "picked")} for k in self.verified()]
        return MarkState(marks, sum(m["picked"] for m in marks), self.phase)


# ------------------------------------------------------------------------------------------ handled object
@dataclass(frozen=True)
class HandledState:
    handled_xy: np.ndarray | None  # where the cube the demonstration picked is now (world xy)
    repicks: int
    target: int | None


@memory_module(order=30)
class HandledModule(Module):
    """The cube the demonstration picked up, followed through the swaps among look-alikes that come
    after, and how many times the agent has picked it up and put it down again since."""

    name = "handled"
    mechanisms = ("binding", "count", "flow", "grounding")
    kinds = ("cube", "button")
    State = HandledState

    @classmethod
    def from_spec(cls, ctx, spec, disabled):
        c, rel = counter(spec, "repick"), relation(spec, disabled, "handled_in_demo")
        return cls(ctx, c, rel) if c is not None and rel is not None else None

    def __init__(self, ctx, counter, relation):
        super().__init__(ctx)
        self.target = counter.target or 1
        self.tracker = BlobTracker(gate=0.045, spawn=0.03, recover=0.06, camera=ctx.camera)
        self.buttons: list[np.ndarray] = []
        self.grip = GripWatch()
        self.handled: int | None = None  # the track the demonstration picked up
        self.in_hand: int | None = None
        self.lifted = False
        self.track_motion = relation.track_motion and "flow" not in ctx.disabled

    def frame(self, frame, blobs):
        remember_buttons(self.buttons, blobs)
        hand = ee(frame)
        cubes = [b for b in blobs if b.kind == "cube"]
        event = self.grip.update(frame)
        if event == "grasp":
            self.in_hand = self.tracker.nearest(hand, 0.04)
            self.tracker.held = self.in_hand
            self.lifted = False
            if frame.get("demonstration") and self.in_hand is not None:
                self.ctx.entities.write(
                    "handled",
                    "handled_in_demo",
                    gate=True,
                    status=VERIFIED,
                    evidence="the demonstration closed the gripper on it",
                    bearer=self.in_hand,
                    position=np.r_[self.tracker.xy[self.in_hand], 0.02],
                )
                self.handled = self.in_hand
        elif event == "release":
            self.tracker.held = None
            if self.in_hand is not None and not frame.get("demonstration") and self.lifted:
                ok = self.in_hand == self.handled and "count" not in self.ctx.disabled
                self.ctx.progress.add(
                    "repick",
                    gate=ok,
                    evidence="put the demonstrated cube down again"
                    if ok
                    else "put down a cube that was not the demonstrated one",
                )
            self.in_hand = None
        elif self.grip.was_holding and hand[2] > LIFTED_Z:
            self.lifted = True
        if self.track_motion or self.handled is None or not frame.get("demonstration"):
            self.tracker.update(cubes, hand)
        else:  # no tracking: identities are taken as fixed places
            self.tracker.update([], hand)

    @property
    def cycles(self) -> int:
        return self.ctx.progress.count("repick")

    def wants(self, proposal):
        return proposal.verb in ("pick", "press", "put_down", "wait")

    def read(self, proposal, view):
        if holding(self.ctx.current):
            return Subgoal("put_down", "put it down")
        if self.cycles >= self.target:
            return (
                proposal
                if proposal.verb == "press"
                else button_press(self.ctx, self.buttons, view, "press the button at <> to finish", self.name)
            )
        if self.handled is None:
            self.ctx.trace.log("abstain", module=self.name, reason="the demonstration's cube was not identified")
            return None
        xy = self.tracker.xy[self.handled]
        px = _ground(self.ctx, view, xy, "cube", self.tracker.color[self.handled])
        if px is None:
            self.ctx.trace.log(
                "abstain", module=self.name, reason="the demonstrated cube is not where it was followed to"
            )
            return None
        return Subgoal("pick", f"pick up the correct cube at <> for the {ORD[min(self.cycles + 1, 10)]} time", (px,))

    def snapshot(self):
        return HandledState(None if self.handled is None else self.tracker.xy[self.handled], self.cycles, self.target)


# ------------------------------------------------------------------------------------------ placements
@dataclass(frozen=True)
class PlacementState:
    placements: int
    press_after: list  # how many placements came before each press
    answer_xy: np.ndarray | None  # the place asked for (world xy), once known
    sequence_xy: list  # the places set on, in order


@memory_module(order=52)
class PlacementModule(Module):
    """Where the demonstration set the cube down, in order, and when it pressed the button.

    A placement is the hand letting go low over a target; a press is the closed, empty gripper going
    down to a button's height.  The targets are followed as tracks (they look alike and may swap
    places later), so the answer is a track, grounded in the current view when it is asked for."""

    name = "placements"
    mechanisms = ("binding", "flow", "grounding")
    kinds = ("cube", "target", "button")
    State = PlacementState
    PRESS_Z = 0.045

    @classmethod
    def from_spec(cls, ctx, spec, disabled):
        p, rel = procedure(spec, "placement_sequence"), relation(spec, disabled, "placed_on")
        return cls(ctx, p, rel) if p is not None and rel is not None else None

    def __init__(self, ctx, procedure, relation):
        super().__init__(ctx)
        self.ordinal = procedure.ordinal
        self.anchor_relative = procedure.relative if procedure.anchor == "button_press" else ""
        self.color = relation.colors[0] if relation.colors else None
        self.tracker = BlobTracker(gate=0.05, spawn=0.05, camera=ctx.camera)
        self.buttons: list[np.ndarray] = []
        self.grip = GripWatch()
        self.sequence: list[int] = []  # target tracks, in the order the cube was set on them
        self.presses: list[int] = []  # how many placements came before each press
        self._pressing = False

    def frame(self, frame, blobs):
        remember_buttons(self.buttons, blobs)
        hand = ee(frame)
        targets = [b for b in blobs if b.kind == "target" and b.area >= 20]
        if "flow" in self.ctx.disabled and self.tracker.xy:
            targets = []  # no tracking: the places stay where they were first seen
        self.tracker.update(targets)
        if not frame.get("demonstration"):
            return
        event = self.grip.update(frame)
        if event == "release" and hand[2] < 0.12:
            where = self.tracker.nearest(hand, 0.06)
            if self.ctx.progress.add(
                "placement",
                gate=where is not None,
                evidence="let go over a target" if where is not None else "let go off the targets",
                value=where,
            ):
                self.sequence.append(where)
        low = hand[2] < self.PRESS_Z and not holding(frame)
        near = any(np.linalg.norm(hand[:2] - b) < 0.04 for b in self.buttons)
        if low and near and not self._pressing:
            self._pressing = True
            self.ctx.progress.add(
                "button_press", gate=True, evidence="the empty gripper went down on a button", value=len(self.sequence)
            )
            self.presses.append(len(self.sequence))
        elif hand[2] > self.PRESS_Z + 0.02:
            self._pressing = False

    def answer(self) -> int | None:
        """The track asked for: the k-th placement, or the one right before or after the press."""
        seq = self.sequence
        if self.ordinal is not None:
            k = self.ordinal - 1 if self.ordinal > 0 else len(seq) - 1
            return seq[k] if 0 <= k < len(seq) else None
        if self.anchor_relative and self.presses:
            n = self.presses[0]
            k = n - 1 if self.anchor_relative == "before" else n
            return seq[k] if 0 <= k < len(seq) else None
        return None

    def wants(self, proposal):
        return proposal.verb in ("place", "move_to", "put_down")

    def read(self, proposal, view):
        if not holding(self.ctx.current):
            return None
        track = self.answer()
        if track is None:
            self.ctx.trace.log("abstain", module=self.name, reason="the placement asked for was not seen")
            return None
        xy = self.tracker.xy[track]
        px = _ground(self.ctx, view, xy, "target", z=0.0, radius=0.04)
        if px is not None and "grounding" not in self.ctx.disabled:
            # a target seen there: point at the followed centre (two targets side by side in the
            # image make one detection, whose centroid lies between them)
            px = self.ctx.camera.project(np.r_[xy, 0.0])
        if px is None:
            self.ctx.trace.log("abstain", module=self.name, reason="the remembered target is not in view")
            return None
        return Subgoal("place", "place the cube onto the correct target at <>", (px,))

    def snapshot(self):
        track = self.answer()
        return PlacementState(
            len(self.sequence),
            list(self.presses),
            None if track is None else self.tracker.xy[track],
            [self.tracker.xy[t] for t in self.sequence],
        )
