"""The state specification (C): what to remember, compiled from the instruction alone.

:func:`compile_instruction` is the default compiler: a deterministic grammar over the instruction
families of the sixteen tasks, tolerant of rewording (word order, synonyms, number words or digits).
Language says *what may matter*; it never assigns values: a specification names colours, counts,
ordinals and event anchors, never which container or which move.  Text that names no known family
compiles to :data:`EMPTY_SPEC`, with which the memory passes every proposal through.
"""
from __future__ import annotations

import re
from dataclasses import asdict, dataclass, field

COLORS = ("red", "green", "blue")
_NUMBERS = {w: i for i, w in enumerate(
    ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten"))}
_NUMBERS.update({"once": 1, "twice": 2, "thrice": 3, "a single": 1, "single": 1})
_ORDINALS = {w: i for i, w in enumerate(
    ("zeroth", "first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth", "tenth"))}
_ORDINALS.update({"1st": 1, "2nd": 2, "3rd": 3, "4th": 4, "5th": 5, "last": -1, "final": -1})
_NUM = r"(\d+|zero|one|two|three|four|five|six|seven|eight|nine|ten|once|twice|thrice|a single|single)"
_ORD = r"(\d+(?:st|nd|rd|th)|first|second|third|fourth|fifth|sixth|seventh|eighth|ninth|tenth|last|final)"
_CONTAINER = r"(?:container|cup|bowl|bin|box|cover|lid)s?"
_HIDE = r"(?:hid(?:ing|es|den)?|conceal(?:ing|s|ed)?|cover(?:ing|s|ed)?|contain(?:ing|s)?|with|over|under which|that has)"


def parse_number(word: str) -> int | None:
    w = word.lower().strip()
    if w.isdigit():
        return int(w)
    return _NUMBERS.get(w)


def parse_ordinal(word: str) -> int | None:
    w = word.lower().strip()
    m = re.fullmatch(r"(\d+)(?:st|nd|rd|th)", w)
    if m:
        return int(m.group(1))
    return _ORDINALS.get(w)


@dataclass(frozen=True)
class EntityRelation:
    """An entity/relation record to keep: e.g. which container hides each named colour."""

    relation: str  # hidden_under | highlighted | handled_in_demo | placed_on
    colors: tuple[str, ...] = ()
    source: str = "live"  # live (the agent's own frames) | demonstration
    track_motion: bool = False  # follow the bearer through swaps (optical flow, appearance)


@dataclass(frozen=True)
class ProgressCounter:
    """A count of verified events against a target given by the instruction."""

    event: str  # button_press | swing | pick_place | deposit | visit | repick | pick_marked
    target: int | None = None  # None: until every marked entity is done
    per_color: tuple[tuple[str, int], ...] = ()
    then: str = ""  # what follows the last repetition: press_button, put_down_then_press, ...


@dataclass(frozen=True)
class Procedure:
    """An ordered procedure to follow: a route, a placement order, a manner, an insertion."""

    kind: str  # grid_route | stick_route | placement_sequence | manner | insertion
    ordinal: int | None = None  # the k-th element asked for
    anchor: str = ""  # event the element is relative to: button_press
    relative: str = ""  # before | after


@dataclass(frozen=True)
class Reader:
    """Which field of a proposed subgoal the records may resolve."""

    field: str  # object | stop | stage | waypoint | verb | timing | side
    record: str  # relation | counter | procedure


@dataclass(frozen=True)
class StateSpec:
    family: str = ""
    relations: tuple[EntityRelation, ...] = ()
    counters: tuple[ProgressCounter, ...] = ()
    procedures: tuple[Procedure, ...] = ()
    readers: tuple[Reader, ...] = ()
    uses_demonstration: bool = False
    notes: tuple[str, ...] = field(default=())
    #: what the compiler could not make out of the instruction (no task family, a slot it could not
    #: fill); empty when it understood the instruction
    missing: tuple[str, ...] = field(default=())

    @property
    def empty(self) -> bool:
        return not (self.relations or self.counters or self.procedures)

    @property
    def understood(self) -> bool:
        """The instruction compiled to a specification with nothing missing."""
        return not self.empty and not self.missing

    def problem(self) -> str:
        """What was not understood, in words ('' when everything was)."""
        if self.understood:
            return ""
        return "; ".join(self.missing) or "no task family matched"

    def to_dict(self) -> dict:
        return asdict(self)

    def summary(self) -> str:
        """The state to keep, in a few words: ``relation hidden_under + counter button_press``."""
        parts = [f"relation {r.relation}" for r in self.relations]
        parts += [f"counter {c.event}" for c in self.counters]
        parts += [f"procedure {p.kind}" for p in self.procedures]
        return " + ".join(parts) or "none"


EMPTY_SPEC = StateSpec()


def _norm(text: str) -> str:
    t = text.lower().replace("-", " ").replace("’", "'")
    t = re.sub(r"[^a-z0-9' ]+", " ", t)
    return " ".join(t.split())


def _colors_in(t: str) -> list[str]:
    return [m.group(1) for m in re.finditer(r"\b(red|green|blue)\b", t)]


def _count_after(pattern: str, t: str) -> int | None:
    m = re.search(pattern, t)
    return parse_number(m.group(1)) if m else None


def compile_instruction(text) -> StateSpec:
    """Compile an instruction into a :class:`StateSpec`; never raises (unknown text -> empty)."""
    if not isinstance(text, str):
        return EMPTY_SPEC
    try:
        return _compile(_norm(text))
    except Exception:  # the grammar must never take an episode down
        return EMPTY_SPEC


def _compile(t: str) -> StateSpec:
    if not t:
        return EMPTY_SPEC
    video = bool(re.search(r"\b(video|demonstrat\w*|watch\w*|shown|previously|before|as in)\b", t))
    for rule in (_stick_route, _grid_route, _insertion, _manner, _placement_order, _placement_button,
                 _repick, _highlight, _unmask, _stop_cube, _bin_fill, _swing, _pick_times):
        spec = rule(t, video)
        if spec is not None:
            return spec
    return EMPTY_SPEC


# ----------------------------------------------------------------------------------------------- rules
def _stick_route(t, video):
    if re.search(r"\b(stick|sticks|pole|poles|obstacle|obstacles)\b", t) and re.search(
            r"\b(around|navigate|circl\w*|path|route)\b", t) and "pattern" not in t:
        return StateSpec("stick_route", procedures=(Procedure("stick_route"),),
                         readers=(Reader("waypoint", "procedure"), Reader("verb", "procedure")),
                         uses_demonstration=True)
    return None


def _grid_route(t, video):
    if re.search(r"\b(pattern|retrace|trace)\b", t):
        return StateSpec("grid_route", procedures=(Procedure("grid_route"),),
                         readers=(Reader("waypoint", "procedure"),), uses_demonstration=True)
    return None


def _insertion(t, video):
    if re.search(r"\bpeg\b", t) and re.search(r"\b(insert\w*|put it into|side)\b", t):
        return StateSpec("insertion", relations=(EntityRelation("handled_in_demo", source="demonstration"),),
                         procedures=(Procedure("insertion"),),
                         readers=(Reader("object", "relation"), Reader("side", "procedure")),
                         uses_demonstration=True)
    return None


def _manner(t, video):
    if re.search(r"\b(manner|way|method|fashion|style)\b", t) and re.search(r"\b(move|bring|get)\b", t):
        return StateSpec("manner", procedures=(Procedure("manner"),), readers=(Reader("verb", "procedure"),),
                         uses_demonstration=True)
    return None


def _placement_order(t, video):
    m = re.search(_ORD + r" (?:target|goal|spot|place|location)\b", t)
    if m and re.search(r"\b(place|put|set|drop)\w*\b", t) and re.search(r"\b(placed|put|was|visited|previous\w*)\b", t):
        k = parse_ordinal(m.group(1))
        colors = _colors_in(t)
        return StateSpec("placement_sequence", relations=(EntityRelation("placed_on", tuple(colors[:1]), "demonstration",
                                                                          track_motion=True),),
                         procedures=(Procedure("placement_sequence", ordinal=k),),
                         readers=(Reader("object", "procedure"),), uses_demonstration=True)
    return None


def _placement_button(t, video):
    m = re.search(r"\b(before|after|prior to|following)\b[^.]*\bbutton\b[^.]*\bpress\w*", t) or re.search(
        r"\bbutton\b[^.]*\b(before|after)\b", t)
    if m and re.search(r"\b(place|put|set|drop)\w*\b", t) and "target" in t:
        word = m.group(1)
        rel = "before" if word in ("before", "prior to") else "after"
        # "last placed before", "first placed after": the element right next to the press
        colors = _colors_in(t)
        return StateSpec("placement_button", relations=(EntityRelation("placed_on", tuple(colors[:1]), "demonstration",
                                                                        track_motion=True),),
                         procedures=(Procedure("placement_sequence", anchor="button_press", relative=rel),),
                         readers=(Reader("object", "procedure"),), uses_demonstration=True)
    return None


def _repick(t, video):
    if re.search(r"\bsame (?:block|cube|object|one)\b", t) and re.search(r"\b(picked|pick|lifted|grasped)\b", t):
        n = _count_after(_NUM + r" times?\b", t) or _count_after(r"\b" + _NUM + r"\b(?= (?:and|finally|then|,|$))", t)
        if n is None:
            n = 2 if re.search(r"\btwice\b", t) else (1 if re.search(r"\bagain\b", t) else None)
        then = "put_down_then_press" if re.search(r"put it down and press", t) else "press_button"
        return StateSpec("repick", relations=(EntityRelation("handled_in_demo", source="demonstration",
                                                             track_motion=True),),
                         counters=(ProgressCounter("repick", target=n, then=then),),
                         readers=(Reader("object", "relation"), Reader("stop", "counter")),
                         uses_demonstration=True)
    return None


def _highlight(t, video):
    if re.search(r"\bhighlight\w*\b|\bmarked\b|\bwhite (?:areas?|discs?|circles?)\b", t):
        counters = []
        if re.search(r"\bfirst press\w* (?:the )?button\b|\bpress\w* (?:the )?button\b[^.]*\bthen\b", t):
            counters.append(ProgressCounter("button_press", target=1))
        counters.append(ProgressCounter("pick_marked", target=None,
                                        then="press_button" if "again" in t else ""))
        return StateSpec("highlight", relations=(EntityRelation("highlighted", source="live", track_motion=True),),
                         counters=tuple(counters),
                         readers=(Reader("object", "relation"), Reader("stage", "counter"), Reader("stop", "counter")))
    return None


def _unmask(t, video):
    if not re.search(r"\b" + _CONTAINER + r"\b", t) or not re.search(r"\b(pick|lift|raise|grab|take|open)\w*\b", t):
        return None
    colors = []
    for m in re.finditer(_CONTAINER + r" (?:that is |which is |that |which )?" + _HIDE +
                         r" (?:the |a )?(red|green|blue)\b", t):
        colors.append(m.group(1))
    for m in re.finditer(r"\b(red|green|blue) (?:cube|block)s? (?:is )?(?:hidden|under|beneath|inside)", t):
        colors.append(m.group(1))
    colors = list(dict.fromkeys(colors)) or _colors_in(t)
    if not colors:
        return None
    counters = []
    if re.search(r"\b(both|two|2) buttons\b", t):
        counters.append(ProgressCounter("button_press", target=2))
    elif re.search(r"\bpress\w* (?:the |a )?button\b", t):
        counters.append(ProgressCounter("button_press", target=1))
    source = "live" if counters or not video else "demonstration"
    readers = [Reader("object", "relation")] + ([Reader("stage", "counter")] if counters else [])
    return StateSpec("unmask", relations=(EntityRelation("hidden_under", tuple(colors), source, track_motion=True),),
                     counters=tuple(counters), readers=tuple(readers), uses_demonstration=source == "demonstration")


def _stop_cube(t, video):
    m = re.search(r"\bstop\b[^.]*\bcube\b", t)
    if m and re.search(r"\b(visit|reaches|arrives|passes|time|pass)\b", t):
        o = re.search(_ORD + r" (?:time|visit|pass|arrival)\b", t) or re.search(
            r"\b(?:visit|pass|time) (?:number )?(\d+)\b", t)
        k = parse_ordinal(o.group(1)) if o and not o.group(1).isdigit() else (int(o.group(1)) if o else None)
        return StateSpec("stop_cube", counters=(ProgressCounter("visit", target=k, then="press_button"),),
                         readers=(Reader("timing", "counter"),))
    return None


def _bin_fill(t, video):
    if not re.search(r"\b(into|in|inside) the (?:bin|box|hole|board)\b", t):
        return None
    pairs = [(c, parse_number(n)) for n, c in re.findall(_NUM + r" (red|green|blue) (?:cubes?|blocks?)", t)]
    pairs = [(c, n) for c, n in pairs if n is not None]
    if not pairs:
        return None
    per = {}
    for c, n in pairs:
        per[c] = per.get(c, 0) + n
    return StateSpec("bin_fill", counters=(ProgressCounter("deposit", target=sum(per.values()),
                                                           per_color=tuple(sorted(per.items())),
                                                           then="press_button"),),
                     readers=(Reader("object", "counter"), Reader("stop", "counter")))


def _swing(t, video):
    if re.search(r"\b(right side|left side|right|left)\b[^.]*\btarget\b", t) and re.search(
            r"\b(swing|back and forth|then (?:move it )?to the top of the left|then to the left|then put it down on the left|left side target)\b", t):
        n = _count_after(_NUM + r" times?\b", t) or (1 if not re.search(r"\brepeat", t) else None)
        colors = _colors_in(t)
        return StateSpec("swing", counters=(ProgressCounter("swing", target=n, then="put_down_then_press"),),
                         relations=(EntityRelation("handled", tuple(colors[:1])),) if colors else (),
                         readers=(Reader("stop", "counter"), Reader("waypoint", "counter")))
    return None


def _pick_times(t, video):
    if re.search(r"\b(pick|grab|lift)\w*\b[^.]*\b(place|put|set)\w*\b[^.]*\btarget\b", t):
        n = _count_after(_NUM + r" times?\b", t) or 1
        colors = _colors_in(t)
        return StateSpec("pick_times", counters=(ProgressCounter("pick_place", target=n, then="press_button"),),
                         relations=(EntityRelation("handled", tuple(colors[:1])),) if colors else (),
                         readers=(Reader("stop", "counter"),))
    return None
