"""The state specification (C): what to remember, compiled from the instruction alone.

:func:`compile_instruction` is the default compiler.  It reads the instruction with
:func:`~simplearm_gym.memory.language.read_instruction` (lemmas, concepts from a domain lexicon,
typing slips corrected, slots such as colours, counts, ordinals and before/after), scores every task
family by the evidence of all of these, and fills the winner's slots.  Language says *what may
matter*; it never assigns values: a specification names colours, counts, ordinals and event anchors,
never which container or which move.  Text that names no known family compiles to
:data:`EMPTY_SPEC`, with which the memory passes every proposal through; a family whose slot the
text does not fill compiles with that slot listed in :attr:`StateSpec.missing`.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

from .language import Reading, read_instruction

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


def compile_instruction(text) -> StateSpec:
    """Compile an instruction into a :class:`StateSpec`; never raises (unknown text -> empty)."""
    if not isinstance(text, str):
        return EMPTY_SPEC
    try:
        return build_spec(read_instruction(text))
    except Exception:  # the compiler must never take an episode down
        return EMPTY_SPEC


def build_spec(reading: Reading) -> StateSpec:
    """The specification of the best-supported family (see :func:`family_scores`), its slots filled."""
    scores = family_scores(reading)
    candidates = [(score - SLOT_EVIDENCE * len(spec.missing), -FAMILIES.index(family), spec)
                  for family, score in scores.items() if score >= MIN_EVIDENCE
                  for spec in (BUILDERS[family](reading),) if score - SLOT_EVIDENCE * len(spec.missing) >= MIN_EVIDENCE]
    if not candidates:
        return EMPTY_SPEC
    return max(candidates, key=lambda c: c[:2])[2]  # ties go to the family listed first


#: the least evidence a family needs to be chosen
MIN_EVIDENCE = 3.0
#: what a slot the family needs, and the text does not fill, counts against it
SLOT_EVIDENCE = 2.0

# ------------------------------------------------------------------------------------------ evidence
_PICK = ("pick", "lift", "grab", "grasp", "take", "raise", "collect", "hold", "grip", "retrieve", "fetch",
         "seize", "open", "uncover", "remove")
_PLACE = ("place", "put", "set", "drop", "lay", "lower", "load", "transfer", "deposit", "move", "bring", "carry",
          "return", "go", "land")
_CONTAINERS = ("container", "cup", "bowl", "mug", "lid", "cover", "vessel", "jar", "shell")
_MANNER = ("manner", "way", "method", "technique", "fashion", "style", "approach", "strategy", "mode", "motion",
           "movement", "maneuver", "manoeuvre", "kind")
_HOW_MOVED = ("push", "hook", "drag", "slide", "roll", "shove", "nudge", "pull")
_ROUTE = ("path", "route", "navigate", "around", "steer", "weave", "course", "trajectory")
_PATTERN_NOUNS = ("pattern", "grid", "shape", "figure", "lock")
_TRACE = ("trace", "retrace", "draw", "redraw")
_COPY = ("imitate", "copy", "mimic", "replicate", "reproduce", "emulate")
_HIGHLIGHT = ("highlight", "light", "glow", "illuminate", "spotlight", "flash", "white")
_ARRIVE = ("reach", "arrive", "arrival", "visit", "pass", "land", "touch", "cross", "enter", "hit", "get", "come",
           "show", "be")


def _demo_cue(r: Reading) -> bool:
    """The text points back at something shown or done before (a video, "previously", "as before");
    "before" that orders the agent's own steps ("before pressing the button") does not."""
    if r.has("video"):
        return True
    toks = r.tokens
    for i, t in enumerate(toks):
        if "past" not in t.concepts:
            continue
        if t.lemma not in ("before", "prior"):
            return True
        prev = toks[i - 1].lemma if i else ""
        nxt = toks[i + 1].form if i + 1 < len(toks) else "."
        if prev in ("as", "from", "than", "like", "did", "do", "be", "pick", "use", "hold", "move", "grasp") or \
                nxt in ",;:.?!()" or prev.endswith("ed"):
            return True
    return False


