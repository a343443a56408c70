"""Subgoal-level discrete actions for RL: choose one of the subgoals offered now.

RoboMME's multi-choice mode offers a policy a few grounded subgoals to pick from.  Here the offer is
built from the current observation alone: option 0 is the subgoal in ``obs["subgoal"]`` (the
composer's proposal, or MemoryWrapper's rewrite of it), and the others are every subgoal the
memoryless composer could have proposed from the current view (its seeded draw enumerated: which
visible container, which repetition, stop or go on, which move).  A learning agent that cannot tell
the right option from what it observes does no better than the composer's guess; one that can
(through memory, frame stacking or recurrence) may do better.
"""

from __future__ import annotations

from ..subgoal import VERBS, Subgoal


class EnumeratingRng:
    """Stands in for the composer's ``numpy.random.Generator``: each draw takes the value the
    ``forced`` prefix gives (else the lowest), and the number of values each draw could take is
    recorded, so that every distinct sequence of draws can be replayed."""

    def __init__(self, forced=()):
        self.forced = list(forced)
        self.sizes: list[int] = []

    def _draw(self, size: int) -> int:
        i = len(self.sizes)
        self.sizes.append(max(1, int(size)))
        return min(self.forced[i], size - 1) if i < len(self.forced) else 0

    def integers(self, low, high=None, size=None, dtype=None, endpoint=False):
        if size is not None:
            raise TypeError("EnumeratingRng draws one value at a time")
        if high is None:
            low, high = 0, low
        high = int(high) + (1 if endpoint else 0)
        return int(low) + self._draw(high - int(low))

    def random(self, size=None):
        if size is not None:
            raise TypeError("EnumeratingRng draws one value at a time")
        return (0.25, 0.75)[self._draw(2)]  # a draw compared with a probability: either side


def action_key(sg: Subgoal) -> tuple:
    """What executing ``sg`` does: its verb and points, or for a subgoal without a point its phrase
    (a direction, a duration).  Options that differ only in words that change nothing executed (a
    guessed ordinal, the colour a container is said to hide) are one choice."""
    return (sg.verb, sg.points) if sg.points else (sg.verb, sg.text())


def composer_options(propose, limit: int = 64) -> list[Subgoal]:
    """Every distinct action among the subgoals ``propose(rng)`` returns over all its draws (at
    most ``limit`` runs), in the order first found."""
    out: list[Subgoal] = []
    seen: set = set()
    stack: list[tuple[int, ...]] = [()]
    runs = 0
    while stack and runs < limit:
        forced = stack.pop()
        rng = EnumeratingRng(forced)
        sg = propose(rng)
        runs += 1
        if action_key(sg) not in seen:
            seen.add(action_key(sg))
            out.append(sg)
        for j in range(len(rng.sizes) - 1, len(forced) - 1, -1):  # branch on the draws not forced yet
            for v in range(rng.sizes[j] - 1, 0, -1):
                stack.append(tuple(forced) + (0,) * (j - len(forced)) + (v,))
    return out


def option_order(sg: Subgoal) -> tuple:
    """A canonical order of options (by verb, then points, then text), so that an index means the
    same kind of choice from one decision to the next."""
    return (VERBS.index(sg.verb) if sg.verb in VERBS else len(VERBS), sg.points, sg.text())
