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
from typing import Callable

from .language import LEXICON, Reading, read_instruction


@dataclass(frozen=True)
class EntityRelation:
    """An entity/relation record to keep: e.g. which container hides each named colour."""

    relation: str  # hidden_under | highlighted | handled_in_demo | placed_on
    colors: tuple[str, ...] = ()
    source: str = "live"  # live (the agent's own frames) | demonstration
    track_motion: bool = False  # follow the bearer through swaps (optical flow, appearance)


@dataclass(frozen=True)
class ProgressCounter:
    """A count of verified events against a target that the instruction gives, or that the scene
    shows (``target_source="scene"``: the target is read from the frames, e.g. discs on show)."""

    event: str  # button_press | swing | pick_place | deposit | visit | repick | pick_marked
    target: int | None = None  # None: until every marked entity is done
    per_color: tuple[tuple[str, int], ...] = ()
    then: str = ""  # what follows the last repetition: press_button, put_down_then_press, ...
    target_source: str = "instruction"  # instruction | scene (the scene shows the target: a tally)


@dataclass(frozen=True)
class Procedure:
    """An ordered procedure to follow: a route, a placement order, a manner, an insertion."""

    kind: str  # grid_route | stick_route | placement_sequence | manner | insertion
    ordinal: int | None = None  # the k-th element asked for
    anchor: str = ""  # event the element is relative to: button_press
    relative: str = ""  # before | after


@dataclass(frozen=True)
class StateSpec:
    family: str = ""
    relations: tuple[EntityRelation, ...] = ()
    counters: tuple[ProgressCounter, ...] = ()
    procedures: tuple[Procedure, ...] = ()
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
    candidates = [
        (score - SLOT_EVIDENCE * len(spec.missing), GRAMMAR[family].priority, spec)
        for family, score in scores.items()
        if score >= MIN_EVIDENCE
        for spec in (GRAMMAR[family].build(reading),)
        if score - SLOT_EVIDENCE * len(spec.missing) >= MIN_EVIDENCE
    ]
    if not candidates:
        return EMPTY_SPEC
    return max(candidates, key=lambda c: c[:2])[2]  # a tie goes to the higher priority


#: the least evidence a family needs to be chosen
MIN_EVIDENCE = 3.0
#: what a slot the family needs, and the text does not fill, counts against it
SLOT_EVIDENCE = 2.0

# ------------------------------------------------------------------------------------------ evidence
_PICK = (
    "pick",
    "lift",
    "grab",
    "grasp",
    "take",
    "raise",
    "collect",
    "hold",
    "grip",
    "retrieve",
    "fetch",
    "seize",
    "open",
    "uncover",
    "remove",
)
_PLACE = (
    "place",
    "put",
    "set",
    "drop",
    "lay",
    "lower",
    "load",
    "transfer",
    "deposit",
    "move",
    "bring",
    "carry",
    "return",
    "go",
    "land",
    "deliver",
)
_CONTAINERS = ("container", "cup", "bowl", "mug", "lid", "cover", "vessel", "jar", "shell")
_MANNER = LEXICON["manner"]
_HOW_MOVED = ("push", "hook", "drag", "slide", "roll", "shove", "nudge", "pull")
_ROUTE = ("path", "route", "navigate", "around", "steer", "weave", "course", "trajectory")
_PATTERN_NOUNS = ("pattern", "grid", "shape", "figure", "lock")
_TRACE = ("trace", "retrace", "draw", "redraw")
_COPY = ("imitate", "copy", "mimic", "replicate", "reproduce", "emulate")
_HIGHLIGHT = ("highlight", "light", "glow", "illuminate", "spotlight", "flash", "white")
_ARRIVE = (
    "reach",
    "arrive",
    "arrival",
    "visit",
    "pass",
    "land",
    "touch",
    "cross",
    "enter",
    "hit",
    "get",
    "come",
    "show",
    "be",
)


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
        if (
            prev in ("as", "from", "than", "like", "did", "do", "be", "pick", "use", "hold", "move", "grasp")
            or nxt in ",;:.?!()"
            or prev.endswith("ed")
        ):
            return True
    return False


def _demo_object(r: Reading) -> bool:
    """An object named by the demonstration: "the cube from the video", "the video's cube"."""
    toks = r.tokens
    for i, t in enumerate(toks):
        if (
            t.lemma in ("cube", "block", "one", "object")
            and any("video" in x.concepts for x in toks[i + 1 : i + 4])
            and i + 1 < len(toks)
            and toks[i + 1].lemma in ("from", "in", "of", "shown", "see", "that", "the")
        ):
            return True
        if t.form in ("video's", "demonstration's", "clip's", "recording's"):
            return True
    return False


