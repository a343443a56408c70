"""How often a reworded instruction compiles to the same specification as the canonical one.

    .venv/bin/python benchmarks/rewording_accuracy.py [--half dev|test|both] [--compiler module:function]
    .venv/bin/python benchmarks/rewording_accuracy.py --file benchmarks/rewordings/rewordings_dev5.jsonl --failures

Each rewording in ``benchmarks/rewordings/rewordings.jsonl`` is filled with a few sets of values
(colours, counts, ordinals) that satisfy its ``applies`` conditions; the task's canonical
instruction is filled with the same values; the rewording counts as right for that set when both
compile to the same specification and the canonical one is understood.  Prints the share right per
task and half.  The test half is for reporting only: never read its failures to tune a rule.
"""

from __future__ import annotations

import argparse
import importlib
import json
import string
from collections import defaultdict
from pathlib import Path

HERE = Path(__file__).parent
WORDS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")
ORDINALS = ("zeroth", "first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth", "tenth")

#: the tasks' canonical instructions, in the rewordings' slot syntax (one per condition)
CANONICAL = {
    "BinFill": {(): "put {cubes:words} into the bin, then press the button to stop"},
    "PickXtimes": {
        ("n", "1"): "pick up the {color} cube and place it on the target, then press the button to stop",
        ("n", ">1"): "pick up the {color} cube and place it on the target, repeating this action {n:word} "
        "times, then press the button to stop",
    },
    "SwingXtimes": {
        ("n", "1"): "pick up the {color} cube, move it to the top of the right-side target, then put it "
        "down on the left-side target, finally press the button to stop",
        ("n", ">1"): "pick up the {color} cube, move it to the top of the right-side target, then move it "
        "to the top of the left-side target, repeating this back-and-forth motion {n:word} "
        "times, finally press the button to stop",
    },
    "StopCube": {(): "press the button to stop the cube just as it reaches the target for the {k:ordinal} time"},
    "ButtonUnmask": {
        ("picks", 1): "first press the button, then pick up the container hiding the {first} cube",
        ("picks", 2): "first press the button, then pick up the container hiding the {first} cube, "
        "finally pick up another container hiding the {second} cube",
    },
    "ButtonUnmaskSwap": {
        ("picks", 1): "first press both buttons on the table, then pick up the container hiding the {first} cube",
        ("picks", 2): "first press both buttons on the table, then pick up the container hiding the "
        "{first} cube, finally pick up another container hiding the {second} cube",
    },
    "VideoUnmask": {
        ("picks", 1): "watch the video carefully, then pick up the container hiding the {first} cube",
        ("picks", 2): "watch the video carefully, then pick up the container hiding the {first} cube, "
        "finally pick up another container hiding the {second} cube",
    },
    "PickHighlight": {
        ("press_again", False): "first press the button, then pick up all cubes that have been "
        "highlighteted with white areas on the table",
        ("press_again", True): "first press the button, then pick up all highlighted cubes, finally "
        "press the button again to stop",
    },
    "VideoPlaceButton": {
        ("when", "before"): "watch the video carefully, then place the {color} cube on the target "
        "right before the button was pressed",
        ("when", "after"): "watch the video carefully, then place the {color} cube on the target "
        "right after the button was pressed",
    },
    "VideoPlaceOrder": {
        (): "watch the video carefully, then place the {color} cube on the {k:ordinal} target it was "
        "previously placed on"
    },
    "VideoRepick": {
        ("n", "1"): "watch the video carefully, then pick up the same cube that was previously picked up "
        "again, finally press the button to stop",
        ("n", ">1"): "watch the video carefully, then pick up the same cube that was previously picked up "
        "{n:times}, and finally press the button to stop",
    },
    "InsertPeg": {
        (): "watch the video carefully, then grasp the same end of the same peg you've picked before and "
        "insert it into the same side of the box"
    },
    "MoveCube": {(): "watch the video carefully, then move the cube to the target in the same manner as before"},
    "PatternLock": {
        (): "watch the video carefully, then use the stick attached to the robot to retrace the same pattern"
    },
    "RouteStick": {
        (): "watch the video carefully, then use the stick attached to the robot to navigate around the "
        "sticks on the table, following the same path"
    },
    # beyond the sixteen: our own task, made by following docs/extending.md
    "PickTally": {
        (): "pick up the {color} cube and place it on the target as many times as there were red discs "
        "on the table at the start, then press the button to stop"
    },
}
CANONICAL["VideoUnmaskSwap"] = CANONICAL["VideoUnmask"]