def _demo_object(r: Reading) -> bool:
    """An object named by the demonstration: "the cube from the video", "the video's cube"."""
    toks = r.tokens
    for i, t in enumerate(toks):
        if t.lemma in ("cube", "block", "one", "object") and any(
                "video" in x.concepts for x in toks[i + 1:i + 4]) and i + 1 < len(toks) and \
                toks[i + 1].lemma in ("from", "in", "of", "shown", "see", "that", "the"):
            return True
        if t.form in ("video's", "demonstration's", "clip's", "recording's"):
            return True
    return False


def _picked_before(r: Reading) -> bool:
    """A cube that was picked in the past: "was picked up", "picked up in the video", "the video's cube"."""
    toks = r.tokens
    for i, t in enumerate(toks):
        if t.lemma in ("pick", "lift", "grab", "take", "grasp", "handle", "choose", "select") and (
                t.form.endswith(("ed", "ked")) or t.form in ("took", "taken", "got", "picked")):
            before = [x.lemma for x in toks[max(0, i - 4):i]]
            window = [x.lemma for x in toks[i + 1:i + 7]]
            if any(b in ("be", "get", "have", "video", "robot", "see", "saw", "being") or "past" in x.concepts
                   for b, x in zip(before, toks[max(0, i - 4):i])) or \
                    any(w in ("video", "before", "previously", "earlier", "there", "clip", "recording", "in")
                        for w in window):
                return True
        if t.lemma in ("pick", "lift", "grab", "take", "grasp", "handle") and t.form != t.lemma and \
                i + 1 < len(toks) and toks[i + 1].lemma in ("cube", "block", "one", "object"):
            return True  # "the picked cube", "the lifted block"
    return r.has_lemma("video") and any(t.form in ("video's", "demonstration's") for t in toks)