def _picked_before(r: Reading) -> bool:
    """A cube that was picked in the past: "was picked up", "picked up in the video", "the video's cube"."""
    toks = r.tokens
    for i, t in enumerate(toks):
        if t.lemma in ("pick", "lift", "grab", "take", "grasp", "handle", "choose", "select", "manipulate") and (
            t.form.endswith(("ed", "ked")) or t.form in ("took", "taken", "got", "picked")
        ):
            before = [x.lemma for x in toks[max(0, i - 4) : i]]
            window = [x.lemma for x in toks[i + 1 : i + 7]]
            if any(
                b in ("be", "get", "have", "video", "robot", "see", "saw", "being") or "past" in x.concepts
                for b, x in zip(before, toks[max(0, i - 4) : i])
            ) or any(
                w in ("video", "before", "previously", "earlier", "there", "clip", "recording", "in") for w in window
            ):
                return True
        if (
            t.lemma in ("pick", "lift", "grab", "take", "grasp")
            and i >= 2
            and toks[i - 1].lemma == "be"
            and toks[i - 2].lemma in ("which", "that", "who")
        ):
            return True  # "the cube which was pick up in the video" (the tense slipped)
        if (
            t.lemma in ("pick", "lift", "grab", "take", "grasp", "handle")
            and t.form.endswith("ing")
            and i
            and toks[i - 1].form in ("was", "were")
        ):
            return True  # "the cube which robot was picking"
        if (
            t.lemma in ("pick", "lift", "grab", "take", "grasp", "handle", "raise")
            and t.form != t.lemma
            and i
            and toks[i - 1].lemma in ("it", "robot", "arm", "demo", "video", "demonstration")
        ):
            return True  # "the cube it grabs", "the one the robot picked"
        if (
            t.lemma in ("pick", "lift", "grab", "take", "grasp", "handle")
            and t.form != t.lemma
            and i + 1 < len(toks)
            and toks[i + 1].lemma in ("cube", "block", "one", "object")
        ):
            return True  # "the picked cube", "the lifted block"
    return r.has_lemma("video") and any(t.form in ("video's", "demonstration's") for t in toks)


@dataclass(frozen=True)
class Cues:
    """Evidence several families weigh, worked out once per reading."""

    n_sticks: int  # stick, pole, rod... mentioned
    swing_words: bool  # swing, sway, back and forth
    right_left: bool  # both sides named
    stops_cube: bool  # the cube is what is to stop
    manner_verbs: int  # distinct verbs of how a cube is moved (push, hook, pick...)


def cues(r: Reading) -> Cues:
    return Cues(
        n_sticks=sum(t.lemma in ("stick", "pole", "rod", "post", "pillar", "stake") for t in r.tokens),
        swing_words=bool(r.has_lemma("swing", "sway", "oscillate", "shuttle") or r.phrase("back", "and", "forth")),
        right_left=bool(r.has("right") and r.has("left")),
        stops_cube=_stops_cube(r),
        manner_verbs=len({t.lemma for t in r.tokens if t.lemma in _HOW_MOVED + ("pick",)}),
    )


@dataclass(frozen=True)
class GrammarRule:
    """A task family's rule: how much the text speaks for it, and the specification it compiles to."""

    family: str
    priority: int  # breaks a tie of evidence: the higher wins
    evidence: Callable[[Reading, Cues], float]
    build: Callable[[Reading], StateSpec]


#: family name -> its rule, filled by :func:`grammar_rule` (see ``docs/extending.md``)
GRAMMAR: dict[str, GrammarRule] = {}


def grammar_rule(family: str, *, priority: int, evidence: Callable[[Reading, Cues], float]):
    """Register the decorated builder (a :class:`Reading` -> :class:`StateSpec` function) as the rule of
    ``family``, with its ``evidence`` (a score from the reading and its :class:`Cues`) and a
    ``priority`` that decides a tie of evidence (unique; the higher wins)."""

    def register(build: Callable[[Reading], StateSpec]) -> Callable[[Reading], StateSpec]:
        known = GRAMMAR.get(family)
        if known is not None and (known.build.__module__, known.build.__qualname__) != (
            build.__module__,
            build.__qualname__,
        ):
            raise ValueError(f"grammar family {family!r} is registered twice")
        taken = {rule.priority: name for name, rule in GRAMMAR.items() if name != family}
        if priority in taken:
            raise ValueError(f"grammar rule {family!r}: priority {priority} is taken by {taken[priority]!r}")
        GRAMMAR[family] = GrammarRule(family, priority, evidence, build)
        return build

    return register


def families() -> tuple[str, ...]:
    """The registered families, highest priority first."""
    return tuple(sorted(GRAMMAR, key=lambda name: -GRAMMAR[name].priority))


def family_scores(r: Reading) -> dict[str, float]:
    """Evidence for each family, from every slot at once (positive and negative), by family name."""
    c = cues(r)
    return {name: GRAMMAR[name].evidence(r, c) for name in families()}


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
    return any(
        t.lemma in verbs
        and t.form == t.lemma
        and (k == 0 or sentence[k - 1].form in (",", ":", "then", "and", "please", "now", "you"))
        for k, t in enumerate(sentence)
    )


# nouns that name a moment, so that "that moment" points back at the press told before
_MOMENTS = frozenset({"moment", "point", "instant", "time", "event", "second", "stage"})
# verbs that turn a target away ("skip the one before the press")
_REFUSING = frozenset({"skip", "avoid", "ignore", "exclude", "disregard"})


