"""Episode seeds and difficulties of the train/val/test splits.

seed = base + 100 * slot; the difficulty repeats over slots as easy, easy, medium, hard.  Our
samplers never fail, so RoboMME's regeneration offsets are always 0.
"""

from __future__ import annotations

from dataclasses import dataclass

from .registration import SEED_ORDER  # noqa: F401 - the task table's seed order

SPLIT_SIZES = {"train": 100, "val": 50, "test": 50}
DIFFICULTY_CYCLE = ("easy", "easy", "medium", "hard")
DIFFICULTIES = ("easy", "medium", "hard")


@dataclass(frozen=True)
class Episode:
    task: str
    split: str
    index: int
    seed: int
    difficulty: str


def split_base(task: str, split: str) -> int:
    if task not in SEED_ORDER:
        raise ValueError(f"unknown task {task!r}; accepted: {', '.join(SEED_ORDER)}")
    i = SEED_ORDER.index(task) + 1
    if split == "train":
        return 1000 * i
    if split == "test":
        return 500000 + 10000 * i
    if split == "val":
        return 1000000 + 10000 * i
    raise ValueError(f"unknown split {split!r}; accepted: {', '.join(SPLIT_SIZES)}")


def episodes(task: str, split: str) -> list[Episode]:
    base = split_base(task, split)
    return [Episode(task, split, k, base + 100 * k, DIFFICULTY_CYCLE[k % 4]) for k in range(SPLIT_SIZES[split])]


def difficulty_for_seed(task: str, seed: int) -> str:
    """The difficulty of a split's seed; other seeds fall back to RoboMME's ``seed % 3``."""
    for split in SPLIT_SIZES:
        base = split_base(task, split)
        k, r = divmod(int(seed) - base, 100)
        if r == 0 and 0 <= k < SPLIT_SIZES[split]:
            return DIFFICULTY_CYCLE[k % 4]
    return DIFFICULTIES[int(seed) % 3]
