"""A count the scene shows instead of the instruction: discs on the table at the start.

:class:`ShownCountModule` reads how many flat red discs were on show (the most seen at once, in at
least two frames, so that one stray detection does not count) and hands the number to the
pick-and-place counter as its target as soon as it has one (again if it grows while they show).
The discs are gone before the count matters, so the current view never shows it.  It sees
detections only, like every module.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from .modules import Module, PickPlaceModule, counter
from .registry import memory_module


@dataclass(frozen=True)
class ShownCountState:
    shown_count: int | None  # discs seen at once (None: none seen yet)
    shown_phase: str  # before | shown | over


@memory_module(order=16, vector=("shown_count_final",))
class ShownCountModule(Module):
    """How many discs the scene showed: the largest number of flat red discs seen in one frame, in
    at least two frames (an arm hiding one makes a frame count fewer, never more); final once no disc
    has been seen for a few frames.  The pick-and-place counter's target is that number."""

    name = "shown_count"
    mechanisms = ("count", "gates")
    kinds = ("flash",)
    State = ShownCountState
    GONE_AFTER = 3  # frames without any disc after which the show is over

    @classmethod
    def from_spec(cls, ctx, spec, disabled):
        c = counter(spec, "pick_place")
        return cls(ctx) if c is not None and c.target_source == "scene" and "count" not in disabled else None

    def __init__(self, ctx):
        super().__init__(ctx)
        self.frames_with: Counter = Counter()  # discs seen at once -> frames that showed that many
        self.phase = "before"
        self._without = 0
        self.counter: PickPlaceModule | None = None

    def link(self, modules):
        self.counter = next((m for m in modules if isinstance(m, PickPlaceModule)), None)

    @property
    def count(self) -> int | None:
        """The largest n that at least two frames showed n or more discs of (one with gates disabled)."""
        need = 1 if "gates" in self.ctx.disabled else 2
        seen = [n for n in self.frames_with if sum(f for m, f in self.frames_with.items() if m >= n) >= need]
        return max(seen) if seen else None

    def frame(self, frame, blobs):
        if self.phase == "over":
            return
        n = sum(b.kind == "flash" for b in blobs)
        if n:
            self.phase, self._without = "shown", 0
            self.frames_with[n] += 1
        elif self.phase == "shown":
            self._without += 1
            if self._without >= self.GONE_AFTER:
                self.phase = "over"
                self.ctx.trace.log(
                    "write",
                    store="progress",
                    key="shown_count",
                    value=self.count,
                    evidence=f"no disc in view for {self.GONE_AFTER} frames",
                )
        count = self.count
        if self.counter is not None and count is not None:
            self.counter.set_target(count, f"{count} discs in view at once")

    def wants(self, proposal):
        return False  # it only gives the counter its target

    def read(self, proposal, view):
        return None

    def snapshot(self):
        return ShownCountState(self.count, self.phase)

    def vector(self, state):
        return {"shown_count_final": float(self.phase == "over")}