def _refused(toks, i) -> bool:
    """The phrase that holds token ``i`` turns its target away: "skip the target it was placed on before
    the press", "not on the target from before the press, but ...".  A "not" counts only where it
    negates a place or a thing, never a verb ("do not place it anywhere but ...")."""
    start = max((k + 1 for k in range(i) if toks[k].form in ",;:.?!" or toks[k].lemma == "but"), default=0)
    span = toks[start:i]
    for k, x in enumerate(span):
        if x.lemma in _REFUSING:
            return True
        if (
            x.lemma in ("not", "never")
            and k + 1 < len(span)
            and span[k + 1].lemma in ("on", "onto", "to", "at", "in", "the", "that", "this", "one", "a")
        ):
            return True
    return False


# words that make a negation exclusive ("do not place it anywhere but on ..."): what follows is wanted
_EXCLUSIVE = frozenset({"but", "except", "anywhere", "other", "besides", "save", "only"})


def _negated_verb(toks, i) -> bool:
    """The verb that governs token ``i`` in the parse is negated before it ("do not put it on the target
    after the press", "the cube should never go to ..."), and ``i`` is not in a branch that the sentence
    affirms instead ("..., but to the one before") nor after an exclusive "anywhere but".  Needs the
    parse (:mod:`.syntax`); the lexical reader answers False."""
    if toks[i].head < 0:
        return False
    k, seen = i, set()
    if toks[i].dep == "mark" and toks[i].head != i:  # "after the button was pressed": skip the clause it opens
        seen.add(i)
        k = toks[i].head
        if toks[k].head == k:
            return False
        seen.add(k)
        k = toks[k].head
    while k not in seen:
        seen.add(k)
        t = toks[k]
        if t.dep == "conj" and any(x.head == t.head and x.dep == "cc" and x.lemma == "but" for x in toks):
            return False  # "not to the target after the press but to the one before"
        if t.lemma in ("of", "than") and any(x.head == k and x.lemma in ("instead", "rather") for x in toks):
            return True  # "instead of the target used before the press", "rather than the one after it"
        if t.pos in ("VERB", "AUX") and k != i and t.dep not in ("acl", "relcl"):  # not "the target used ..."
            negations = [x.index for x in toks if x.head == k and x.dep == "neg" and x.index < k]
            if not negations:
                return False
            return not any(x.lemma in _EXCLUSIVE for x in toks[negations[0] : i])
        if t.head == k:
            return False
        k = t.head
    return False


def _anchors(r: Reading) -> list[tuple[int, str]]:
    """Every (position, before / after) that :func:`_anchor` would accept, in text order."""
    toks = r.tokens
    out = []
    for i, t in enumerate(toks):
        if t.lemma in ("afterwards", "afterward", "thereafter"):
            # "after that", closing a clause that tells a past act: that act came after the one told before
            # ("afterwards, place the cube ..." orders the agent's own steps instead)
            told = [x for x in toks[:i] if x.clause == t.clause]
            if any(x.form in ("was", "were", "got", "had", "did") for x in told):
                if any(_press_mention(toks, x.index) and not _asked_press(toks, x.index) for x in told):
                    out.append((i, "before"))  # "the cube was placed, then the button was pressed right afterwards"
                elif any(x.lemma in _PLACE for x in told) and any(
                    _press_mention(toks, x.index) and not _asked_press(toks, x.index) for x in toks[:i]
                ):
                    out.append((i, "after"))  # "the button was pressed; the cube was placed right afterwards"
            continue
        than = i + 1 < len(toks) and toks[i + 1].lemma == "than"
        if t.lemma in ("before", "prior", "preceding", "precede") or (than and t.lemma in ("earlier", "sooner")):
            word = "before"
        elif (
            t.lemma in ("after", "following", "follow", "next", "since", "subsequent")
            or (than and t.lemma == "later")
            or (t.lemma == "once" and i + 1 < len(toks) and toks[i + 1].lemma == "the")
            or (t.lemma == "soon" and i and toks[i - 1].lemma == "as")
        ):  # "as soon as the button was pressed"
            word = "after"
        elif t.lemma in ("when", "while") and any(
            x.lemma in ("be", "sit", "rest", "lie", "stand", "stay") for x in toks[max(0, i - 3) : i]
        ):
            word = "before"  # "the target it was sitting on when the button was pressed"
        else:
            continue
        if (
            any(x.lemma in ("not", "never", "instead", "rather") for x in toks[max(0, i - 3) : i])
            or _refused(toks, i)
            or _negated_verb(toks, i)
        ):
            word = "after" if word == "before" else "before"  # "not the one before": the other one is wanted
        phrase = []
        for x in toks[i + 1 : i + 6]:
            if x.form == "(" and not phrase:
                continue  # "right_after(button_press)"
            if x.form in ",;:.?!()":
                break
            phrase.append(x)
        if any(_press_mention(toks, x.index) and not _asked_press(toks, x.index) for x in phrase):
            out.append((i, word))
            continue
        happened = [x for x in toks[:i] if _press_mention(toks, x.index) and not _asked_press(toks, x.index)]
        if not phrase and happened:  # "... the button is pressed, the target it was on the moment before"
            out.append((i, word))
        elif len(phrase) == 1 and phrase[0].lemma in ("it", "that", "this") and happened:
            out.append((i, word))  # "the button was pressed; the cube was dropped on a target straight after it."
        elif len(phrase) > 1 and phrase[0].lemma in ("that", "this") and phrase[1].lemma in _MOMENTS and happened:
            out.append((i, word))  # "a button gets pressed. Find the target it was placed on right before that moment"
        elif (
            phrase
            and phrase[0].lemma in ("that", "this", "it")
            and len(phrase) > 1
            and any(x in _sentence(toks, i) for x in happened)
            and not any(x.lemma in _PLACE for x in _sentence(toks, i) if x.index < i)
        ):
            out.append((i, word))  # "the button gets pressed, and right after that the cube is placed"
        elif any(x.clause == t.clause for x in happened) and any(x.lemma in _PLACE for x in phrase):
            out.append((i, "after" if word == "before" else "before"))  # "the press came right after it was placed"
    return out


