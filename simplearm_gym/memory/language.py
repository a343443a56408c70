"""The instruction reader: one reading of an instruction's words, shared by everything that reads it.

:func:`read_instruction` turns free text into a :class:`Reading`: the words, corrected for typing
slips against a lexicon of the acts and objects of tabletop memory tasks, reduced to lemmas, tagged
with concepts (``press``, ``container``, ``video``...), and the slots read off them (the cube colours
in the order they are named, counts of repetitions, an ordinal, before/after an event, how many
buttons).  The state-specification compiler (:mod:`.spec`) chooses a family by weighing the evidence
of all of these, and the task composers take their colours and counts from the same reading, so a
rewording that one of them understands is understood by all.

Nothing here knows a task: the lexicon is a vocabulary of the domain (verbs of manipulation, kinds
of objects, words that point back at a demonstration), not of any instruction template.

    >>> r = read_instruction("Before you lift the cup concealing the blue block, push the button once.")
    >>> r.colors, r.has("container"), r.has("press"), r.button_count
    (('blue',), True, True, 1)
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from contextlib import contextmanager
from functools import lru_cache

from . import syntax
from .syntax import english_lemma, parse, regular_forms

COLORS = ("red", "green", "blue")
NUMBER_WORDS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")
ORDINAL_WORDS = (
    "zeroth",
    "first",
    "second",
    "third",
    "fourth",
    "fifth",
    "sixth",
    "seventh",
    "eighth",
    "ninth",
    "tenth",
)
MULTIPLIERS = {"once": 1, "twice": 2, "thrice": 3}

# ------------------------------------------------------------------------------------------ the lexicon
#: concept -> lemmas (single words).  A lemma may carry several concepts.
LEXICON: dict[str, tuple[str, ...]] = {
    "press": ("press", "push", "hit", "tap", "click", "depress", "activate", "trigger", "punch", "smash"),
    "button": ("button", "switch"),
    "pick": (
        "pick",
        "lift",
        "grab",
        "take",
        "grasp",
        "raise",
        "collect",
        "get",
        "hold",
        "grip",
        "remove",
        "seize",
        "retrieve",
        "fetch",
        "uncover",
        "reveal",
        "open",
    ),
    "place": (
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
        "stack",
        "land",
        "rest",
        "position",
        "return",
        "deliver",
    ),
    "container": ("container", "cup", "bowl", "box", "cover", "lid", "mug", "vessel", "shell", "jar"),
    "hide": ("hide", "conceal", "cover", "contain", "shield", "mask", "house", "keep"),
    "under": ("under", "beneath", "underneath", "below", "inside", "within", "over"),
    "bin": ("bin", "basket", "tray", "bucket", "hole", "fill", "trash"),
    "cube": ("cube", "block", "brick", "box"),
    "target": ("target", "goal", "marker", "pad", "spot", "disc", "disk", "circle", "mark", "zone", "plate"),
    "video": (
        "video",
        "vid",
        "recording",
        "clip",
        "footage",
        "demonstration",
        "demo",
        "watch",
        "see",
        "show",
        "view",
        "observe",
        "film",
        "replay",
        "record",
        "saw",
        "seen",
    ),
    "past": ("before", "previously", "earlier", "prior", "already", "formerly", "originally"),
    "same": ("same", "identical", "exact", "very", "that", "matching", "equal"),
    "again": ("again", "more", "anew", "back", "redo", "repeat", "retrace", "once", "re", "additional", "extra"),
    "repeat": ("repeat", "repeatedly", "total", "altogether", "each", "every", "over", "cycle", "round", "loop"),
    "stop": ("stop", "halt", "freeze", "finish", "end"),
    "arrive": (
        "reach",
        "arrive",
        "arrival",
        "visit",
        "pass",
        "land",
        "hit",
        "touch",
        "cross",
        "show",
        "enter",
        "come",
        "get",
    ),
    "time": ("time", "visit", "arrival", "pass", "occasion", "crossing", "landing", "go"),
    "swing": ("swing", "sway", "oscillate", "shuttle", "alternate"),
    "right": ("right", "rightmost"),
    "left": ("left", "leftmost"),
    "highlight": ("highlight", "light", "lit", "glow", "illuminate", "mark", "flash", "spotlight", "white"),
    "stick": ("stick", "pole", "rod", "post", "pillar", "stake", "peg"),
    "pattern": ("pattern", "trace", "retrace", "draw", "grid", "shape", "lock"),
    "route": ("path", "route", "navigate", "around", "steer", "weave", "course", "trajectory", "wind", "circle"),
    "peg": ("peg", "pin", "dowel"),
    "insert": ("insert", "slide", "plug", "fit", "stick", "push", "into"),
    "end": ("end", "tip", "extremity"),
    "side": ("side", "face", "opening", "slot", "hole"),
    "manner": (
        "manner",
        "way",
        "method",
        "technique",
        "fashion",
        "style",
        "approach",
        "strategy",
        "mode",
        "motion",
        "movement",
        "maneuver",
        "manoeuvre",
        "kind",
    ),
    "how_moved": ("push", "hook", "drag", "slide", "roll", "pick", "lift", "shove", "nudge", "pull"),
    "before": ("before", "prior", "preceding", "precede", "ahead", "earlier"),
    "after": ("after", "following", "follow", "next", "subsequent", "subsequently", "later", "since"),
    "first": ("first", "begin", "start", "initially", "firstly"),
    "last": ("last", "finally", "lastly", "eventually", "final", "finish"),
    "both": ("both", "two", "pair", "each"),
    "order": ("order", "sequence", "position", "number", "series", "succession"),
    # things on show whose number is a count: "as many times as there were red discs"
    "tally": (
        "tally",
        "disc",
        "disk",
        "dot",
        "spot",
        "circle",
        "marker",
        "mark",
        "light",
        "lamp",
        "token",
        "chip",
        "puck",
        "sticker",
        "blob",
        "patch",
    ),
    # words of counting by something, known so that the typo corrector leaves them ("match" is no "watch")
    "count_by": ("match", "equal", "correspond", "determine", "per"),
}
#: words of the instructions that carry no concept but must not be "corrected" into one
FUNCTION_WORDS = frozenset(
    """
