"""PixelComposer: the honest memoryless composer, a callable ``obs -> Subgoal`` that sees only pixels.

It reads the instruction, the current front view (RGB, depth in metres, ``front_intrinsic``,
``front_extrinsic``), the proprioception (``ee_pose``, ``gripper``) and, on RoboMME, the offered
multi-choice commands ``obs["available_choices"]``; nothing else: no simulator state, no history, no
task name, no ``info``.  It is right about everything visible now and guesses among the visible
candidates wherever history decides, which is what :class:`~simplearm_gym.wrappers.memory.MemoryWrapper`
is there to fix: ``MemoryWrapper(env, adapter="robomme", composer=PixelComposer())``.

How a proposal is made:

1. **Offered actions**: ``obs["available_choices"]`` when present; on our own tasks (no choices in
   the observation), the RoboMME-style actions of the instruction's family (:data:`FAMILY_ACTIONS`,
   keyed by :func:`~simplearm_gym.memory.spec.compile_instruction`'s ``family``).
2. **Holding**, from the gripper opening alone (:func:`holds_object`): while an object is held only
   the releasing verbs are admissible, else only the acquiring ones.  A press is not admissible where
   the instruction tells of the video's press and asks for none (:data:`PRESS_NOT_ASKED`).
3. **Candidates**: a choice that takes a point is grounded on the perceived objects of the kind its
   action text names (:func:`slot_kinds`), detected in the current view; a choice whose object is
   nowhere in view is not admissible.
4. **A seeded draw** among the admissible (choice, candidate) options; the seed is
   ``(composer seed, CRC of the front image)``, so the same observation always gives the same
   proposal, from a long-lived composer or one created a moment ago.
5. The proposal's phrase is the choice's action text plus ``" at <>"`` for a point, so that
   :meth:`~simplearm_gym.wrappers.robomme.RoboMMEAdapter.to_command` maps it back to that choice.

Example (a camera 0.5 m above the table looking straight down, one grey container 6 cm tall):

    >>> import numpy as np
    >>> from simplearm_gym.control.pixel_composer import PixelComposer
    >>> K = np.array([[200.0, 0, 32], [0, 200.0, 32], [0, 0, 1]])
    >>> E = np.array([[0.0, 1, 0, 0], [1, 0, 0, 0], [0, 0, -1, 0.5]])  # world -> camera
    >>> rgb = np.full((64, 64, 3), (200, 110, 60), np.uint8)  # the orange table
    >>> depth = np.full((64, 64, 1), 0.5, np.float32)
    >>> rgb[20:44, 30:54], depth[20:44, 30:54] = 128, 0.44  # the container's grey roof
    >>> choices = ({"label": "a", "action": "pick up the container", "need_parameter": True},
    ...            {"label": "b", "action": "put down the container", "need_parameter": False})
    >>> obs = {"instruction": "pick up the container hiding the red cube", "front_rgb": rgb,
    ...        "front_depth": depth, "front_intrinsic": K, "front_extrinsic": E,
    ...        "ee_pose": np.array([0.0, 0, 0.4, 1, 0, 0, 0]), "gripper": np.array([0.08]),
    ...        "available_choices": choices}
    >>> PixelComposer()(obs).text()  # gripper open: nothing held, so pick, at the container
    'pick up the container at <31, 41>'
    >>> PixelComposer()({**obs, "gripper": np.array([0.04])}).text()  # half open: it holds one
    'put down the container'
"""

from __future__ import annotations

import re
import zlib
from dataclasses import dataclass
from typing import Mapping

import cv2
import numpy as np

from ..memory.perception import GREY_MAX_SAT, WORKSPACE, Blob, Camera, components, denoise, detect
from ..memory.spec import compile_instruction
from ..subgoal import POINT_VERBS, SLOT, Subgoal
from ..wrappers.robomme import choice_verb

#: Total finger opening (metres) of a fully open gripper: RoboMME's Panda (2 x 0.04) and ours.
GRIPPER_RANGE = 0.08
#: An opening strictly between these fractions of the range means the fingers closed on an object:
#: below 1 cm they closed on nothing (a press, or the stick, which reads 0 throughout), above 7.5 cm
#: they are open.  Held objects read 2 cm (a peg link) to 4 cm (a cube, a container's handle); the
#: same band as the memory's ``HOLD_WIDTH``, so that composer and memory agree on what is held.
HELD_OPENING_FRACTION = (0.125, 0.9375)