#: words after which a verb's plain form is asked of the agent ("then move", "you should return")
_ASKING = (
    ",",
    ";",
    ":",
    ".",
    "(",
    "then",
    "and",
    "to",
    "you",
    "please",
    "should",
    "must",
    "now",
    "first",
    "finally",
    "also",
    "just",
    "will",
    "can",
    "could",
)


def _asked_at(r: Reading, verbs) -> list[int]:
    """Where one of ``verbs`` is asked of the agent: its plain form opening a clause or after "please",
    "then", "and", "to", "you", "should", "must" ("move the cube", "you should return it")."""
    toks = r.tokens
    return [
        i
        for i, t in enumerate(toks)
        if t.lemma in verbs and t.form == t.lemma and (toks[i - 1].form if i else ",") in _ASKING
    ]


def _asks(r: Reading, verbs) -> bool:
    return bool(_asked_at(r, verbs))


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
        if j >= 0 and toks[j].lemma in ("press", "push", "hit", "tap"):
            return _asked_press(toks, j)
        # "the button is to be pressed to stop": the press that the passive asks for
        ahead = next((k for k in range(i + 1, min(len(toks), i + 5)) if toks[k].lemma in ("press", "push")), None)
        if ahead is None or toks[i + 1].lemma not in ("be", "must", "should", "is", "shall", "will", "need", "have"):
            return False
        between = [x.form for x in toks[i + 1 : ahead]]
        if "be" in between and any(w in ("to", "must", "should", "shall", "will", "can", "needs") for w in between):
            return True  # "the button is to be pressed", "shall be pressed": a press still to come
        return _asked_press(toks, ahead)
    ahead = [x.lemma for x in toks[i + 1 : i + 6]]
    for word in ("to", "for"):
        if word in ahead and ahead[ahead.index(word) + 1 : ahead.index(word) + 2] in (["stop"], ["finish"], ["end"]):
            return True  # "pressing the button to stop": the agent's own last act
    if t.form not in ("press", "push", "hit", "tap"):
        return False  # pressed, pressing, presses: a press that happened or is described
    prev = toks[i - 1].form if i else ""
    if (
        prev in ("that", "this", "which")
        and i >= 2
        and toks[i - 2].lemma == "after"
        and i + 1 < len(toks)
        and (toks[i + 1].lemma in ("the", "a", "both", "each", "it") or "button" in toks[i + 1].concepts)
    ):
        return True  # "after that press the button" (but not "right after that press.")
    return i == 0 or prev in (
        ",",
        ";",
        ":",
        ".",
        "then",
        "and",
        "to",
        "you",
        "please",
        "we",
        "i",
        "finally",
        "first",
        "just",
        "also",
        "should",
        "afterwards",
        "afterward",
        "next",
        "lastly",
        "now",
        "subsequently",
    )


def _filled_into(r: Reading) -> bool:
    """Cubes go *into* something ("into the bin", "in the basket", "fill the container")."""
    toks = r.tokens
    for i, t in enumerate(toks):
        if t.lemma in ("into", "in", "inside") and any(
            x.lemma in _CONTAINERS or "bin" in x.concepts for x in toks[i + 1 : i + 4]
        ):
            before = [x.lemma for x in toks[max(0, i - 8) : i]]
            if any(b in _PLACE or b in ("go", "end", "cube", "block") for b in before):
                return True
    return r.has_lemma("fill", "load")


def _as_it_was(r: Reading) -> bool:
    """ "as it was moved", "the way it got there", "as the arm did": the same act, compared."""
    toks = r.tokens
    for i, t in enumerate(toks):
        if t.lemma in ("as", "way", "how", "like"):
            for x in toks[i + 1 : i + 5]:
                if x.form in ",;:.?!()":
                    break
                if x.lemma in _PLACE + _HOW_MOVED + ("do",) and (
                    x.form.endswith("ed") or x.form in ("did", "done", "got", "went")
                ):
                    return True
    return False


def _under(r: Reading) -> bool:
    """Something hides or lies under something, not "over and over" or "over again"."""
    toks = r.tokens
    for i, t in enumerate(toks):
        if not ({"hide", "under"} & t.concepts):
            continue
        after = [x.lemma for x in toks[i + 1 : i + 3]]
        if t.lemma == "over" and (
            after[:2] == ["and", "over"]
            or after[:1] in (["again"], ["time"])
            or [x.lemma for x in toks[max(0, i - 2) : i]] == ["over", "and"]
        ):
            continue
        return True
    return False