def family_scores(r: Reading) -> dict[str, float]:
    """Evidence for each family, from every slot at once (positive and negative), by family name."""
    L = r.has_lemma
    n_sticks = sum(t.lemma in ("stick", "pole", "rod", "post", "pillar", "stake") for t in r.tokens)
    swing_words = L("swing", "sway", "oscillate", "shuttle") or r.phrase("back", "and", "forth")
    right_left = r.has("right") and r.has("left")
    stops_cube = _stops_cube(r)
    manner_verbs = len({t.lemma for t in r.tokens if t.lemma in _HOW_MOVED + ("pick",)})
    s = {
        "grid_route": 3.0 * L(*_PATTERN_NOUNS) + 1.5 * L(*_TRACE) + 1.0 * (n_sticks > 0) + 0.5 * _demo_cue(r)
                      - 2.0 * L(*_ROUTE),
        "stick_route": 2.0 * L(*_ROUTE) + 1.0 * (n_sticks > 0) + 1.0 * (n_sticks > 1 or any(
            t.form in ("sticks", "poles", "rods") for t in r.tokens)) + 0.5 * _demo_cue(r)
                       - 3.0 * L(*_PATTERN_NOUNS),
        "insertion": 3.0 * r.has("peg") + 1.5 * L("insert", "plug") + 1.0 * L("side") + 1.0 * L("end")
                     - 1.5 * (L(*_MANNER) and not L("insert", "side")),
        "manner": 3.0 * L(*_MANNER) + 2.0 * (manner_verbs >= 2) + 1.0 * r.phrase("as", "the", "arm", "do")
                  + 1.0 * (r.phrase("the", "arm", "do") or r.phrase("just", "as")) + 1.5 * L(*_COPY)
                  + 2.0 * _as_it_was(r) + 0.5 * L("cube") + 0.5 * L("target")
                  + 0.5 * _demo_cue(r) - 3.0 * r.has("button") - 3.0 * right_left
                  - 3.0 * (r.has("peg") and L("side", "end", "insert"))
                  - 2.0 * L(*_ROUTE) - 1.0 * (n_sticks > 0),
        "placement_sequence": 3.0 * (r.ordinal is not None) + 1.0 * L(*_PLACE) + 1.0 * r.has("target")
                              + 1.0 * _demo_cue(r) - 3.0 * r.has("button") - 3.0 * L(*_CONTAINERS)
                              - 2.0 * (not r.has("target"))
                              - 2.0 * L(*_ARRIVE[:6]) * (not L(*_PLACE[:5])),
        "placement_button": -9.0 * (not r.has("button")) + 1.0 * r.has("button") + 3.0 * bool(_anchor(r))
                            + 1.0 * L(*_PLACE) + 1.0 * r.has("target") + 1.5 * _demo_cue(r) - 3.0 * L(*_CONTAINERS)
                            - 2.0 * L(*_HIGHLIGHT) - 2.0 * (r.repetitions is not None) - 3.0 * swing_words
                            - 2.0 * right_left - 2.0 * stops_cube - 2.0 * (not r.has("target")),
        "repick": 1.0 * L(*_PICK) + 0.5 * r.has("cube") + 1.5 * (L("same") or r.phrase("that", "cube")
                                                              or r.phrase("that", "block"))
                  + 2.0 * (_picked_before(r) or _demo_object(r)) + 1.0 * _demo_cue(r) - 2.0 * r.has("target")
                  - 3.0 * L(*_CONTAINERS) - 3.0 * L(*_HIGHLIGHT) - 3.0 * r.has("bin") - 3.0 * r.has("peg")
                  - 2.0 * (n_sticks > 0),
        "highlight": 4.0 * L(*_HIGHLIGHT) + 1.0 * L(*_PICK) + 0.5 * r.has("button") - 2.0 * L(*_CONTAINERS),
        "unmask": -3.0 * bool(r.color_counts) - 2.0 * _filled_into(r) + 3.0 * L(*_CONTAINERS)
                  + 1.5 * (L("box") and r.any("hide", "under")) + 1.5 * r.any("hide", "under")
                  + 1.0 * bool(r.colors) + 0.5 * L(*_PICK) - 3.0 * r.has("peg") - 2.0 * L(*_HIGHLIGHT)
                  - 2.0 * r.has("bin") * (not L(*_CONTAINERS)),
        "stop_cube": 1.5 * L("stop") + 1.5 * stops_cube + 1.5 * (L(*_ARRIVE[:9]) or r.phrase("get", "there")
                                                                or r.phrase("get", "to"))
                     + 2.0 * (r.ordinal is not None or _arrival_count(r) is not None)
                     + 0.5 * r.has("target") + 0.5 * r.has("cube") - 3.0 * L(*_PICK) - 3.0 * _asks(r, _PLACE[:13])
                     - 3.0 * (not r.has("button") and not L("stop", "halt", "freeze"))
                     - 2.0 * right_left,
        "bin_fill": 3.0 * r.has("bin") + 2.5 * bool(r.color_counts) + 1.5 * _filled_into(r) + 0.5 * L(*_PLACE)
                    - 2.0 * r.has("target") - 1.0 * L(*_CONTAINERS),
        "swing": 3.0 * swing_words * (right_left or L(*_PICK)) + 2.0 * right_left + 1.0 * r.has("target")
                 + 0.5 * L(*_PICK) - 2.0 * L(*_ARRIVE[:4]) * (not L(*_PICK)),
        "pick_times": 1.0 * L(*_PICK) + 1.0 * L(*_PLACE) + 1.5 * r.has("target") + 0.5 * r.has("cube")
                      + 1.0 * (r.repetitions is not None) - 3.0 * right_left - 2.0 * _demo_cue(r) - 2.0 * swing_words
                      - 3.0 * L(*_CONTAINERS) - 3.0 * L(*_HIGHLIGHT) - 3.0 * r.has("bin") - 3.0 * stops_cube,
    }
    return s


def _anchor(r: Reading) -> str:
    """before / after: when the wanted placement happened, relative to a button press ('' if unsaid).

    The anchor word must govern a press within its phrase ("right before the button was pressed",
    "following the button press", "prior to pressing it"), a press that happened rather than one asked
    for ("before you press the button" is the agent's own next act).  Where the press is the subject
    ("the button press came right after the cube was placed") the relation is the other way round."""
    found = _anchors(r)
    if len({w for _, w in found}) > 1:
        # the video told both ("placed on one before the press and on another after it"): the one in the
        # sentence that asks for the placement
        asked = [w for i, w in found if _asks_in_sentence(r.tokens, i, _PLACE)]
        if asked:
            return asked[0]
    return found[0][1] if found else ""