#: Verbs admissible while an object is held (they let go of it, or use it), and while none is.
RELEASING_VERBS = frozenset({"place", "put_down", "move_to", "insert_left", "insert_right", "hook"})
ACQUIRING_VERBS = frozenset(
    {"pick", "press", "push", "wait", "move_to"}
    | {
        f"move_{d}"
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
    }
    | {f"route_{s}_{r}" for s in ("left", "right") for r in ("clockwise", "counterclockwise")}
)
STATIC_ACTION = "remain static"
#: Families whose instruction tells of a button press in the video but asks for none: pressing is no
#: act of the task there (RoboMME still offers it), and a press that changes nothing in the view would
#: be drawn again from the same image for ever.
PRESS_NOT_ASKED = frozenset({"placement_sequence", "placement_button"})


def _actions(*texts: str) -> tuple[dict, ...]:
    """RoboMME-style choices; on our tasks a choice takes a point where our executor needs one (at the
    end of its text, or in the text's own ``<>`` slots)."""
    return tuple(
        {"label": chr(ord("a") + i), "action": text, "need_parameter": choice_verb(text) in POINT_VERBS}
        for i, text in enumerate(texts)
    )


_ROUTES = [
    f"move to the nearest {s} target by circling around the stick {r}"
    for r in ("clockwise", "counterclockwise")
    for s in ("left", "right")
]
#: The actions offered on our own tasks, by instruction family: RoboMME's own texts for its tasks of
#: that family.  Hook and push take the cube and the target, so their texts carry both slots.
FAMILY_ACTIONS: dict[str, tuple[dict, ...]] = {
    "unmask": _actions("press the button", "pick up the container", "put down the container"),
    "stop_cube": _actions("move to the top of the button to prepare", STATIC_ACTION, "press button to stop the cube"),
    "bin_fill": _actions("pick up the cube", "put it into the bin", "press the button"),
    "swing": _actions(
        "pick up the cube", "move to the top of the target", "put the cube on the table", "press the button"
    ),
    "pick_times": _actions("pick up the cube", "place the cube onto the target", "press the button to stop"),
    "highlight": _actions("press button", "pick up the highlighted cube", "place the cube onto the table"),
    "repick": _actions("pick up the cube", "put it down", "press the button to finish"),
    "placement_sequence": _actions("pick up the cube", "drop onto", "press the button"),
    "placement_button": _actions("pick up the cube", "drop onto", "press the button"),
    "insertion": _actions(
        "pick up the peg by grasping one end", "insert the peg from the right side", "insert the peg from the left side"
    ),
    "manner": _actions(
        "pick up the peg",
        "hook the cube at <> to the target at <> with the peg",
        "close the gripper and push the cube at <> to the target at <>",
        "pick up the cube",
        "place the cube onto the target",
    ),
    "grid_route": _actions(
        *(
            f"move {d}"
            for d in (
                "forward",
                "backward",
                "left",
                "right",
                "forward-left",
                "forward-right",
                "backward-left",
                "backward-right",
            )
        )
    ),
    "stick_route": _actions(*_ROUTES),
}

#: Object words of action texts -> what is detected for them ("fixture": a bin, board or box).
OBJECT_WORDS = {
    "container": "container",
    "cup": "container",
    "bowl": "container",
    "lid": "container",
    "cover": "container",
    "cube": "cube",
    "block": "cube",
    "peg": "peg",
    "target": "target",
    "goal": "target",
    "button": "button",
    "bin": "fixture",
    "board": "fixture",
    "hole": "fixture",
    "box": "fixture",
}
#: The point's object when the text names none ("drop onto").
DEFAULT_KIND = {
    "pick": "cube",
    "place": "target",
    "move_to": "target",
    "press": "button",
    "push": "cube",
    "hook": "cube",
}
_DETECTED_KINDS = {
    "container": ("container",),
    "cube": ("cube",),
    "peg": ("peg",),
    "target": ("target", "flash"),
    "button": ("button",),
}
#: A bin, board or box: tinted (not grey, not a cube's or peg's saturated colour), 3-10 cm tall, large.
FIXTURE_HEIGHT = (0.03, 0.10)
FIXTURE_MIN_AREA = 120
SAME_OBJECT = 0.03  # metres: two detections this close (a target's rings and its disc) are one candidate
_WORD = re.compile(r"[a-z]+")