def _stops_cube(r: Reading) -> bool:
    """The cube is what is to stop ("stop the cube", "the cube stops", "stop it there"), not the task."""
    toks = r.tokens
    for i, t in enumerate(toks):
        if t.lemma not in ("stop", "halt", "freeze"):
            continue
        ahead = [x.lemma for x in toks[i + 1 : i + 3]]
        behind = [x.lemma for x in toks[max(0, i - 3) : i]]
        if (
            "cube" in ahead
            or "block" in ahead
            or "cube" in behind
            or (ahead[:1] == ["it"] and r.has("cube") and not any(x.lemma in _PICK for x in toks))
        ):
            return True
    return False


def _arrival_count(r: Reading) -> int | None:
    """ "the count of arrivals hits three", "arrival three": a cardinal that counts arrivals."""
    for n in r.numbers:
        if n.kind == "ordinal" and n.counts == "time":
            return n.value
    return None


# ------------------------------------------------------------------------------------------ the rules
# One rule per family: its evidence, then its builder.  Priorities are spaced by ten so that a new
# family can go between two others.


def _stick_route_evidence(r, c):
    L = r.has_lemma
    return (
        2.0 * L(*_ROUTE)
        + 1.0 * (c.n_sticks > 0)
        + 1.0 * (c.n_sticks > 1 or any(t.form in ("sticks", "poles", "rods") for t in r.tokens))
        + 0.5 * _demo_cue(r)
        - 3.0 * L(*_PATTERN_NOUNS)
    )


@grammar_rule("stick_route", priority=130, evidence=_stick_route_evidence)
def _stick_route(r):
    return StateSpec("stick_route", procedures=(Procedure("stick_route"),), uses_demonstration=True)


def _grid_route_evidence(r, c):
    L = r.has_lemma
    return 3.0 * L(*_PATTERN_NOUNS) + 1.5 * L(*_TRACE) + 1.0 * (c.n_sticks > 0) + 0.5 * _demo_cue(r) - 2.0 * L(*_ROUTE)


@grammar_rule("grid_route", priority=120, evidence=_grid_route_evidence)
def _grid_route(r):
    return StateSpec("grid_route", procedures=(Procedure("grid_route"),), uses_demonstration=True)


def _insertion_evidence(r, c):
    L = r.has_lemma
    return (
        3.0 * r.has("peg")
        + 1.5 * L("insert", "plug")
        + 1.0 * L("side")
        + 1.0 * L("end")
        + 2.0 * (L("end") and L("side") and L("box"))
        - 1.5 * (L(*_MANNER) and not L("insert", "side"))
    )


@grammar_rule("insertion", priority=110, evidence=_insertion_evidence)
def _insertion(r):
    return StateSpec(
        "insertion",
        relations=(EntityRelation("handled_in_demo", source="demonstration"),),
        procedures=(Procedure("insertion"),),
        uses_demonstration=True,
    )


def _manner_evidence(r, c):
    L = r.has_lemma
    return (
        3.0 * L(*_MANNER)
        + 2.0 * (c.manner_verbs >= 2)
        + 1.0 * r.phrase("as", "the", "arm", "do")
        + 1.0 * (r.phrase("the", "arm", "do") or r.phrase("just", "as"))
        + 1.5 * L(*_COPY)
        + 2.0 * _as_it_was(r)
        + 0.5 * L("cube")
        + 0.5 * L("target")
        + 0.5 * _demo_cue(r)
        - 3.0 * r.has("button")
        - 3.0 * c.right_left
        - 3.0 * (r.has("peg") and L("side", "end", "insert"))
        - 2.0 * L(*_ROUTE)
        - 1.0 * (c.n_sticks > 0)
    )


@grammar_rule("manner", priority=100, evidence=_manner_evidence)
def _manner(r):
    return StateSpec("manner", procedures=(Procedure("manner"),), uses_demonstration=True)


def _placement_sequence_evidence(r, c):
    L = r.has_lemma
    return (
        3.0 * (r.ordinal is not None)
        + 1.0 * L(*_PLACE, "placement")
        + 1.0 * r.has("target")
        + 1.0 * _demo_cue(r)
        - 3.0 * r.has("button")
        - 3.0 * L(*_CONTAINERS)
        - 2.0 * (not r.has("target") and not _names_a_placement(r))
        - 2.0 * L(*_ARRIVE[:6]) * (not L(*_PLACE[:5]))
    )


def _names_a_placement(r: Reading) -> bool:
    """The text names the place by the act, with no noun for the target: "repeat placement number 3",
    "put it where the video placed it third"."""
    toks = r.tokens
    return r.has_lemma("placement") or any(
        t.lemma in ("where", "there") and any(x.lemma in _PLACE for x in toks[max(0, t.index - 3) : t.index + 4])
        for t in toks
    )