def _sentence(toks, i) -> list:
    start = max((k + 1 for k in range(i) if toks[k].form in ".?!;"), default=0)
    end = next((k for k in range(i, len(toks)) if toks[k].form in ".?!;"), len(toks))
    return toks[start:end]


def _asks_in_sentence(toks, i, verbs) -> bool:
    """A verb of ``verbs`` in its plain form opens the sentence around token ``i`` or a clause of it."""
    sentence = _sentence(toks, i)
    return any(t.lemma in verbs and t.form == t.lemma and (k == 0 or sentence[k - 1].form in
                                                           (",", ":", "then", "and", "please", "now", "you"))
               for k, t in enumerate(sentence))


def _anchors(r: Reading) -> list[tuple[int, str]]:
    """Every (position, before / after) that :func:`_anchor` would accept, in text order."""
    toks = r.tokens
    out = []
    for i, t in enumerate(toks):
        if t.lemma in ("before", "prior", "preceding", "precede"):
            word = "before"
        elif t.lemma in ("after", "following", "follow", "next", "since", "subsequent") or (
                t.lemma == "once" and i + 1 < len(toks) and toks[i + 1].lemma == "the"):
            word = "after"
        else:
            continue
        if any(x.lemma in ("not", "never", "instead", "rather") for x in toks[max(0, i - 3):i]):
            word = "after" if word == "before" else "before"  # "not the one before": the other one is wanted
        phrase = []
        for x in toks[i + 1:i + 6]:
            if x.form in ",;:.?!()":
                break
            phrase.append(x)
        if any(_press_mention(toks, x.index) and not _asked_press(toks, x.index) for x in phrase):
            out.append((i, word))
            continue
        happened = [x for x in toks[:i] if _press_mention(toks, x.index) and not _asked_press(toks, x.index)]
        if not phrase and happened:  # "... the button is pressed, the target it was on the moment before"
            out.append((i, word))
        elif any(x.clause == t.clause for x in happened) and any(x.lemma in _PLACE for x in phrase):
            out.append((i, "after" if word == "before" else "before"))  # "the press came right after it was placed"
    return out


def _asks(r: Reading, verbs) -> bool:
    """One of ``verbs`` is asked of the agent: its plain form opening a clause or after "please",
    "then", "and", "to", "you", "should", "must" ("move the cube", "you should return it")."""
    toks = r.tokens
    for i, t in enumerate(toks):
        if t.lemma in verbs and t.form == t.lemma:
            prev = toks[i - 1].form if i else ","
            if prev in (",", ";", ":", ".", "(", "then", "and", "to", "you", "please", "should", "must", "now",
                        "first", "finally", "also", "just", "will", "can", "could"):
                return True
    return False


def _press_mention(toks, i) -> bool:
    return "button" in toks[i].concepts or toks[i].lemma in ("press", "push", "hit", "tap")


def _asked_press(toks, i) -> bool:
    """The press at ``i`` is asked of the agent ("press the button", "you press", "to press"), not one
    that happened."""
    t = toks[i]
    if "button" in t.concepts:  # the button of "press the button" / "you press the button"
        j = i - 1
        while j >= 0 and toks[j].lemma in ("the", "a", "both", "two", "stop", "each", "of"):
            j -= 1
        return j >= 0 and _asked_press(toks, j) if toks[j].lemma in ("press", "push", "hit", "tap") else False
    ahead = [x.lemma for x in toks[i + 1:i + 6]]
    for word in ("to", "for"):
        if word in ahead and ahead[ahead.index(word) + 1:ahead.index(word) + 2] in (["stop"], ["finish"], ["end"]):
            return True  # "pressing the button to stop": the agent's own last act
    if t.form not in ("press", "push", "hit", "tap"):
        return False  # pressed, pressing, presses: a press that happened or is described
    prev = toks[i - 1].form if i else ""
    if prev in ("that", "this", "which") and i >= 2 and toks[i - 2].lemma == "after" and i + 1 < len(toks) and (
            toks[i + 1].lemma in ("the", "a", "both", "each", "it") or "button" in toks[i + 1].concepts):
        return True  # "after that press the button" (but not "right after that press.")
    return i == 0 or prev in (",", ";", ":", ".", "then", "and", "to", "you", "please", "we", "i", "finally",
                              "first", "just", "also", "should", "afterwards", "afterward", "next", "lastly",
                              "now", "subsequently")


