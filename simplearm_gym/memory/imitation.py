"""State maintainers for imitated procedures with objects: how the demonstration handled a thing.

* :class:`InsertionModule`: which of several look-alike two-coloured objects the demonstration
  grasped, by which end (the ends differ in colour), and from which side it then pushed it into the
  receptacle.

Like every module it sees observations only: detections of the front view, proprioception
(``ee_pose``, ``gripper``), the demonstration flag of a frame, and the proposals it is asked about.
"""

from __future__ import annotations

import re
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..subgoal import Subgoal
from .modules import GripWatch, Module, ee, holding, procedure, relation
from .perception import hue_distance, nearest
from .reference import _hidden
from .registry import memory_module
from .stores import VERIFIED

UNDER_FINGERS = 0.035  # the end the fingers closed on lies this close (horizontally) to the hand
SAME_HUE = 12  # an end seen now has the remembered end's colour within this hue distance
SIBLING_REACH = 0.08  # the other end of the same object lies this close to an end's centre
LIFTED_Z = 0.15  # the grasped object has been carried off the table once the hand is this high
LOW_Z = 0.10  # below this, a hand carrying the object is at the receptacle's height
#: the approach into the receptacle runs at least this far along it: a slide into a tube runs several
#: centimetres (about 9 in RoboMME's peg-insertion videos), a placement without one moves the hand a centimetre or two
MIN_SLIDE = 0.04
#: frames of end detections kept while the fingers are open: the hand over an end hides it (and the
#: detector leaves out what lies beside the fingers) for the whole of a slow descent, not just its end
RECENT_FRAMES = 120


@dataclass(frozen=True)
class InsertionState:
    grasped_end_xy: np.ndarray | None  # where the end the demonstration grasped lies (world xy)
    grasped_end_hue: float | None
    insertion_side: str | None  # left | right