def _asked_ordinal(r: Reading) -> int | None:
    """The k of the placement asked for.  Where the text gives several ordinals (a numbering explained,
    then used: "the first one is number 1, the next number 2 ... place it on target number 2"), the one
    in the sentence that asks for the placement."""
    ordinals = [n for n in r.numbers if n.kind == "ordinal" and n.counts]
    if len({n.value for n in ordinals}) > 1:
        asked = [n.value for n in ordinals if _asks_in_sentence(r.tokens, n.index, _PLACE)]
        if len(set(asked)) == 1:
            return asked[0]
    return r.ordinal


@grammar_rule("placement_sequence", priority=90, evidence=_placement_sequence_evidence)
def _placement_sequence(r):
    k = _asked_ordinal(r)
    return StateSpec(
        "placement_sequence",
        relations=(EntityRelation("placed_on", r.colors[:1], "demonstration", track_motion=True),),
        procedures=(Procedure("placement_sequence", ordinal=k),),
        uses_demonstration=True,
        missing=() if k is not None else ("which placement (an ordinal: 'the second target')",),
    )


def _placement_button_evidence(r, c):
    L = r.has_lemma
    return (
        -9.0 * (not r.has("button"))
        + 1.0 * r.has("button")
        + 3.0 * bool(_anchor(r))
        + 1.0 * L(*_PLACE)
        + 1.0 * r.has("target")
        + 1.5 * _demo_cue(r)
        - 3.0 * (not _demo_cue(r))  # the placement is the video's: without one, "after" orders our own steps
        - 3.0 * L(*_CONTAINERS)
        - 2.0 * L(*_HIGHLIGHT)
        - 2.0 * (r.repetitions is not None)
        - 3.0 * c.swing_words
        - 2.0 * c.right_left
        - 2.0 * c.stops_cube
        - 2.0 * (not r.has("target"))
    )


@grammar_rule("placement_button", priority=80, evidence=_placement_button_evidence)
def _placement_button(r):
    rel = _anchor(r)
    return StateSpec(
        "placement_button",
        relations=(EntityRelation("placed_on", r.colors[:1], "demonstration", track_motion=True),),
        procedures=(Procedure("placement_sequence", anchor="button_press", relative=rel),),
        uses_demonstration=True,
        missing=() if rel else ("before or after the button press",),
    )


#: words that ask for more than one of an act without saying how many
_REPEATING = ("time", "repeat", "repeatedly", "several", "multiple", "many", "few", "some", "number", "count", "cycle")


def _repick_evidence(r, c):
    L = r.has_lemma
    return (
        1.0 * L(*_PICK)
        + 0.5 * r.has("cube")
        + 1.5 * (L("same") or r.phrase("that", "cube") or r.phrase("that", "block"))
        + 2.0 * (_picked_before(r) or _demo_object(r))
        + 1.0 * _demo_cue(r)
        - 2.0 * r.has("target")
        - 3.0 * L(*_CONTAINERS)
        - 3.0 * L(*_HIGHLIGHT)
        - 3.0 * r.has("bin")
        - 3.0 * r.has("peg")
        - 2.0 * (c.n_sticks > 0)
        - 2.0 * (L("end") and L("side") and L("box"))
    )


@grammar_rule("repick", priority=70, evidence=_repick_evidence)
def _repick(r):
    n = r.repetitions
    if n is None and r.any("again"):
        n = 1  # "pick it up again", "one more time"
    if n is None and _asks(r, _PICK) and not r.numbers and not r.has_lemma(*_REPEATING):
        n = 1  # "pick up the same cube as in the video, then press the button": one pick, as asked
    return StateSpec(
        "repick",
        relations=(EntityRelation("handled_in_demo", source="demonstration", track_motion=True),),
        counters=(ProgressCounter("repick", target=n, then="press_button"),),
        uses_demonstration=True,
        missing=() if n is not None else ("how many times to pick the cube up",),
    )


def _highlight_evidence(r, c):
    L = r.has_lemma
    return 4.0 * L(*_HIGHLIGHT) + 1.0 * L(*_PICK) + 0.5 * r.has("button") - 2.0 * L(*_CONTAINERS)


@grammar_rule("highlight", priority=60, evidence=_highlight_evidence)
def _highlight(r):
    counters = []
    picks = [t.index for t in r.tokens if t.lemma in _PICK]
    presses = [t.index for t in r.tokens if "button" in t.concepts or t.lemma == "press"]
    asked_picks = _asked_at(r, _PICK)
    first_press = (
        bool(presses)
        and bool(picks)
        and (
            min(presses) < min(picks)
            or r.phrase("button", "first")
            or r.has_lemma("first", "begin", "start", "after", "once")
            or any(r.tokens[i - 1].lemma == "before" for i in picks if i)
            or bool(asked_picks)
            and min(presses) < min(asked_picks)
        )
    )
    if first_press:
        counters.append(ProgressCounter("button_press", target=1))
    # once every marked cube is picked, the button is all that is left to do
    counters.append(ProgressCounter("pick_marked", target=None, then="press_button"))
    return StateSpec(
        "highlight",
        relations=(EntityRelation("highlighted", source="live", track_motion=True),),
        counters=tuple(counters),
    )