a an the it its it's this that these those them they their there then than and or but nor so if
when whenever while until till as at by for from in into onto on of off out up down to with without
over under above across along through toward towards away about near next beside between behind
is are was were be been being am do does did done doing have has had having will would should shall
can could may might must need needs needed want wants like please you your yours yourself i me my we
our us he she his her robot arm gripper hand table all any some every each one none many much more
most few fewer less several other another which whichever what who whom whose where how why whole only just
right exactly precisely carefully closely quickly slowly gently attention careful close look care
also too very now here again ever still yet once twice thrice not no yes so such same own
make sure let lets keep going job task goal aim used using use work figure out identify recall
remember note notice count counting number times time step steps thing things way ways
moves moving moved done do doing completed complete perform performed performing attached fixed
mounted upright several earliest latest last first second third whether either lit lightly
come came comes coming gone went go goes got gets getting seen saw shown shows showed showing
forth back such re ever even though although because since unless whereas whether same both
play receive select choose list area anything something expect test result detail matter
manipulate index however whatever rep repetition handle rank happen occupy
never nowhere anywhere everywhere somewhere nothing
""".split()
)
#: irregular forms -> lemma
IRREGULAR = {
    "hid": "hide",
    "hidden": "hide",
    "took": "take",
    "taken": "take",
    "got": "get",
    "gotten": "get",
    "went": "go",
    "gone": "go",
    "saw": "see",
    "seen": "see",
    "shown": "show",
    "held": "hold",
    "drew": "draw",
    "drawn": "draw",
    "came": "come",
    "lit": "light",
    "brought": "bring",
    "laid": "lay",
    "lain": "lie",
    "did": "do",
    "done": "do",
    "made": "make",
    "put": "put",
    "set": "set",
    "hit": "hit",
    "cut": "cut",
    "left": "left",
    "wound": "wind",
    "ran": "run",
    "gave": "give",
    "given": "give",
    "kept": "keep",
    "stuck": "stick",
    "swung": "swing",
    "fed": "feed",
    "was": "be",
    "were": "be",
    "is": "be",
    "are": "be",
    "been": "be",
    "has": "have",
    "had": "have",
    "ones": "one",
    "boxes": "box",
    "lying": "lie",
    "anywhere": "anywhere",
    "its": "its",
    "this": "this",
    "thus": "thus",
    "press": "press",
    "pass": "pass",
    "across": "across",
    "previously": "previously",
    "repeatedly": "repeatedly",
    "lastly": "lastly",
    "finally": "finally",
    "firstly": "firstly",
    "initially": "initially",
    "subsequently": "subsequently",
    "placements": "placement",
    "arrivals": "arrival",
    "visits": "visit",
    "swings": "swing",
    "times": "time",
}
#: shorthand and common misspellings that are other words or more than one edit away -> the word meant
SHORTHAND = {
    "vid": "video",
    "vids": "videos",
    "btn": "button",
    "btns": "buttons",
    "tgt": "target",
    "tgts": "targets",
    "pls": "please",
    "plz": "please",
    "manor": "manner",
    "pickup": "pick",
    "pickups": "picks",
    "evry": "every",
}
_TOKEN = re.compile(r"\d+(?:st|nd|rd|th)\b|\d+|[a-z]+(?:'[a-z]+)?|[,;:.?!()]")
_ORDINAL_DIGITS = re.compile(r"(\d+)(?:st|nd|rd|th)")
_BOUNDARY = frozenset(",;:.?!()")
#: plural nouns that name no kind of object ("red things"): after a colour, things on show to count
_GENERIC_PLURALS = frozenset(("things", "objects", "items", "ones", "shapes"))


def _inflections(lemma: str) -> set[str]:
    """Regular English forms of a lemma (verb and noun endings), and its adverb in -ly."""
    return {lemma, lemma + "ly"} | regular_forms(lemma)


@lru_cache(maxsize=1)
def _tables():
    """(form -> lemma, lemma -> concepts, vocabulary of known forms)."""
    concepts: dict[str, set[str]] = {}
    for concept, lemmas in LEXICON.items():
        for lemma in lemmas:
            concepts.setdefault(lemma, set()).add(concept)
    concepts.update({c: concepts.get(c, set()) | {"color"} for c in COLORS})
    form_to_lemma: dict[str, str] = {}
    extra = set(FUNCTION_WORDS) | set(NUMBER_WORDS) | set(ORDINAL_WORDS) | set(MULTIPLIERS) | set(COLORS)
    extra |= {"placement", "hook", "rigid", "table", "object", "objects", "item", "side", "sides", "which"}
    for lemma in concepts:  # a lemma of the lexicon is its own lemma, before any inflection of another
        form_to_lemma[lemma] = lemma
    for lemma in sorted(concepts):
        for form in sorted(_inflections(lemma)):
            form_to_lemma.setdefault(form, lemma)
    for word in sorted(extra):  # then the other words, unless they are a lexicon word's inflection
        form_to_lemma.setdefault(word, word)
    for word in sorted(extra):
        for form in sorted(_inflections(word)):
            form_to_lemma.setdefault(form, word)
    form_to_lemma.update(IRREGULAR)
    return form_to_lemma, {k: frozenset(v) for k, v in concepts.items()}, frozenset(form_to_lemma)


def _damerau_one(a: str, b: str) -> bool:
    """True when ``a`` becomes ``b`` by one insertion, deletion, substitution or swap of neighbours."""
    if a == b or abs(len(a) - len(b)) > 1:
        return False
    if len(a) == len(b):
        diff = [i for i in range(len(a)) if a[i] != b[i]]
        return len(diff) == 1 or (
            len(diff) == 2 and diff[1] == diff[0] + 1 and a[diff[0]] == b[diff[1]] and a[diff[1]] == b[diff[0]]
        )
    short, long_ = (a, b) if len(a) < len(b) else (b, a)
    i = 0
    while i < len(short) and short[i] == long_[i]:
        i += 1
    return short[i:] == long_[i + 1 :]


def _edit_distance(a: str, b: str, limit: int) -> int:
    """Edits (insertions, deletions, substitutions, swaps of neighbours) from ``a`` to ``b``, or
    ``limit + 1`` once more than ``limit`` are needed."""
    if abs(len(a) - len(b)) > limit:
        return limit + 1
    prev2, prev = None, list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        row = [i] + [0] * len(b)
        for j in range(1, len(b) + 1):
            row[j] = min(prev[j] + 1, row[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1]))
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                row[j] = min(row[j], prev2[j - 2] + 1)
        if min(row) > limit:
            return limit + 1
        prev2, prev = prev, row
    return prev[-1]


def _two_slips_away(word: str, form_to_lemma: dict) -> list[str]:
    """Forms of one lexicon lemma two slips from a long word ("highlited" for "highlighted"); none when
    the forms that near belong to different lemmas, which would make the reading a guess."""
    _, concepts, _ = _tables()
    near = [
        v
        for v in form_to_lemma
        if len(v) >= 7 and v[0] == word[0] and form_to_lemma[v] in concepts and _edit_distance(word, v, 2) <= 2
    ]
    if len({form_to_lemma[v] for v in near}) != 1:
        return []
    return sorted(near, key=lambda v: (abs(len(v) - len(word)), v))[:1]


def _slip_kind(slip: str, word: str) -> int:
    """How likely ``slip`` is a slip for ``word`` (one edit apart), lower first: neighbours swapped, a
    letter doubled, a letter dropped, a letter added, a letter replaced (the only kind that loses one)."""
    if len(slip) == len(word):
        return 0 if sorted(slip) == sorted(word) else 4
    if len(slip) > len(word):
        doubled = any(slip[i] == slip[i + 1] and slip[:i] + slip[i + 1 :] == word for i in range(len(slip) - 1))
        return 1 if doubled else 3
    return 2


#: words whose slip costs a slot: preferred among the corrections of a typing slip
SLOT_WORDS = frozenset(COLORS + NUMBER_WORDS[1:] + ORDINAL_WORDS[1:] + ("before", "after", "time", "times"))


@lru_cache(maxsize=4096)
def correct(word: str) -> str:
    """The known form a typing slip stands for (one edit away, a unique best match), else the word."""
    form_to_lemma, _, vocabulary = _tables()
    if word in vocabulary or not word.isalpha() or len(word) < 3:
        return word
    if len(word) >= 5 and english_lemma(word) is not None:
        return word  # a real word the lexicon lacks ("chose", "shook"), not a slip for one it has
    near = [v for v in vocabulary if v[0] == word[0] or len(word) >= 5]
    near = [v for v in near if _damerau_one(word, v)]
    if len(word) <= 4:  # short words are often other real words: only a swap of neighbours ("teh", "sied"),
        # or a letter dropped or doubled in a slot word ("blu", "gren", "thrd")
        near = [
            v
            for v in near
            if (len(v) == len(word) and sorted(v) == sorted(word)) or (v in SLOT_WORDS and len(v) != len(word))
        ]
    if not near and len(word) >= 8:
        near = _two_slips_away(word, form_to_lemma)
    if not near:
        return word
    # prefer the words that fill slots (a colour, a count, an ordinal, the press's before or after), then
    # words of the lexicon's concepts, then the shortest lemma distance, then alphabetical order
    _, concepts, _ = _tables()
    near.sort(
        key=lambda v: (
            v not in SLOT_WORDS,
            form_to_lemma[v] not in concepts,
            v[0] != word[0],  # slips rarely hit the first letter: "hidding" is "hiding", not "lidding"
            v not in FUNCTION_WORDS,
            _slip_kind(word, v),  # "containr" is "container" (a letter dropped), not "contains"
            v,
        )
    )
    return near[0]


@dataclass(frozen=True)
class Token:
    text: str  # as written (lower case)
    form: str  # after typo correction
    lemma: str
    concepts: frozenset
    index: int
    clause: int  # which clause (split at , ; : . ? ! and at "then") the token is in
    pos: str = ""  # part of speech, from the parse ("" for the lexical reader)
    dep: str = ""  # dependency label, from the parse
    head: int = -1  # index of the syntactic head (a root is its own head); -1 without a parse


@dataclass(frozen=True)
class Number:
    """A number in the text: what it counts, read from the words around it."""

    value: int
    index: int
    kind: str  # cardinal | ordinal | multiplier (once, twice, N times)
    counts: str = ""  # the noun or role it attaches to: time, color, button, target, ...


@dataclass(frozen=True)
class Reading:
    """What the instruction says, in slots; see :func:`read_instruction`."""

    text: str
    tokens: tuple[Token, ...] = ()
    numbers: tuple[Number, ...] = ()
    corrections: tuple[tuple[str, str], ...] = ()  # (as written, read as)
    lemmas: frozenset = field(default=frozenset())
    concepts: frozenset = field(default=frozenset())
    parser: str = "lexical"  # "syntax" where spaCy parsed the words (see :mod:`.syntax`)

    # -- evidence -------------------------------------------------------------------------------------
    def has(self, *concepts: str) -> bool:
        """Whether every one of ``concepts`` occurs."""
        return all(c in self.concepts for c in concepts)

    def any(self, *concepts: str) -> bool:
        return any(c in self.concepts for c in concepts)

    def has_lemma(self, *lemmas: str) -> bool:
        return any(lemma in self.lemmas for lemma in lemmas)

    def phrase(self, *lemmas: str) -> bool:
        """Whether the lemmas occur in a row."""
        seq = [t.lemma for t in self.tokens]
        n = len(lemmas)
        return any(tuple(seq[i : i + n]) == lemmas for i in range(len(seq) - n + 1))

    def positions(self, concept: str) -> list[int]:
        return [t.index for t in self.tokens if concept in t.concepts]

    # -- slots ------------------------------------------------------------------------------------------
    @property
    def colors(self) -> tuple[str, ...]:
        """The cube colours named, in order of first mention."""
        return tuple(dict.fromkeys(t.lemma for t in self.tokens if t.lemma in COLORS))

    @property
    def object_colors(self) -> tuple[str, ...]:
        """The colours that name objects to handle, in order of first mention: not one that names
        marks on show ("for every red dot, move the green cube" names green)."""
        toks = self.tokens
        return tuple(
            dict.fromkeys(
                t.lemma
                for i, t in enumerate(toks)
                if t.lemma in COLORS and not (i + 1 < len(toks) and "tally" in toks[i + 1].concepts)
            )
        )

    @property
    def color_counts(self) -> dict[str, int]:
        """Counts given with a colour ("two red cubes", "2 red", "red: 3"), summed per colour."""
        out: dict[str, int] = {}
        for n in self.numbers:
            if n.kind == "cardinal" and n.counts in COLORS:
                out[n.counts] = out.get(n.counts, 0) + n.value
        return out

    @property
    def repetitions(self) -> int | None:
        """How many times an act is to be done ("three times", "twice", "four swings", "a single time")."""
        counts = [
            n
            for n in self.numbers
            if n.kind == "multiplier"
            or (n.kind == "cardinal" and n.counts in ("time", "placement", "swing", "repetition", "cycle", "round"))
        ]
        if len(counts) > 1:
            # "that's one round; complete 3 rounds": the one that defines the unit is no count
            counts = [n for n in counts if not self._defines_unit(n)] or counts
        return counts[0].value if counts else None

    def _defines_unit(self, n: "Number") -> bool:
        before = self.tokens[max(0, n.index - 2) : n.index]
        if n.value != 1 or not before:
            return False
        if before[-1].form in ("that's", "it's", "this's"):
            return True
        return len(before) == 2 and before[0].lemma in ("that", "this", "which", "it") and before[1].lemma == "be"

    @property
    def ordinal(self) -> int | None:
        """The k of "the k-th time / visit / target / arrival" ("third", "3rd", "visit number 3")."""
        for n in self.numbers:
            if n.kind == "ordinal" and n.counts:
                return n.value
        return None

    @property
    def button_count(self) -> int:
        """How many buttons are to be pressed: 0 (no button), 1, or 2 ("both", "two buttons")."""
        mentions = [t for t in self.tokens if "button" in t.concepts]
        if not mentions:
            return 0
        plural = any(t.form.endswith("s") and not t.form.endswith("'s") for t in mentions)  # not "button's been"
        for n in self.numbers:
            if n.counts == "button":
                return n.value
        if plural or any(
            self.tokens[t.index - k].lemma in ("both", "two", "pair")
            for t in mentions
            for k in (1, 2, 3)
            if t.index - k >= 0
        ):
            return 2
        return 1

    def first_index(self, concept: str) -> int | None:
        p = self.positions(concept)
        return p[0] if p else None


# ------------------------------------------------------------------------------------------ reading
def _tokenize(text: str) -> list[str]:
    t = text.lower().replace("’", "'").replace("‘", "'")
    t = re.sub(r"(?<![a-z0-9])(?:x\s?(\d+)|(\d+)\s?x)(?![a-z0-9])", lambda m: f" {m.group(1) or m.group(2)} times ", t)
    t = re.sub(r"\bb4\b", "before", t)  # chat shorthand: letters and a digit would split into two tokens
    t = re.sub(r",?\s*\b(?:uh+|um+|uhm|erm|er|hmm+)\b\s*,?", " ", t)  # spoken fillers: "it went on, uh, second"
    t = re.sub(r"\s*(?:->|→|=>)\s*", " move to ", t)  # terse notes: "red cube -> target"
    t = re.sub(r"\s*=\s*", " equals ", t)  # "n times where n = red discs"
    # pseudo-code: snake_case names, "for i in 1..3", "seq[2]", "placements < discs"
    t = re.sub(r"(?<=[a-z])_(?=[a-z])", " ", t)
    t = re.sub(r"\bfor\s+[a-z]\s+in\s+(?:1\s*\.\.\s*|range\s*\(\s*)(\d+)\s*\)?", r" \1 times ", t)
    t = re.sub(r"\[\s*(\d+)\s*\]", r" number \1 ", t)
    t = re.sub(r"\s*<\s*", " fewer than ", t)
    t = re.sub(r"(?:#|\bno\.)\s*(\d+)", r" number \1", t)  # "#2", "no. 2"
    t = re.sub(r"(?:#|\bno\.)\s*of\b", " number of ", t)  # "# of red discs", "no. of red discs"
    t = re.sub(r"\bre(pick|grab|lift|grasp)", r"re \1", t)  # "repick it": a pick again
    t = re.sub(r"\bpick-ups?\b", lambda m: "picks" if m.group(0).endswith("s") else "pick", t)  # "three pick-ups"
    t = re.sub(r"(?<=[a-z])-(?=[a-z])", " ", t)  # right-side, back-and-forth, pick-and-place
    return _TOKEN.findall(t)


def _lemma(form: str) -> str:
    form_to_lemma, _, _ = _tables()
    if form in form_to_lemma:
        return form_to_lemma[form]
    if form.endswith("'s"):
        return _lemma(form[:-2])
    for suffix, repl in (
        ("ies", "y"),
        ("ied", "y"),
        ("ing", ""),
        ("ing", "e"),
        ("ed", ""),
        ("ed", "e"),
        ("es", ""),
        ("s", ""),
    ):
        if form.endswith(suffix) and form[: -len(suffix)] + repl in form_to_lemma:
            return form_to_lemma[form[: -len(suffix)] + repl]
    return form


#: words that open a clause after a conjunction ("once the ...", "once you ...")
_SUBJECTS = frozenset("the a an you it they we i both all every each that this there its your some".split())
#: the nouns a number may count, by lemma
_COUNTED = {
    "time": "time",
    "visit": "time",
    "arrival": "time",
    "pass": "time",
    "placement": "placement",
    "swing": "swing",
    "repetition": "repetition",
    "cycle": "cycle",
    "round": "round",
    "button": "button",
    "target": "target",
    "one": "one",
    "cube": "cube",
    "block": "cube",
    "pick": "repetition",
    "go": "time",
    "rep": "repetition",
    "iteration": "repetition",
}


#: nouns after which a number names one of a series of arrivals at the target ("visit number 3")
_ARRIVAL_LABELS = ("arrival", "visit", "hit", "hits", "reach", "reaches", "pass")
#: nouns after which a number is a position, not a count ("target 2", "placement 3", "item 2 of the list")
_POSITION_LABELS = ("number", "position", *_ARRIVAL_LABELS, "step", "stop", "target", "spot", "no", "placement")
_POSITION_LABELS += ("location", "index", "entry", "item", "element", "slot")


def _numbers(tokens: list[Token]) -> list[Number]:
    out: list[Number] = []
    lemmas = [t.lemma for t in tokens]

    def after(i, skip=("of", "the", "those", "these", "them", "more", "single", "just", "in", "total")):
        """The first lemma after ``i`` that is not a filler word."""
        j = i + 1
        while j < len(tokens) and lemmas[j] in skip:
            j += 1
        return (lemmas[j], j) if j < len(tokens) else ("", j)

    def number_at(k):
        f = tokens[k].form if 0 <= k < len(tokens) else ""
        return int(f) if f.isdigit() else (NUMBER_WORDS.index(f) if f in NUMBER_WORDS else None)

    # a numbered list's labels, "1) grab ... 2) bring ...": numbers before ")" that count up from one
    labelled = [k for k in range(len(tokens) - 1) if tokens[k + 1].form == ")" and number_at(k) is not None]
    labels = (
        {number_at(k) for k in labelled}
        if [number_at(k) for k in labelled] == list(range(1, len(labelled) + 1)) and len(labelled) >= 2
        else set()
    )

    def names_a_step(k):
        """A number that points back at the list's steps: "repeat 2 and 3", "steps 2-3"."""
        if number_at(k) not in labels or k in labelled or (k + 1 < len(tokens) and lemmas[k + 1] == "time"):
            return False
        joined = ("and", "to", "through", "-", ",")
        return (k and lemmas[k - 1] in ("repeat", "redo", "step", "steps", *joined)) or (
            k + 2 < len(tokens) and lemmas[k + 1] in joined and number_at(k + 2) in labels
        )

    for i, tok in enumerate(tokens):
        w = tok.form
        prev = lemmas[i - 1] if i else ""
        if (labels and i in labelled) or names_a_step(i):
            continue  # a list's label or a reference to its steps, not a count
        if any(x.dep == "neg" and x.head == i for x in tokens) or (
            i >= 1 and (prev == "not" or (i >= 2 and prev in ("just", "only") and lemmas[i - 2] == "not"))
        ):
            continue  # "not just one button but both": the number is turned away
        if w in MULTIPLIERS:
            nxt_form = tokens[i + 1].form if i + 1 < len(tokens) else ""
            if w == "once" and (i == 0 or tokens[i - 1].form in _BOUNDARY or nxt_form in _SUBJECTS):
                continue  # "once the cube is placed, ...": a conjunction, not a count
            out.append(Number(MULTIPLIERS[w], i, "multiplier", "time"))
            continue
        value = int(w) if w.isdigit() else (NUMBER_WORDS.index(w) if w in NUMBER_WORDS else None)
        nxt_form = tokens[i + 1].form if i + 1 < len(tokens) else ""
        if value is not None and (
            (nxt_form == ")" and (i == 0 or tokens[i - 1].form in ".;:"))
            or (
                prev in ("step", "stage", "phase", "part")
                and (nxt_form in _BOUNDARY or i < 2 or tokens[i - 2].form in _BOUNDARY)
            )
        ):
            continue  # a list's label ("1) count the discs", "Step 2: ..."), not a count
        if w == "a" and after(i, ("single", "just"))[0] in ("time", "swing"):  # "a single time"
            value = 1
        if value is not None:
            nxt, j = after(i)
            if nxt == "time" or (w == "one" and nxt in ("after", "by", "at")):
                pass  # "3 times", "one after another": handled below
            elif (
                prev in ("drop", "landing", "placing")
                and i >= 2
                and lemmas[i - 2] in ("the", "of", "at", "from", "for")
                and (nxt_form in _BOUNDARY or i + 1 == len(tokens))
            ):
                out.append(Number(value, i, "ordinal", "order"))  # "the target of drop two."
                continue
            elif prev in _POSITION_LABELS and _COUNTED.get(nxt) not in ("repetition", "cycle", "round"):
                # "visit number 3", "the target of placement 2", not "the target three reps"
                out.append(Number(value, i, "ordinal", "time" if prev in _ARRIVAL_LABELS else "order"))
                continue
            elif (
                prev in ("count", "repetition", "repeat", "total")
                or (i >= 2 and lemmas[i - 2] in ("count", "repetition"))
                or (prev in ("(", ":", "equal") and i >= 2 and lemmas[i - 2] in _COUNT_LABELS)
            ):
                out.append(Number(value, i, "multiplier", "time"))  # "repetition count = 3", "repeats: 3"
                continue
            if nxt not in COLORS and nxt not in _COUNTED:  # "three right-to-left swings": past the modifiers
                k = j
                while k < min(len(tokens), j + 6) and tokens[k].form not in _BOUNDARY:
                    if tokens[k].form.isdigit() or tokens[k].form in NUMBER_WORDS:
                        break  # "that same one three times": the count belongs to the nearer number
                    if (
                        lemmas[k] in _COUNTED and lemmas[k] not in ("one", "target", "cube") and tokens[k].form != "go"
                    ):  # "three goes", not "in one go"
                        nxt, j = lemmas[k], k
                        break
                    k += 1
            if w == "a" and lemmas[i + 1] not in ("single",):
                continue
            if w == "one" and nxt == "pick":  # "one pick-and-place repetition", not "the one picked up"
                nxt = next(
                    (
                        lemmas[k]
                        for k in range(j + 1, min(len(tokens), j + 5))
                        if lemmas[k] in ("repetition", "cycle", "round", "time")
                    ),
                    nxt,
                )
            if nxt in COLORS:  # "two red cubes", "2 red"
                out.append(Number(value, i, "cardinal", nxt))
            elif (
                nxt in _COUNTED
                and not (w == "one" and nxt in ("one", "pick"))
                and not (nxt == "go" and tokens[j].form == "go")
            ):  # "the one picked up", "in one go"
                kind = "multiplier" if _COUNTED[nxt] == "time" and prev not in ("number",) else "cardinal"
                out.append(Number(value, i, kind, _COUNTED[nxt]))
            elif prev in ("number", "position") + _ARRIVAL_LABELS:
                out.append(Number(value, i, "ordinal", "time" if prev != "position" else "order"))
            elif value and w != "one":
                out.append(Number(value, i, "cardinal", ""))
            continue
        m = _ORDINAL_DIGITS.fullmatch(w)
        k = int(m.group(1)) if m else (ORDINAL_WORDS.index(w) if w in ORDINAL_WORDS else None)
        if k is None:
            continue
        nxt, j = after(i, ("of", "the", "those", "these", "them", "one", "in", "order", "its"))
        if nxt in (
            "time",
            "visit",
            "arrival",
            "pass",
            "target",
            "goal",
            "spot",
            "location",
            "place",
            "placement",
            "marker",
            "pad",
            "stop",
            "step",
            "position",
        ) or (j < len(tokens) and "target" in tokens[j].concepts):
            out.append(Number(k, i, "ordinal", _COUNTED.get(nxt, "target")))
        elif _target_past_modifiers(tokens, j):
            out.append(Number(k, i, "ordinal", "target"))  # "the 2nd previously used target"
        elif lemmas[i + 1 : i + 2] in (["one"], ["of"]) or (i + 1 < len(tokens) and tokens[i + 1].form in _BOUNDARY):
            # "the third one", "the 2nd of those", "the third." -- unless it sequences an act ("... first,")
            if prev in ("the", "its") and k != 1 or lemmas[i + 1 : i + 2] in (["one"], ["of"]):
                out.append(Number(k, i, "ordinal", "target"))
            elif _set_down_before(lemmas, i):
                out.append(Number(k, i, "ordinal", "order"))  # "the target it went to second?"
        elif _set_down_before(lemmas, i):
            out.append(Number(k, i, "ordinal", "order"))  # "where it was placed third", "it landed on first"
        elif prev == "as" and any(
            x in _SET_DOWN[:4] + ("land", "use", "used") for x in lemmas[i + 1 : i + 4] if x != "be"
        ):
            out.append(Number(k, i, "ordinal", "order"))  # German word order: "on which it as second was placed"
        elif (
            prev == "the"
            and i >= 2
            and (
                lemmas[i - 2] in ("select", "choose")
                or lemmas[i - 2] in ("pick", "take")
                and lemmas[i + 1 : i + 2] in (["and"], ["then"], [","])
            )
        ):
            out.append(Number(k, i, "ordinal", "target"))  # "select the 2nd", "pick the first and put it on it"
        elif (
            prev == "the"
            and lemmas[i + 1 : i + 2] in (["where"], ["that"], ["which"], ["on"], ["to"])
            and any(x in _SET_DOWN[:4] + ("land",) + _RECEIVE for x in lemmas[i + 2 : i + 7])
        ):
            out.append(Number(k, i, "ordinal", "order"))  # "the first where it was placed"
    return _without_enumerations(out, lemmas)


