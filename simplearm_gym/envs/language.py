"""Words the instruction templates use: counts and ordinals."""

from __future__ import annotations

NUMBER_WORDS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")
ORDINALS = ("zeroth", "first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth", "tenth")


def number_word(n: int) -> str:
    return NUMBER_WORDS[n]


def ordinal(n: int) -> str:
    return ORDINALS[n]


def parse_count(word: str) -> int | None:
    w = word.lower().strip()
    if w.isdigit():
        return int(w)
    if w in ("once",):
        return 1
    if w in ("twice",):
        return 2
    if w in ("thrice",):
        return 3
    return NUMBER_WORDS.index(w) if w in NUMBER_WORDS else None