def holds_object(gripper) -> bool:
    """Whether the gripper opening (total, metres) says an object is held.  The stick reads 0: it
    holds nothing, and the acquiring verbs cover every action it has (moves and routes)."""
    opening = float(np.asarray(gripper, dtype=np.float64).reshape(-1)[0])
    lo, hi = HELD_OPENING_FRACTION
    return lo * GRIPPER_RANGE < opening < hi * GRIPPER_RANGE


def admissible_verbs(holding: bool) -> frozenset[str]:
    return RELEASING_VERBS if holding else ACQUIRING_VERBS


def slot_kinds(action: str, verb: str | None, need_parameter: bool) -> tuple[str | None, ...]:
    """The kind of object each point of a choice designates.

    A text with its own ``<>`` slots: the object word right before each slot.  Otherwise one point
    (when the choice takes one): the destination (the last object word) for ``place`` and
    ``move_to``, the object acted on (the first) for the other verbs.  None: any object in view.
    """
    text = action.lower()
    if SLOT in text:
        kinds = []
        for before in text.split(SLOT)[:-1]:
            named = [OBJECT_WORDS[w] for w in _WORD.findall(before) if w in OBJECT_WORDS]
            kinds.append(named[-1] if named else DEFAULT_KIND.get(verb))
        return tuple(kinds)
    if not need_parameter:
        return ()
    named = [OBJECT_WORDS[w] for w in _WORD.findall(text) if w in OBJECT_WORDS]
    if named:
        return (named[-1] if verb in ("place", "move_to") else named[0],)
    return (DEFAULT_KIND.get(verb),)


def instruction_colors(instruction: str) -> tuple[str, ...]:
    """The cube colours the instruction names, as its compiled specification reads them."""
    spec = compile_instruction(instruction)
    colors = [c for r in spec.relations for c in r.colors]
    colors += [c for counter in spec.counters for c, _ in counter.per_color]
    return tuple(dict.fromkeys(colors))


def detect_fixtures(rgb: np.ndarray, depth: np.ndarray, camera: Camera) -> list[Blob]:
    """Bins, boards and boxes: large tinted regions 3-10 cm above the table (their centroid falls in
    a bin's hole, where a cube is let go)."""
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)
    height = camera.heights(depth)
    sat = hsv[..., 1]
    # tinted (not the robot's grey) and taller than cubes and pegs lying on the table
    mask = (sat > GREY_MAX_SAT) & (height > FIXTURE_HEIGHT[0]) & (height < FIXTURE_HEIGHT[1])
    mask = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8)) > 0
    labels, comps = components(mask, FIXTURE_MIN_AREA)
    points = camera.points(depth)
    (xlo, xhi), (ylo, yhi) = WORKSPACE
    out = []
    for i, st, c in comps:
        x0, y0, w, h, area = (int(v) for v in st)
        pos = np.median(points[labels == i], axis=0).astype(np.float64)
        if xlo <= pos[0] <= xhi and ylo <= pos[1] <= yhi:
            out.append(Blob("fixture", None, (float(c[1]), float(c[0])), (y0, x0, y0 + h, x0 + w), area, pos))
    return out


@dataclass(frozen=True)
class Option:
    """One admissible proposal: an offered choice and the pixels its points go to."""

    choice: Mapping
    verb: str
    points: tuple[tuple[int, int], ...] = ()

    def subgoal(self) -> Subgoal:
        phrase = self.choice["action"]
        if self.points and SLOT not in phrase:
            phrase = f"{phrase} at {SLOT}"
        return Subgoal(self.verb, phrase, self.points)