#: the tasks' other phrasings of the same instruction (RoboMME's alternatives), by task and condition:
#: read back by ``rewording_success.py``, which needs the values an episode's instruction was filled with
ALTERNATES = {
    "BinFill": {(): ("put {cubes:words} into the bin and press the button to stop",)},
    "PickXtimes": {
        ("n", ">1"): (
            "pick up the {color} cube and place it on the target, repeating this pick-and-place "
            "action {n:word} times, then press the button to stop",
        )
    },
    "SwingXtimes": {
        ("n", "1"): (
            "pick up the {color} cube, move it to the right-side target and then put it down on "
            "the left-side target, then press the button to stop",
        ),
        ("n", ">1"): (
            "pick up the {color} cube, move it to the right-side target and then to the "
            "left-side target, repeating this right-to-left swing motion {n:word} times, "
            "then put down the cube and press the button to stop",
        ),
    },
    "StopCube": {(): ("press the button to stop the cube exactly at the target on its {k:ordinal} visit",)},
    "VideoPlaceButton": {
        ("when", w): (
            "watch the video carefully, and place the {color} cube on the target where it was placed immediately "
            + w
            + " the button was pressed",
            "watch the video carefully, then place the {color} cube on the target where it was previously placed "
            + w
            + " the button was pressed",
            "watch the video carefully, then place the {color} cube on the target where it was "
            + ("last placed before" if w == "before" else "first placed after")
            + " the button was pressed",
        )
        for w in ("before", "after")
    },
    "VideoPlaceOrder": {
        (): ("watch the video carefully and place the {color} cube on the {k:ordinal} target where it was placed",)
    },
    "VideoRepick": {
        ("n", "1"): (
            "watch the video carefully, then pick up the same block that was previously picked up "
            "again, finally put it down and press the button to stop",
        ),
        ("n", ">1"): (
            "watch the video carefully, then repeatedly pick up and put down the same block that "
            "was previously picked up for {n:word} times, finally put it down and press the "
            "button to stop",
            "watch the video carefully, identify the cube that was picked up, then pick up and "
            "place down the same cube {n:times}, finally press the button to stop",
        ),
    },
    "InsertPeg": {
        (): (
            "watch the video carefully, then grasp the same peg at the same end and insert it into the same "
            "side of the box as in the video",
        )
    },
    "MoveCube": {
        (): ("watch the video carefully, then move the cube to the target in the same manner shown in the video",)
    },
    "PatternLock": {
        (): (
            "watch the video carefully, then use the stick attached to the robot to retrace the same "
            "pattern shown in the video",
        )
    },
    "RouteStick": {
        (): (
            "watch the video carefully, then use the stick attached to the robot to navigate around the "
            "sticks on the table, following the same path shown in the video",
        )
    },
}

#: the values each rewording is filled with (every set whose conditions its ``applies`` allows)
VALUE_SETS = [
    dict(
        color="red",
        first="red",
        second="blue",
        n=1,
        k=1,
        picks=1,
        press_again=False,
        when="before",
        cubes=(("red", 1),),
    ),
    dict(
        color="green",
        first="green",
        second="red",
        n=3,
        k=2,
        picks=2,
        press_again=True,
        when="after",
        cubes=(("red", 2), ("blue", 1)),
    ),
    dict(
        color="blue",
        first="blue",
        second="green",
        n=2,
        k=3,
        picks=2,
        press_again=False,
        when="before",
        cubes=(("green", 3), ("red", 1), ("blue", 2)),
    ),
    dict(
        color="red",
        first="green",
        second="blue",
        n=4,
        k=4,
        picks=1,
        press_again=True,
        when="after",
        cubes=(("blue", 2),),
    ),
]


class SlotFormatter(string.Formatter):
    """Renders the rewordings' slots: ``{n:times}``, ``{k:ordinal_digit}``, ``{cubes:digits_short}``..."""

    def format_field(self, value, spec):
        if isinstance(value, tuple):  # BinFill's (colour, count) pairs
            return _cubes(value, spec or "words")
        if isinstance(value, int) and not isinstance(value, bool):
            return _number(value, spec or "digit")
        return super().format_field(value, spec)


def _number(n: int, spec: str) -> str:
    if spec == "word":
        return WORDS[n]
    if spec == "digit":
        return str(n)
    if spec == "times":
        return {1: "once", 2: "twice"}.get(n, f"{WORDS[n]} times")
    if spec == "times_digit":
        return f"{n} times"
    if spec == "ordinal":
        return ORDINALS[n]
    if spec == "ordinal_digit":
        return f"{n}{'st' if n == 1 else 'nd' if n == 2 else 'rd' if n == 3 else 'th'}"
    raise ValueError(f"number format {spec!r} not known")


