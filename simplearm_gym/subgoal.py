"""The grounded subgoal: a verb, a phrase, and optional (y, x) pixel points.

A subgoal's text follows RoboMME's grounded subgoals, ``"pick up the container at <143, 97> that
hides the red cube"``.  :class:`Subgoal` keeps the phrase with a ``<>`` slot where each point goes,
so :func:`parse_subgoal` and :meth:`Subgoal.text` round-trip exactly.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

#: Every verb of the sixteen tasks, in a fixed order: the id is the index (``obs["subgoal_verb"]``).
VERBS: tuple[str, ...] = (
    "none",  # no proposal (e.g. after the task is done)
    "wait",  # remain static for a while
    "pick",  # pick up the object at the point
    "place",  # place the held object onto the point
    "put_down",  # put the held object down where it is
    "press",  # press the button at the point
    "move_to",  # carry the held object to the top of the point
    "move_forward",
    "move_backward",
    "move_left",
    "move_right",
    "move_forward_left",
    "move_forward_right",
    "move_backward_left",
    "move_backward_right",
    "hook",  # hook the cube to the target with the held peg
    "push",  # close the gripper and push the cube to the target
    "insert_left",
    "insert_right",
    "route_left_clockwise",
    "route_right_clockwise",
    "route_left_counterclockwise",
    "route_right_counterclockwise",
)
VERB_IDS: dict[str, int] = {v: i for i, v in enumerate(VERBS)}
#: Verbs whose execution needs a pixel point.
POINT_VERBS = frozenset({"pick", "place", "press", "move_to", "hook", "push"})
#: The phrase used when a subgoal is given only as a verb id and a point.
DEFAULT_PHRASES: dict[str, str] = {
    "none": "do nothing",
    "wait": "remain static",
    "pick": "pick up the object at <>",
    "place": "place the object onto the target at <>",
    "put_down": "put down the object",
    "press": "press the button at <>",
    "move_to": "move to the top of the target at <>",
    "hook": "hook the cube at <> to the target with the peg",
    "push": "close the gripper and push the cube at <> to the target",
    "insert_left": "insert the peg from the left side",
    "insert_right": "insert the peg from the right side",
    **{
        f"move_{d}": f"move {d.replace('_', '-')}"
        for d in (
            "forward",
            "backward",
            "left",
            "right",
            "forward_left",
            "forward_right",
            "backward_left",
            "backward_right",
        )
    },
    **{
        f"route_{s}_{r}": f"move to the nearest {s} target by circling around the stick {r}"
        for s in ("left", "right")
        for r in ("clockwise", "counterclockwise")
    },
}

SLOT = "<>"
_POINT_RE = re.compile(r"<\s*(-?\d+)\s*,\s*(-?\d+)\s*>")


@dataclass(frozen=True)
class Subgoal:
    """A grounded subgoal.

    Attributes:
        verb: one of :data:`VERBS`.
        phrase: the text with a ``<>`` slot for each point, e.g. ``"press the button at <>"``.
        points: the (y, x) pixel points (row, column of the front image) filling the slots.
    """

    verb: str
    phrase: str
    points: tuple[tuple[int, int], ...] = field(default=())

    def __post_init__(self):
        if self.verb not in VERB_IDS:
            raise ValueError(f"Subgoal.verb: unknown verb {self.verb!r}; accepted: {', '.join(VERBS)}")
        pts = tuple((int(p[0]), int(p[1])) for p in self.points)
        object.__setattr__(self, "points", pts)
        if pts and self.phrase.count(SLOT) != len(pts):
            raise ValueError(
                f"Subgoal.phrase {self.phrase!r} has {self.phrase.count(SLOT)} '<>' slots "
                f"but {len(pts)} points were given"
            )

    def point_outside(self, height: int, width: int) -> tuple[int, int] | None:
        """The first point that lies outside a ``height`` x ``width`` image, or None."""
        return next(((y, x) for y, x in self.points if not (0 <= y < height and 0 <= x < width)), None)

    @property
    def point(self) -> tuple[int, int] | None:
        """The first point, or None."""
        return self.points[0] if self.points else None

    @property
    def verb_id(self) -> int:
        return VERB_IDS[self.verb]

    def text(self) -> str:
        """The grounded text; with no points the slots (and a leading ' at') are dropped."""
        if not self.points:
            return re.sub(r"\s*(?:at\s+)?<>", "", self.phrase).strip()
        out = self.phrase
        for y, x in self.points:
            out = out.replace(SLOT, f"<{y}, {x}>", 1)
        return out

    def with_point(self, point: Sequence[int] | None, index: int = 0) -> "Subgoal":
        """A copy with point ``index`` replaced (or the points dropped when ``point`` is None)."""
        if point is None:
            return Subgoal(self.verb, self.phrase, ())
        pts = list(self.points) or [None] * max(1, self.phrase.count(SLOT))
        if SLOT not in self.phrase:
            return Subgoal(self.verb, self.phrase + " at <>", (tuple(point),))
        pts[index] = tuple(int(v) for v in point)
        pts = [p if p is not None else tuple(point) for p in pts]
        return Subgoal(self.verb, self.phrase, tuple(pts))

    def __str__(self) -> str:
        return self.text()

    def to_dict(self) -> dict[str, Any]:
        return {"verb": self.verb, "phrase": self.phrase, "points": [list(p) for p in self.points], "text": self.text()}


def infer_verb(text: str) -> str:
    """The verb a subgoal text expresses; raises ValueError when it names none."""
    t = " ".join(text.lower().replace("-", " - ").split()).replace(" - ", "-")
    if t in ("", "none", "do nothing", "all tasks completed"):
        return "none"
    if "circling" in t or "around the stick" in t:
        side = "left" if "left" in t.split("circling")[0] else "right"
        rot = "counterclockwise" if "counterclockwise" in t or "counter-clockwise" in t else "clockwise"
        return f"route_{side}_{rot}"
    if t.startswith(("remain static", "static", "wait", "stay")):
        return "wait"
    if t.startswith("press"):
        return "press"
    if "hook" in t:
        return "hook"
    if "push" in t:
        return "push"
    if t.startswith("insert"):
        return "insert_left" if "left" in t else "insert_right"
    if (
        t.startswith("move to the top of")
        or t.startswith("move it to the top of")
        or t.startswith("move to the")
        or t.startswith("carry")
    ):
        return "move_to"
    m = re.match(r"move\s+(forward|backward)?-?(left|right)?$", t.split(" at ")[0].strip())
    if m and (m.group(1) or m.group(2)):
        return "move_" + "_".join(g for g in m.groups() if g)
    table = (
        "on the table",
        "onto the table",
        "put it down",
        "put down",
        "put the cube down",
        "set it down",
        "drop the cube on the table",
    )
    if any(k in t for k in table) and not t.startswith(("pick", "grasp")):
        return "put_down"
    if t.startswith(("pick", "grasp", "lift")):
        return "pick"
    if t.startswith(("place", "put", "drop")):
        return "place"
    raise ValueError(f"subgoal text {text!r} names no known verb; accepted verbs: {', '.join(VERBS)}")


def parse_subgoal(text: str) -> Subgoal:
    """Parse a grounded subgoal text such as ``"press the button at <40, 121>"``."""
    if not isinstance(text, str):
        raise ValueError(f"subgoal text must be a str, got {type(text).__name__}")
    points = tuple((int(m.group(1)), int(m.group(2))) for m in _POINT_RE.finditer(text))
    phrase = _POINT_RE.sub(SLOT, text).strip()
    return Subgoal(infer_verb(_POINT_RE.sub("", text)), phrase, points)


def from_verb_point(verb: int | str, point: Sequence[int] | None) -> Subgoal:
    """A subgoal from a verb (id or name) and an optional point, with the verb's default phrase."""
    if isinstance(verb, (int, np.integer)):
        if not 0 <= int(verb) < len(VERBS):
            raise ValueError(
                f"action['verb']: verb id {int(verb)} out of range; accepted 0..{len(VERBS) - 1} "
                f"({', '.join(f'{i}={v}' for i, v in enumerate(VERBS))})"
            )
        verb = VERBS[int(verb)]
    if verb not in VERB_IDS:
        raise ValueError(f"action['verb']: unknown verb {verb!r}; accepted: {', '.join(VERBS)}")
    phrase = DEFAULT_PHRASES[verb]
    if point is None or SLOT not in phrase:
        return Subgoal(verb, phrase, ())
    return Subgoal(verb, phrase, (tuple(int(v) for v in point),) * phrase.count(SLOT))


