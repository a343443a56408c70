"""The three typed stores (U) and the trace of every write, read, abstention and recovery.

A write is committed only when its evidence gate accepts it; callers pass the gate's verdict and
the evidence, and the store records both.  Entity records move through
candidate -> verified -> uncertain -> reacquired (at most ``MAX_RECOVERIES`` widening recoveries).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

CANDIDATE, VERIFIED, UNCERTAIN, REACQUIRED = "candidate", "verified", "uncertain", "reacquired"
MAX_RECOVERIES = 3


class Trace:
    """Every memory operation of an episode, in order (JSON-serialisable dicts)."""

    def __init__(self):
        self.events: list[dict] = []
        self.step = 0

    def log(self, op: str, **fields) -> dict:
        rec = {"step": self.step, "op": op}
        rec.update({k: _plain(v) for k, v in fields.items()})
        self.events.append(rec)
        return rec

    def since(self, index: int) -> list[dict]:
        return self.events[index:]


def _plain(v):
    if isinstance(v, np.ndarray):
        return np.round(v.astype(float), 4).tolist()
    if isinstance(v, (np.floating,)):
        return round(float(v), 4)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    return v


@dataclass
class EntityRecord:
    """An entity and its relations: identity, role, binding, last geometry."""

    key: str  # e.g. "cube:red"
    role: str
    status: str = CANDIDATE
    position: np.ndarray | None = None  # world xyz of the entity (or of what bears it)
    bearer: int | None = None  # id of the track that holds or covers it (a container)
    anchor: np.ndarray | None = None
    recoveries: int = 0
    seen: int = 0
    extra: dict = field(default_factory=dict)


class EntityStore:
    def __init__(self, trace: Trace):
        self.trace = trace
        self.records: dict[str, EntityRecord] = {}

    def get(self, key: str) -> EntityRecord | None:
        return self.records.get(key)

    def write(self, key: str, role: str, *, gate: bool, evidence: str, **values) -> EntityRecord | None:
        if not gate:
            self.trace.log("write_rejected", store="entity", key=key, evidence=evidence)
            return None
        rec = self.records.get(key) or EntityRecord(key, role)
        for k, v in values.items():
            setattr(rec, k, v)
        self.records[key] = rec
        self.trace.log(
            "write",
            store="entity",
            key=key,
            status=rec.status,
            evidence=evidence,
            position=rec.position,
            bearer=rec.bearer,
        )
        return rec

    def mark(self, key: str, status: str, reason: str) -> None:
        rec = self.records.get(key)
        if rec is None or rec.status == status:
            return
        if status == REACQUIRED:
            rec.recoveries += 1
        rec.status = status
        self.trace.log(
            "recovery" if status == REACQUIRED else "status",
            store="entity",
            key=key,
            status=status,
            reason=reason,
            recoveries=rec.recoveries,
        )


class ProgressStore:
    """Counters of verified events: c_t = c_{t-1} + 1[newly verified event]."""

    def __init__(self, trace: Trace):
        self.trace = trace
        self.counts: dict[str, int] = {}
        self.history: dict[str, list[Any]] = {}

    def count(self, name: str) -> int:
        return self.counts.get(name, 0)

    def add(self, name: str, *, gate: bool, evidence: str, value: Any = None) -> bool:
        if not gate:
            self.trace.log("write_rejected", store="progress", counter=name, evidence=evidence)
            return False
        self.counts[name] = self.count(name) + 1
        self.history.setdefault(name, []).append(value)
        self.trace.log("write", store="progress", counter=name, count=self.counts[name], evidence=evidence, value=value)
        return True


class TrajectoryStore:
    """An ordered route tau_1..tau_m with a progress index j."""

    def __init__(self, trace: Trace):
        self.trace = trace
        self.route: list[Any] = []
        self.index = 0
        self.verified = False

    def set_route(self, route: list, *, gate: bool, evidence: str) -> None:
        if not gate:
            self.trace.log("write_rejected", store="trajectory", evidence=evidence, route=route)
            return
        self.route, self.index, self.verified = list(route), 0, True
        self.trace.log("write", store="trajectory", route=self.route, evidence=evidence)

    def advance(self, *, gate: bool, evidence: str) -> None:
        if not gate:
            self.trace.log("write_rejected", store="trajectory", index=self.index, evidence=evidence)
            return
        self.index += 1
        self.trace.log("write", store="trajectory", index=self.index, evidence=evidence)

    @property
    def next(self):
        return self.route[self.index] if self.verified and self.index < len(self.route) else None