def _without_enumerations(numbers: list[Number], lemmas: list[str]) -> list[Number]:
    """Leave out numbers that only enumerate ("1, 2, 3 and so on", "which first, which second, and so
    on"): a run of ordinals, or of plain numbers, each standing alone, counting up by one, listed a few
    words apart (a comma, "and" or "or" between), three long or ended by "and so on" / "etc"."""

    def value(w):
        m = _ORDINAL_DIGITS.fullmatch(w)
        if m or w in ORDINAL_WORDS:
            return "ordinal", int(m.group(1)) if m else ORDINAL_WORDS.index(w)
        if w.isdigit() or w in NUMBER_WORDS[1:]:
            return "number", int(w) if w.isdigit() else NUMBER_WORDS.index(w)
        return None

    drop: set[int] = set()
    run: list[tuple[int, str, int]] = []  # (index, shape, value)
    for i, w in [*enumerate(lemmas), (len(lemmas) + 9, "")]:
        # a listed number stands alone: "one blue cube, two red cubes" counts cubes
        bare = lemmas[i + 1 : i + 2] in ([], [","], [";"], ["and"], ["or"], ["etc"], ["so"], [")"], ["."])
        v = value(w) if bare else None
        if v is None and (not run or i - run[-1][0] <= 4):
            continue
        listed = run and i - run[-1][0] <= 4 and any(x in (",", ";", "and", "or") for x in lemmas[run[-1][0] + 1 : i])
        if v is not None and listed and v[0] == run[-1][1] and v[1] == run[-1][2] + 1:
            run.append((i, *v))
            continue
        if len(run) >= 2:
            tail = lemmas[run[-1][0] + 1 : run[-1][0] + 6]
            so_on = "etc" in tail or any(tail[k : k + 2] == ["so", "on"] for k in range(len(tail) - 1))
            if len(run) >= 3 or so_on:
                drop.update(x[0] for x in run)
        run = [(i, *v)] if v is not None else []
    return [n for n in numbers if n.index not in drop]