class PixelComposer:
    """Memoryless composer over pixels and proprioception: ``PixelComposer(seed)(obs) -> Subgoal``.

    Args:
        seed: the composer seed; the draw is seeded by it and the current front image.
    """

    name = "pixel"

    def __init__(self, seed: int = 0):
        self.seed = int(seed)

    # ------------------------------------------------------------------ what is offered and seen
    @staticmethod
    def offered(obs: Mapping) -> tuple[dict, ...]:
        """The offered choices: RoboMME's, else our table's for the instruction's family."""
        choices = obs.get("available_choices")
        if choices:
            return tuple(choices)
        return FAMILY_ACTIONS.get(compile_instruction(obs["instruction"]).family, ())

    @staticmethod
    def perceive(obs: Mapping, kinds) -> dict[str, list[Blob]]:
        """The current view's objects of each kind asked for (the gripper's own fingers excluded)."""
        camera = Camera(obs["front_intrinsic"], obs["front_extrinsic"])
        rgb, depth = denoise(np.asarray(obs["front_rgb"])), np.asarray(obs["front_depth"], dtype=np.float32)
        ee = np.asarray(obs["ee_pose"], dtype=np.float64)[:3]
        every = None in kinds  # a point whose object the text does not name: any object in view
        wanted = {k for kind, own in _DETECTED_KINDS.items() if every or kind in kinds for k in own}
        if "cube" in wanted:  # a cube the arm half hides reads as a low block of no known colour
            wanted |= {"block", "button"}
        blobs = detect(rgb, depth, camera, kinds=tuple(sorted(wanted)), exclude=ee) if wanted else []
        if every or "fixture" in kinds:
            blobs += detect_fixtures(rgb, depth, camera)
        seen: dict[str, list[Blob]] = {}
        for kind in kinds:
            own = None if kind is None else _DETECTED_KINDS.get(kind, (kind,))
            chosen: list[Blob] = []
            for b in blobs:
                if (own is None or b.kind in own) and all(
                    np.linalg.norm(b.position[:2] - c.position[:2]) >= SAME_OBJECT for c in chosen
                ):
                    chosen.append(b)
            seen[kind] = chosen
        named = set(instruction_colors(obs["instruction"])) if "cube" in seen else set()
        if named:  # only cubes of a colour the instruction names: picking another fails the task;
            # with none in view, a low block that is neither a seen cube nor a button (the named
            # one, half hidden by the arm)
            of_named = [b for b in seen["cube"] if b.color in named]
            known = [b.position[:2] for b in blobs if b.kind in ("cube", "button")]
            hidden = [
                b
                for b in blobs
                if b.kind == "block" and all(np.linalg.norm(b.position[:2] - k) >= SAME_OBJECT for k in known)
            ]
            seen["cube"] = of_named or hidden
        return seen

    def options(self, obs: Mapping) -> list[Option]:
        """Every admissible (choice, points) option for this observation, in a fixed order."""
        allowed = admissible_verbs(holds_object(obs["gripper"]))
        if compile_instruction(obs["instruction"]).family in PRESS_NOT_ASKED:
            allowed = allowed - {"press"}
        plans = []
        for choice in self.offered(obs):
            verb = choice_verb(choice["action"])
            if verb in allowed:
                plans.append((choice, verb, slot_kinds(choice["action"], verb, bool(choice.get("need_parameter")))))
        needed = {k for _, _, kinds in plans for k in kinds}
        seen = self.perceive(obs, needed) if needed else {}
        out = []
        for choice, verb, kinds in plans:
            combos: list[tuple[tuple[int, int], ...]] = [()]
            for kind in kinds:  # one candidate per point; an object nowhere in view rules the choice out
                combos = [c + (b.pixel,) for c in combos for b in seen[kind]]
            out += [Option(choice, verb, pts) for pts in combos]
        return out

    # ------------------------------------------------------------------ the proposal
    def __call__(self, obs: Mapping) -> Subgoal:
        rgb = np.ascontiguousarray(obs["front_rgb"])
        rng = np.random.default_rng((self.seed & 0xFFFFFFFF, zlib.crc32(rgb.tobytes())))
        options = self.options(obs)
        if options:
            return options[int(rng.integers(len(options)))].subgoal()
        return self._fallback(obs, rgb.shape[:2])

    def _fallback(self, obs: Mapping, shape) -> Subgoal:
        """Nothing admissible: "remain static" if offered, else the first choice (at the pixel below
        the gripper, or the image centre, when it takes a point)."""
        choices = self.offered(obs)
        static = next((c for c in choices if choice_verb(c["action"]) == "wait"), None)
        if static is not None:
            return Subgoal("wait", static["action"])
        first = next((c for c in choices if choice_verb(c["action"]) is not None), None)
        if first is None:
            return Subgoal("wait", STATIC_ACTION)
        verb = choice_verb(first["action"])
        n = len(slot_kinds(first["action"], verb, bool(first.get("need_parameter"))))
        if not n:
            return Subgoal(verb, first["action"])
        camera = Camera(obs["front_intrinsic"], obs["front_extrinsic"])
        ee = np.asarray(obs["ee_pose"], dtype=np.float64)[:3]
        below = camera.project([ee[0], ee[1], 0.0])
        h, w = shape
        point = (h // 2, w // 2) if below is None else (min(max(below[0], 0), h - 1), min(max(below[1], 0), w - 1))
        return Option(first, verb, (point,) * n).subgoal()