@memory_module(order=54)
class InsertionModule(Module):
    """The demonstration's grasp (which end of which object) and insertion side.

    * the grasp: when the fingers close in a demonstration frame, the end detection nearest to the
      hand, in the latest frame before they closed that shows one under them (the hand hides it
      as it comes down, and afterwards), is the grasped end; its place and its colour are kept.
      The objects are put back where they were after the video, and the place is what tells
      look-alikes apart; the colour tells the ends apart;
    * the side: the last stretch the demonstration's hand spends low while carrying the object
      (after lifting it) is the approach: it comes down away from the receptacle and slides in;
      the side it came from is the sign of the y of the earlier of that stretch's two farthest-apart
      points relative to the later one (+y = left);
    * reads: a pick proposal is pointed at the remembered end, found again in the current view (its
      colour, near its place); an insertion proposal gets the remembered side.
    """

    name = "insertion"
    mechanisms = ("binding", "gates", "grounding")
    kinds = ("peg",)
    State = InsertionState

    @classmethod
    def from_spec(cls, ctx, spec, disabled):
        wanted = procedure(spec, "insertion") and relation(spec, disabled, "handled_in_demo") is not None
        return cls(ctx) if wanted else None

    def __init__(self, ctx):
        super().__init__(ctx)
        self.grip = GripWatch()
        self.recent: deque = deque(maxlen=RECENT_FRAMES)  # end detections of the last open-finger frames
        self.end_xy: np.ndarray | None = None
        self.end_hue: float | None = None
        self.lifted = False
        self.low_path: list[np.ndarray] = []  # hand xy while carrying low in the demonstration
        self.side: str | None = None

    # ------------------------------------------------------------------ maintain
    def frame(self, frame, blobs):
        ends = [b for b in blobs if b.kind == "peg"]
        hand = ee(frame)
        event = self.grip.update(frame)
        if not frame.get("demonstration"):
            if self.side is None and self.low_path:
                self._conclude_side()
            return
        if event == "grasp" and self.end_xy is None:
            self._see_grasp(hand, ends)
        elif self.grip.was_holding and self.end_xy is not None:
            if hand[2] > LIFTED_Z:
                self.lifted = True
            if self.lifted and hand[2] < LOW_Z:
                self.low_path.append(hand[:2].copy())
            elif hand[2] >= LOW_Z:  # up again: the approach is the last stretch spent low
                self.low_path = []
        if not self.grip.was_holding:
            self.recent.append(ends)

    def _see_grasp(self, hand, ends):
        for seen in reversed([*self.recent, ends]):  # latest first: the fingers right above it
            blob = nearest(seen, hand, "peg", UNDER_FINGERS)
            if blob is not None:
                self.end_xy, self.end_hue = blob.position[:2].copy(), float(blob.anchor[0])
                self.ctx.entities.write(
                    "grasped_end",
                    "handled_in_demo",
                    gate=True,
                    status=VERIFIED,
                    evidence="the demonstration closed the gripper on it",
                    position=np.r_[self.end_xy, 0.01],
                    hue=self.end_hue,
                )
                return
        self.ctx.entities.write(
            "grasped_end", "handled_in_demo", gate=False, evidence="the fingers closed where no end was seen"
        )

    def _conclude_side(self):
        # the slide: the two points of the low stretch farthest apart, in the order the hand passed
        # them (the hand may draw back a little at the end, so the last point need not be one)
        path = np.asarray(self.low_path)
        gaps = np.linalg.norm(path[:, None] - path[None], axis=-1)
        a, b = sorted(np.unravel_index(int(np.argmax(gaps)), gaps.shape))
        start, end = path[a], path[b]
        slide = float(gaps[a, b])
        ok = slide >= MIN_SLIDE or "gates" in self.ctx.disabled
        side = "left" if start[1] > end[1] else "right"
        self.ctx.entities.write(
            "insertion_side",
            "inserted_from",
            gate=ok,
            evidence=f"the carried object slid {slide * 100:.0f} cm in from the {side}",
            status=VERIFIED,
            side=side,
        )
        if ok:
            self.side = side
        self.low_path = []

    # ------------------------------------------------------------------ access
    def wants(self, proposal):
        return proposal.verb == "pick" or proposal.verb.startswith("insert_")

    def read(self, proposal, view):
        if proposal.verb == "pick":
            return self._read_pick(proposal, view)
        if self.side is None:
            self.ctx.trace.log("abstain", module=self.name, reason="the side of the insertion was not seen")
            return None
        verb = f"insert_{self.side}"
        phrase = re.sub(r"\b(left|right)\b", self.side, proposal.phrase)
        if self.side not in phrase:
            phrase = f"insert it from the {self.side} side" + (" at <>" if proposal.points else "")
        return Subgoal(verb, phrase, proposal.points)

    def _match(self, view):
        """The remembered end in the current view: an end of its colour near its place."""
        same = [b for b in view if b.kind == "peg" and hue_distance(b.anchor[0], self.end_hue) <= SAME_HUE]
        return nearest(same, self.end_xy, "peg", 0.04)

    def _read_pick(self, proposal, view):
        if holding(self.ctx.current):
            return None
        if self.end_xy is None:
            self.ctx.trace.log("abstain", module=self.name, reason="the demonstration's grasp was not seen")
            return None
        blob = self._match(view) if "grounding" not in self.ctx.disabled else None
        if blob is not None:
            px, xy = blob.pixel, blob.position[:2]
        elif "grounding" in self.ctx.disabled or _hidden(self.ctx, self.end_xy, 0.01):
            px, xy = self.ctx.camera.project(np.r_[self.end_xy, 0.01]), self.end_xy
        else:
            self.ctx.trace.log("abstain", module=self.name, reason="the remembered end is not in view")
            return None
        word = self._near_or_far(view, xy)
        phrase = proposal.phrase
        if word is not None and re.search(r"\b(near|far)\b", phrase):
            phrase = re.sub(r"\b(near|far)\b", word, phrase)
        if "<>" not in phrase:
            phrase += " at <>"
        return Subgoal("pick", phrase, (px,))

    def _near_or_far(self, view, xy) -> str | None:
        """Near when the end is closer to the robot base (smaller x) than the object's other end."""
        others = [b for b in view if b.kind == "peg" and hue_distance(b.anchor[0], self.end_hue) > SAME_HUE]
        sibling = nearest(others, xy, "peg", SIBLING_REACH)
        if sibling is None:
            return None
        return "near" if xy[0] < sibling.position[0] else "far"

    def snapshot(self):
        return InsertionState(self.end_xy, self.end_hue, self.side)