def _filled_into(r: Reading) -> bool:
    """Cubes go *into* something ("into the bin", "in the basket", "fill the container")."""
    toks = r.tokens
    for i, t in enumerate(toks):
        if t.lemma in ("into", "in", "inside") and any(x.lemma in _CONTAINERS or "bin" in x.concepts
                                                      for x in toks[i + 1:i + 4]):
            before = [x.lemma for x in toks[max(0, i - 8):i]]
            if any(b in _PLACE or b in ("go", "end", "cube", "block") for b in before):
                return True
    return r.has_lemma("fill", "load")


def _as_it_was(r: Reading) -> bool:
    """ "as it was moved", "the way it got there", "as the arm did": the same act, compared."""
    toks = r.tokens
    for i, t in enumerate(toks):
        if t.lemma in ("as", "way", "how", "like"):
            for x in toks[i + 1:i + 5]:
                if x.form in ",;:.?!()":
                    break
                if x.lemma in _PLACE + _HOW_MOVED + ("do",) and (x.form.endswith("ed") or x.form in ("did", "done",
                                                                                                   "got", "went")):
                    return True
    return False


def _stops_cube(r: Reading) -> bool:
    """The cube is what is to stop ("stop the cube", "the cube stops", "stop it there"), not the task."""
    toks = r.tokens
    for i, t in enumerate(toks):
        if t.lemma not in ("stop", "halt", "freeze"):
            continue
        ahead = [x.lemma for x in toks[i + 1:i + 3]]
        behind = [x.lemma for x in toks[max(0, i - 3):i]]
        if "cube" in ahead or "block" in ahead or "cube" in behind or (ahead[:1] == ["it"] and r.has("cube")
                                                                      and not any(x.lemma in _PICK for x in toks)):
            return True
    return False


def _arrival_count(r: Reading) -> int | None:
    """"the count of arrivals hits three", "arrival three": a cardinal that counts arrivals."""
    for n in r.numbers:
        if n.kind == "ordinal" and n.counts == "time":
            return n.value
    return None


# ------------------------------------------------------------------------------------------ builders
def _stick_route(r):
    return StateSpec("stick_route", procedures=(Procedure("stick_route"),),
                     readers=(Reader("waypoint", "procedure"), Reader("verb", "procedure")), uses_demonstration=True)


def _grid_route(r):
    return StateSpec("grid_route", procedures=(Procedure("grid_route"),), readers=(Reader("waypoint", "procedure"),),
                     uses_demonstration=True)


def _insertion(r):
    return StateSpec("insertion", relations=(EntityRelation("handled_in_demo", source="demonstration"),),
                     procedures=(Procedure("insertion"),),
                     readers=(Reader("object", "relation"), Reader("side", "procedure")), uses_demonstration=True)


def _manner(r):
    return StateSpec("manner", procedures=(Procedure("manner"),), readers=(Reader("verb", "procedure"),),
                     uses_demonstration=True)


def _placement_sequence(r):
    k = r.ordinal
    return StateSpec("placement_sequence",
                     relations=(EntityRelation("placed_on", r.colors[:1], "demonstration", track_motion=True),),
                     procedures=(Procedure("placement_sequence", ordinal=k),),
                     readers=(Reader("object", "procedure"),), uses_demonstration=True,
                     missing=() if k is not None else ("which placement (an ordinal: 'the second target')",))


def _placement_button(r):
    rel = _anchor(r)
    return StateSpec("placement_button",
                     relations=(EntityRelation("placed_on", r.colors[:1], "demonstration", track_motion=True),),
                     procedures=(Procedure("placement_sequence", anchor="button_press", relative=rel),),
                     readers=(Reader("object", "procedure"),), uses_demonstration=True,
                     missing=() if rel else ("before or after the button press",))