def _unmask_evidence(r, c):
    L = r.has_lemma
    return (
        -3.0 * bool(r.color_counts)
        - 2.0 * _filled_into(r)
        + 3.0 * L(*_CONTAINERS)
        + 1.5 * (L("box") and _under(r))
        + 1.5 * _under(r)
        + 1.0 * bool(r.colors)
        + 0.5 * L(*_PICK)
        - 3.0 * r.has("peg")
        - 2.0 * L(*_HIGHLIGHT)
        - 2.0 * r.has("bin") * (not L(*_CONTAINERS))
    )


@grammar_rule("unmask", priority=50, evidence=_unmask_evidence)
def _unmask(r):
    colors = r.colors
    counters = []
    buttons = r.button_count
    if buttons:
        counters.append(ProgressCounter("button_press", target=min(buttons, 2)))
    source = "live" if counters or not _demo_cue(r) else "demonstration"
    return StateSpec(
        "unmask",
        relations=(EntityRelation("hidden_under", colors, source, track_motion=True),),
        counters=tuple(counters),
        uses_demonstration=source == "demonstration",
        missing=() if colors else ("the colour of the hidden cube",),
    )


def _stop_cube_evidence(r, c):
    L = r.has_lemma
    return (
        1.5 * L("stop")
        + 1.5 * c.stops_cube
        + 1.5 * (L(*_ARRIVE[:9]) or r.phrase("get", "there") or r.phrase("get", "to"))
        + 2.0 * (r.ordinal is not None or _arrival_count(r) is not None)
        + 0.5 * r.has("target")
        + 0.5 * r.has("cube")
        - 3.0 * L(*_PICK)
        - 3.0 * _asks(r, _PLACE[:13])
        - 3.0 * (not r.has("button") and not L("stop", "halt", "freeze"))
        - 2.0 * c.right_left
    )


@grammar_rule("stop_cube", priority=40, evidence=_stop_cube_evidence)
def _stop_cube(r):
    k = r.ordinal if r.ordinal is not None else _arrival_count(r)
    return StateSpec(
        "stop_cube",
        counters=(ProgressCounter("visit", target=k, then="press_button"),),
        missing=() if k is not None else ("which arrival at the target to stop on",),
    )


def _bin_fill_evidence(r, c):
    L = r.has_lemma
    return (
        3.0 * r.has("bin")
        + 2.5 * bool(r.color_counts)
        + 1.5 * _filled_into(r)
        + 0.5 * L(*_PLACE)
        - 2.0 * r.has("target")
        - 1.0 * L(*_CONTAINERS)
    )


@grammar_rule("bin_fill", priority=30, evidence=_bin_fill_evidence)
def _bin_fill(r):
    per = r.color_counts
    return StateSpec(
        "bin_fill",
        counters=(
            ProgressCounter(
                "deposit", target=sum(per.values()) or None, per_color=tuple(sorted(per.items())), then="press_button"
            ),
        ),
        missing=() if per else ("how many cubes of which colour",),
    )


def _swing_evidence(r, c):
    L = r.has_lemma
    return (
        3.0 * c.swing_words * (c.right_left or L(*_PICK))
        + 2.0 * c.right_left
        + 1.0 * r.has("target")
        + 0.5 * L(*_PICK)
        - 2.0 * L(*_ARRIVE[:4]) * (not L(*_PICK))
    )


@grammar_rule("swing", priority=20, evidence=_swing_evidence)
def _swing(r):
    n = r.repetitions
    if n is None and not r.has_lemma("repeat", "repeatedly"):
        n = 1
    colors = r.colors
    return StateSpec(
        "swing",
        counters=(ProgressCounter("swing", target=n, then="put_down_then_press"),),
        relations=(EntityRelation("handled", colors[:1]),) if colors else (),
        missing=() if n is not None else ("how many swings",),
    )


def _pick_times_evidence(r, c):
    L = r.has_lemma
    return (
        1.0 * L(*_PICK)
        + 1.0 * (L(*_PLACE) or L("onto"))  # 'the red cube onto the target': the move said by its goal alone
        + 1.5 * r.has("target")
        + 0.5 * r.has("cube")
        + 1.0 * (r.repetitions is not None)
        - 3.0 * c.right_left
        - 2.0 * _demo_cue(r)
        - 2.0 * c.swing_words
        - 3.0 * L(*_CONTAINERS)
        - 3.0 * L(*_HIGHLIGHT)
        - 3.0 * r.has("bin")
        - 3.0 * c.stops_cube
    )


@grammar_rule("pick_times", priority=10, evidence=_pick_times_evidence)
def _pick_times(r):
    n = r.repetitions or 1
    colors = r.object_colors
    return StateSpec(
        "pick_times",
        counters=(ProgressCounter("pick_place", target=n, then="press_button"),),
        relations=(EntityRelation("handled", colors[:1]),) if colors else (),
    )


_COUNT_BY = (
    ("as", "many"),
    ("as", "often"),
    ("so", "many"),
    ("so", "often"),
    ("for", "each"),
    ("for", "every"),
    ("number", "of"),
    ("how", "many"),
    ("per",),
    ("count", "of"),
    ("one", "for"),
    ("match",),
    ("equal",),
    ("correspond",),
    ("however", "many"),
    ("however", "often"),
    ("same", "as"),
    ("fewer", "than"),
)


