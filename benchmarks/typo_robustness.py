"""How often one typing slip leaves an instruction's specification as it was.

    .venv/bin/python benchmarks/typo_robustness.py [--failures]

Every word of four letters or more in every task's canonical instruction (filled with the same value
sets as ``rewording_accuracy.py``) is given each single slip of three kinds in turn: two neighbouring
letters swapped, one letter dropped, one letter doubled.  A slipped instruction counts as read when
it compiles to exactly the specification of the clean one.  Prints the share read per task and the
words whose slips are missed most.  A check of the typo corrector on text nobody wrote: the
rewording benchmark's typos are the ones people made.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import rewording_accuracy as ra  # noqa: E402


def slips(word: str) -> list[str]:
    """The word's swaps of neighbours, dropped letters and doubled letters (each one edit)."""
    out = {word[:i] + word[i + 1] + word[i] + word[i + 2 :] for i in range(len(word) - 1)}
    out |= {word[:i] + word[i + 1 :] for i in range(len(word))}
    out |= {word[:i] + word[i] + word[i:] for i in range(len(word))}
    return sorted(out - {word})


def measure(compile_fn):
    """{task: [read, total]} and {task: Counter(word missed)}."""
    fmt = ra.SlotFormatter()
    score: dict = defaultdict(lambda: [0, 0])
    missed: dict = defaultdict(Counter)
    for task in ra.CANONICAL:
        texts = {fmt.format(ra._canonical(task, values), **values) for values in ra.VALUE_SETS[:4]}
        for text in sorted(texts):
            want = compile_fn(text).to_dict()
            words = text.split()
            for i, written in enumerate(words):
                word = written.strip(",.;:")
                if len(word) < 4 or not word.isalpha():
                    continue
                for slip in slips(word):
                    slipped = " ".join(words[:i] + [written.replace(word, slip)] + words[i + 1 :])
                    read = compile_fn(slipped).to_dict() == want
                    score[task][0] += read
                    score[task][1] += 1
                    if not read:
                        missed[task][word] += 1
    return score, missed


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--failures", action="store_true", help="also list the words whose slips are missed")
    args = ap.parse_args(argv)
    from simplearm_gym.memory.spec import compile_instruction

    score, missed = measure(compile_instruction)
    print("| task | slips read | words missed most |")
    print("|---|---|---|")
    for task, (read, total) in score.items():
        worst = ", ".join(f"{w} ({n})" for w, n in missed[task].most_common(4)) if args.failures else ""
        print(f"| {task} | {read}/{total} ({100 * read / total:.1f}%) | {worst} |")
    read, total = (sum(v[i] for v in score.values()) for i in (0, 1))
    print(f"| **all** | **{read}/{total} ({100 * read / total:.1f}%)** | |")
    return dict(score)


if __name__ == "__main__":
    main()