#: words that label a count written after them ("repeat(3)", "number of cycles: 3", "loops = 3")
_COUNT_LABELS = ("repeat", "loop", "time", "cycle", "round", "repetition", "iteration", "rep", "placement")


def _target_past_modifiers(tokens, j) -> bool:
    """A target noun at ``j`` once adverbs of time and participles are passed ("previously used target")."""
    while j < len(tokens):
        t = tokens[j]
        if "target" in t.concepts:
            return True
        if (
            t.form not in ("previously", "earlier", "already", "formerly", "before", "purple", "such")
            and t.form not in COLORS
            and not t.form.endswith("ed")
        ):  # "the first purple pad", "the 2nd previously used target"
            return False
        j += 1
    return False


#: verbs of a target receiving the cube ("the first to get the cube", "received it second")
_RECEIVE = ("receive", "get", "hold", "take", "have", "host")

#: verbs of setting an object down: an ordinal right after one (or after its "on") orders the placements
_SET_DOWN = ("place", "put", "set", "be", "drop", "come", "land", "go", "move", "bring", "take", "lay", "carry")


def _set_down_before(lemmas, i) -> bool:
    """The ordinal at ``i`` follows a verb of setting down, directly, through its "on" / "to", or as
    the target that "received it" ("it was placed third", "it went to second", "received it second")."""
    prev = lemmas[i - 1] if i else ""
    before = lemmas[i - 2] if i >= 2 else ""
    return (
        prev in _SET_DOWN + ("visit", "reach", "use", "used", "hit", "touch", "rank", "occupy")
        or (prev in ("on", "onto", "to", "down") and before in _SET_DOWN + ("get",))
        or (
            prev in ("on", "onto", "to")
            and before in ("it", "you", "them")
            and lemmas[i - 3 : i - 2] in [[v] for v in _SET_DOWN]
        )
        or (prev == "it" and before in _RECEIVE)
        or (prev in ("it", "them") and before in ("place", "put", "set", "drop", "lay"))  # "the video placed it third"
        or (
            prev in ("cube", "block", "brick")
            and before in ("the", "a", "its")
            and lemmas[i - 3 : i - 2] in [[v] for v in _RECEIVE]
        )
    )