_BEFORE_NOUN = (
    "of",
    "to",
    "with",
    "the",
    "a",
    "an",
    "those",
    "these",
    "its",
    "their",
    "single",
    "little",
    "small",
    "one",
    "tiny",
    "round",
    "flat",
)
_COUNT_AS_MANY = (
    ("as", "many"),
    ("as", "often"),
    ("so", "many"),
    ("so", "often"),
    ("how", "many"),
    ("however", "many"),
    ("however", "often"),
    ("number", "of"),
    ("same", "as"),
    ("fewer", "than"),
)


def _shown_tally(r: Reading) -> bool:
    """The count is that of things on show ("as many times as there were red discs", "once for every
    dot", "one cycle per disc", "how many discs were there? ... that many times", "x tally")."""
    toks = r.tokens
    lemmas = [t.lemma for t in toks]
    for i, t in enumerate(toks):
        if t.lemma == "tally":
            return True
        for cue in _COUNT_BY:
            if tuple(lemmas[i : i + len(cue)]) != cue:
                continue
            if cue not in _COUNT_AS_MANY:
                # "for every <noun>" counts the noun that follows it, past "of the", colours and
                # adjectives: "for each of the red discs", not "for every placement on the marker"
                noun = next(
                    (x for x in toks[i + len(cue) :] if x.lemma not in _BEFORE_NOUN and "color" not in x.concepts), None
                )
                if noun is not None and "tally" in noun.concepts:
                    return True
                continue
            for x in toks[i + len(cue) : i + len(cue) + 24]:  # "as many times as ... discs": the sentence
                if x.form in (".", ";", "?", "!"):
                    break
                if "tally" in x.concepts:
                    return True
        if (
            t.lemma in ("each", "every")
            and i
            and lemmas[i - 1] == "for"
            and (
                lemmas[i + 1 : i + 2] in ([","], ["one"]) or lemmas[i + 1 : i + 3] in (["of", "them"], ["of", "those"])
            )
            and any("tally" in x.concepts for x in toks[:i])
        ):
            return True  # "mark the red discs ...; for each, lift the cube", "once for each of them"
        if (
            t.lemma in ("each", "every")
            and any("tally" in x.concepts for x in toks[i + 1 : i + 3])
            and any(x.lemma in ("time", "once") for x in _sentence(toks, i) if x.index > i)
        ):
            return True  # "every red circle ... means one more time you pick up the cube"
        if (
            t.lemma in ("that", "so", "however", "this")
            and lemmas[i + 1 : i + 2] in (["many"], ["often"], ["much"], ["number"])
            and any("tally" in x.concepts for x in toks[:i])
        ):
            return True  # "how many discs were there? ... that many times", "... this much times"
        if (
            len(t.form) == 1
            and t.form not in ("a", "i")
            and (lemmas[i + 1 : i + 2] == ["time"] or lemmas[max(0, i - 2) : i] == ["repeat", "("])
            and any(
                x.form == t.form
                and x.index != i
                and any(y.lemma == "equal" for y in toks[max(0, x.index - 2) : x.index + 3])
                and any("tally" in y.concepts for y in _sentence(toks, x.index))
                for x in toks
            )
        ):
            return True  # "count the red discs at the start (= N) ... N times"
        if (t.lemma, lemmas[i + 1 : i + 2]) in (("how", ["many"]), ("their", ["number"])) and any(
            "tally" in x.concepts and x.form.endswith("s") for x in _sentence(toks, i) if x.index < i
        ):
            return True  # "look at the red disks ..., because their number tells you how many times"
        if (
            t.lemma == "time"
            and any("tally" in x.concepts for x in toks[i + 1 : i + 3])
            and all("tally" in x.concepts or "color" in x.concepts for x in toks[i + 1 : i + 3][:1])
        ):
            return True  # "(times = red dots at the outset)"
    return False


def _tally_evidence(r, c):
    L = r.has_lemma
    shown = _shown_tally(r)
    # the marks were on show at the start: a count of them is no count told ("three times"), no
    # highlight ("each cube marked with a white spot") and no stop at a visit
    at_start = r.any("first", "past") or L("outset", "initial", "dawn")
    return (
        1.0 * L(*_PICK)
        + 1.0 * L(*_PLACE)
        + 1.5 * r.has("target")
        + 0.5 * r.has("cube")
        + 4.0 * (shown and at_start)
        - 4.0 * (not shown)
        - 3.0 * ((r.repetitions or 1) > 1)
        - 3.0 * L("highlight", "white", "glow", "illuminate", "spotlight")
        - 3.0 * c.right_left
        - 2.0 * c.swing_words
        - 3.0 * L(*_CONTAINERS)
        - 3.0 * r.has("bin")
        - 3.0 * c.stops_cube
    )


@grammar_rule("tally", priority=15, evidence=_tally_evidence)
def _tally(r):
    colors = r.object_colors
    return StateSpec(
        "tally",
        counters=(ProgressCounter("pick_place", target=None, then="press_button", target_source="scene"),),
        relations=(EntityRelation("handled", colors[:1]),) if colors else (),
    )


#: the families, highest priority first (the order that breaks a tie of evidence)
FAMILIES = families()