def coerce_subgoal(action: Any, image_shape: tuple[int, int]) -> Subgoal:
    """Turn a subgoal action (Subgoal, text, or ``{"verb", "point"}`` dict) into a checked Subgoal.

    Raises ValueError naming the field and the accepted values when the action is malformed.
    """
    h, w = image_shape
    if isinstance(action, Subgoal):
        sg = action
    elif isinstance(action, str):
        sg = parse_subgoal(action)
    elif isinstance(action, Mapping):
        unknown = set(action) - {"verb", "point", "has_point"}
        if "verb" not in action or unknown:
            raise ValueError(
                "subgoal action dict must have keys 'verb' (int id or name) and 'point' ((y, x) ints)"
                + (f"; unknown keys {sorted(unknown)}" if unknown else "; 'verb' is missing")
            )
        verb = action["verb"]
        if isinstance(verb, np.ndarray):
            verb = verb.item()
        point = action.get("point")
        if point is not None:
            arr = np.asarray(point)
            if arr.shape != (2,) or not np.issubdtype(arr.dtype, np.number):
                raise ValueError(f"action['point'] must be two numbers (y, x); got {point!r}")
            point = (int(arr[0]), int(arr[1]))
        if "has_point" in action and not int(np.asarray(action["has_point"]).item()):
            point = None
        sg = from_verb_point(verb, point)
    else:
        raise ValueError(
            f"subgoal action of type {type(action).__name__} not accepted; accepted: a Subgoal, "
            "its text (e.g. 'press the button at <40, 121>'), or a dict {'verb': int, 'point': (y, x)}"
        )
    outside = sg.point_outside(h, w)
    if outside is not None:
        y, x = outside
        raise ValueError(
            f"action['point'] (y={y}, x={x}) lies outside the {h}x{w} front image; accepted: 0 <= y < {h}, 0 <= x < {w}"
        )
    if sg.verb in POINT_VERBS and not sg.points:
        raise ValueError(f"action['point']: verb {sg.verb!r} needs a (y, x) point; none was given")
    return sg