#: nouns after which a lone "r" / "l" names a side ("the R target", "L side")
_SIDE_NOUNS = frozenset({"target", "targets", "side", "one", "pad", "marker", "disc", "spot", "zone"})


@lru_cache(maxsize=512)
def read_instruction(text) -> Reading:
    """Read an instruction into a :class:`Reading`; never raises (anything but text reads as empty)."""
    if not isinstance(text, str):
        return Reading(text="")
    words = _tokenize(text)
    form_to_lemma, concepts, _ = _tables()
    forms = []
    corrections = []
    for i, w in enumerate(words):
        form = w if w in _BOUNDARY else SHORTHAND.get(w) or correct(w)
        if w in ("r", "l") and i + 1 < len(words) and words[i + 1] in _SIDE_NOUNS:
            form = "right" if w == "r" else "left"  # "above R target, then on L target"
        if form != w:
            corrections.append((w, form))
        forms.append(form)
    arcs = parse(tuple(forms))
    tokens: list[Token] = []
    clause = 0
    for i, (w, form) in enumerate(zip(words, forms)):
        arc = arcs[i] if arcs else None
        syntax = dict(pos=arc.pos, dep=arc.dep, head=arc.head) if arc else {}
        if w in _BOUNDARY:
            clause += 1
            tokens.append(Token(w, w, w, frozenset(), i, clause, **syntax))
            continue
        if form == "then":
            clause += 1
        lemma = _lemma(form)
        if arc and lemma == form and form not in form_to_lemma and arc.lemma.isalpha():
            lemma = arc.lemma  # a form the lexicon's own endings miss ("sat" -> "sit", "spun" -> "spin")
        known = concepts.get(lemma, frozenset())
        if form in _GENERIC_PLURALS and tokens and "color" in tokens[-1].concepts:
            known = known | {"tally"}  # "the red things on the table": several of a colour, not the one cube
        tokens.append(Token(w, form, lemma, known, i, clause, **syntax))
    numbers = _numbers(tokens)
    return Reading(
        text=text,
        tokens=tuple(tokens),
        numbers=tuple(numbers),
        corrections=tuple(corrections),
        lemmas=frozenset(t.lemma for t in tokens),
        concepts=frozenset(c for t in tokens for c in t.concepts),
        parser="syntax" if arcs else "lexical",
    )


@contextmanager
def lexical_reading():
    """Read instructions without the parse inside the block, as where spaCy is absent (to compare
    the two readers in one process; ``SIMPLEARM_READER=lexical`` chooses it for a whole run)."""
    read_instruction.cache_clear()
    syntax.parse.cache_clear()
    syntax._WITHOUT_PARSE[0] = True
    try:
        yield
    finally:
        syntax._WITHOUT_PARSE[0] = False
        read_instruction.cache_clear()
        syntax.parse.cache_clear()