def _cubes(pairs, spec: str) -> str:
    def one(color, count, digits, short):
        num = str(count) if digits else WORDS[count]
        return f"{num} {color}" if short else f"{num} {color} cube{'s' if count > 1 else ''}"

    digits, short, listed = spec in ("digits", "digits_short"), spec == "digits_short", spec == "words_list"
    parts = [one(c, n, digits, short) for c, n in pairs]
    if listed or len(parts) == 1:
        return ", ".join(parts)
    return ", ".join(parts[:-1]) + " and " + parts[-1]


def _applies(applies: dict, values: dict) -> bool:
    for key, want in applies.items():
        have = values[key]
        if key == "n":
            if (want == "1") != (have == 1):
                return False
        elif have != want:
            return False
    return True


def _canonical(task: str, values: dict) -> str:
    for cond, template in CANONICAL[task].items():
        if not cond or _applies({cond[0]: cond[1]}, values):
            return template
    raise KeyError(task)


def load(path: Path = HERE / "rewordings" / "rewordings.jsonl") -> list[dict]:
    return [json.loads(line) for line in path.open() if line.strip()]


def compiled_pairs(entries, compile_fn):
    """(entry, filled rewording, its specification, the canonical's, right?) for every rewording and
    every value set its conditions allow; right when both compile alike and the canonical is understood."""
    fmt = SlotFormatter()
    for e in entries:
        for values in VALUE_SETS:
            if not _applies(e["applies"], values):
                continue
            canonical = compile_fn(fmt.format(_canonical(e["task"], values), **values))
            text = fmt.format(e["template"], **values)
            reworded = compile_fn(text)
            yield e, text, reworded, canonical, canonical.understood and reworded.to_dict() == canonical.to_dict()


def accuracy(entries, compile_fn) -> dict:
    """{(task, half): [right, total]} over every (rewording, value set) pair."""
    out: dict = defaultdict(lambda: [0, 0])
    for e, _, _, _, right in compiled_pairs(entries, compile_fn):
        cell = out[(e["task"], e["half"])]
        cell[0] += bool(right)
        cell[1] += 1
    return dict(out)


def print_failures(entries, compile_fn) -> None:
    for e, text, reworded, canonical, right in compiled_pairs(entries, compile_fn):
        if not right:
            want, got = canonical.to_dict(), reworded.to_dict()
            diff = {k: (want.get(k), got.get(k)) for k in want if want.get(k) != got.get(k)}
            print(f"{e['id']}: {text!r}\n    {diff}")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--half", choices=("dev", "test", "both"), default="both")
    ap.add_argument(
        "--compiler",
        default="simplearm_gym.memory.spec:compile_instruction",
        help="module:function taking an instruction, returning a StateSpec",
    )
    ap.add_argument(
        "--file",
        type=Path,
        help="a later development set (its entries' own half), instead of the benchmark's two halves",
    )
    ap.add_argument(
        "--failures", action="store_true", help="print each failing filled instruction (never for the test half)"
    )
    a = ap.parse_args(argv)
    module, _, name = a.compiler.partition(":")
    compile_fn = getattr(importlib.import_module(module), name)
    if a.file:
        entries = load(a.file)
        halves = tuple(dict.fromkeys(e["half"] for e in entries))
    else:
        entries = [e for e in load() if a.half == "both" or e["half"] == a.half]
        halves = ("dev", "test") if a.half == "both" else (a.half,)
    if a.failures:
        if any(e["half"] == "test" for e in entries):
            ap.error("--failures would show the test half: tune on development material only")
        print_failures(entries, compile_fn)
    acc = accuracy(entries, compile_fn)
    print("| task | " + " | ".join(f"{h} half" for h in halves) + " |")
    print("|---|" + "---|" * len(halves))
    tasks = sorted({t for t, _ in acc}, key=list(CANONICAL).index)
    for t in tasks:
        print(f"| {t} | " + " | ".join(f"{acc[(t, h)][0]}/{acc[(t, h)][1]}" for h in halves) + " |")
    totals = {h: [sum(v[i] for (t, hh), v in acc.items() if hh == h) for i in (0, 1)] for h in halves}
    print("| **all** | " + " | ".join(f"**{r}/{n} ({100 * r / max(n, 1):.1f}%)**" for r, n in totals.values()) + " |")
    return {"accuracy": acc, "totals": totals}


if __name__ == "__main__":
    main()