def _repick(r):
    n = r.repetitions
    if n is None and r.any("again"):
        n = 1  # "pick it up again", "one more time"
    return StateSpec("repick",
                     relations=(EntityRelation("handled_in_demo", source="demonstration", track_motion=True),),
                     counters=(ProgressCounter("repick", target=n, then="press_button"),),
                     readers=(Reader("object", "relation"), Reader("stop", "counter")), uses_demonstration=True,
                     missing=() if n is not None else ("how many times to pick the cube up",))


def _highlight(r):
    counters = []
    picks = [t.index for t in r.tokens if t.lemma in _PICK]
    presses = [t.index for t in r.tokens if "button" in t.concepts or t.lemma == "press"]
    first_press = bool(presses) and bool(picks) and (min(presses) < min(picks) or r.phrase("button", "first")
                                                      or r.has_lemma("first", "begin", "start", "after", "once"))
    if first_press:
        counters.append(ProgressCounter("button_press", target=1))
    # once every marked cube is picked, the button is all that is left to do
    counters.append(ProgressCounter("pick_marked", target=None, then="press_button"))
    return StateSpec("highlight", relations=(EntityRelation("highlighted", source="live", track_motion=True),),
                     counters=tuple(counters),
                     readers=(Reader("object", "relation"), Reader("stage", "counter"), Reader("stop", "counter")))


def _unmask(r):
    colors = r.colors
    counters = []
    buttons = r.button_count
    if buttons:
        counters.append(ProgressCounter("button_press", target=min(buttons, 2)))
    source = "live" if counters or not _demo_cue(r) else "demonstration"
    readers = [Reader("object", "relation")] + ([Reader("stage", "counter")] if counters else [])
    return StateSpec("unmask", relations=(EntityRelation("hidden_under", colors, source, track_motion=True),),
                     counters=tuple(counters), readers=tuple(readers), uses_demonstration=source == "demonstration",
                     missing=() if colors else ("the colour of the hidden cube",))


def _stop_cube(r):
    k = r.ordinal if r.ordinal is not None else _arrival_count(r)
    return StateSpec("stop_cube", counters=(ProgressCounter("visit", target=k, then="press_button"),),
                     readers=(Reader("timing", "counter"),),
                     missing=() if k is not None else ("which arrival at the target to stop on",))


def _bin_fill(r):
    per = r.color_counts
    return StateSpec("bin_fill", counters=(ProgressCounter("deposit", target=sum(per.values()) or None,
                                                           per_color=tuple(sorted(per.items())),
                                                           then="press_button"),),
                     readers=(Reader("object", "counter"), Reader("stop", "counter")),
                     missing=() if per else ("how many cubes of which colour",))


def _swing(r):
    n = r.repetitions
    if n is None and not r.has_lemma("repeat", "repeatedly"):
        n = 1
    colors = r.colors
    return StateSpec("swing", counters=(ProgressCounter("swing", target=n, then="put_down_then_press"),),
                     relations=(EntityRelation("handled", colors[:1]),) if colors else (),
                     readers=(Reader("stop", "counter"), Reader("waypoint", "counter")),
                     missing=() if n is not None else ("how many swings",))


def _pick_times(r):
    n = r.repetitions or 1
    colors = r.colors
    return StateSpec("pick_times", counters=(ProgressCounter("pick_place", target=n, then="press_button"),),
                     relations=(EntityRelation("handled", colors[:1]),) if colors else (),
                     readers=(Reader("stop", "counter"),))


BUILDERS = {"stick_route": _stick_route, "grid_route": _grid_route, "insertion": _insertion, "manner": _manner,
            "placement_sequence": _placement_sequence, "placement_button": _placement_button, "repick": _repick,
            "highlight": _highlight, "unmask": _unmask, "stop_cube": _stop_cube, "bin_fill": _bin_fill,
            "swing": _swing, "pick_times": _pick_times}
#: the families, in the order that breaks a tie of evidence
FAMILIES = tuple(BUILDERS)
