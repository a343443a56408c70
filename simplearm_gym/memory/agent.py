"""The SimpleARM memory: specify, maintain, access, ground, rewrite.

:class:`SimpleARMMemory` works from observations alone (images, depth, camera matrices,
proprioception, the instruction, the proposed and the executed subgoals, the frames of
``info["frames"]``).  It never sees the simulator, the task's name or the oracle's entry of the info.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..subgoal import Subgoal
from .modules import Module
from .perception import Camera, Denoiser, Detector
from .registry import VECTOR_LAYOUT, build_modules
from .spec import StateSpec, compile_instruction
from .stores import EntityStore, ProgressStore, Trace, TrajectoryStore, _plain

#: Mechanisms ``disable=`` may name, for ablations.
MECHANISMS = ("binding", "count", "route", "flow", "gates", "grounding")
ACCESS_MODES = ("structured", "always")
REQUIRED_KEYS = (
    "front_rgb",
    "front_depth",
    "front_intrinsic",
    "front_extrinsic",
    "ee_pose",
    "gripper",
    "instruction",
    "subgoal",
)


@dataclass
class Context:
    camera: Camera
    trace: Trace
    entities: EntityStore
    progress: ProgressStore
    route: TrajectoryStore
    disabled: frozenset
    current: dict = field(default_factory=dict)


class SimpleARMMemory:
    """Episode-scoped memory; ``reset`` empties it."""

    def __init__(
        self, *, disable=(), access: str = "structured", compiler: Callable[[str], StateSpec] = compile_instruction
    ):
        bad = sorted(set(disable) - set(MECHANISMS))
        if bad:
            raise ValueError(f"disable={bad} not known; accepted mechanisms: {', '.join(MECHANISMS)}")
        if access not in ACCESS_MODES:
            raise ValueError(f"access={access!r} not known; accepted: {', '.join(ACCESS_MODES)}")
        self.disabled = frozenset(disable)
        self.access = access
        self.compiler = compiler
        self.spec = StateSpec()
        self.modules: list[Module] = []
        self.trace = Trace()

    # ------------------------------------------------------------------ episode
    def reset(self, obs: dict, frames: list) -> None:
        check_keys(obs)
        self.trace = Trace()
        self.spec = self.compiler(str(obs["instruction"]))
        self._camera = Camera(obs["front_intrinsic"], obs["front_extrinsic"])
        self._denoise = Denoiser()
        self._detect = Detector()
        self.trace.log("specify", spec=self.spec.to_dict(), empty=self.spec.empty)
        self._fresh_state(self.trace)
        self.kinds = tuple(sorted({k for m in self.modules for k in m.kinds}))
        self._said_empty = False
        for f in frames:
            self._frame(f)

    def _fresh_state(self, trace: Trace) -> None:
        """Empty stores and new modules for the compiled specification, writing to ``trace``."""
        self.ctx = Context(
            self._camera, trace, EntityStore(trace), ProgressStore(trace), TrajectoryStore(trace), self.disabled
        )
        self.modules = self._build_modules(self.spec)

    def predicted_mechanisms(self) -> tuple[str, ...]:
        """The ablation switches this episode's specification depends on: those that remove a module
        it builds, or that a built module consults."""
        used = set()
        for m in self.modules:
            used |= set(m.mechanisms)
        return tuple(x for x in MECHANISMS if x in used)

    def _build_modules(self, spec: StateSpec) -> list[Module]:
        return build_modules(self.ctx, spec, self.disabled)

    def _frame(self, frame: dict) -> None:
        if not self.modules:
            self.ctx.current = frame
            return
        self._feed(*self._perceive(frame))

    def _perceive(self, frame: dict) -> tuple[dict, list]:
        """The frame with its image denoised, and what the perception tools detect in it."""
        frame = {**frame, "front_rgb": self._denoise(frame["front_rgb"])}
        blobs = self._detect(
            frame["front_rgb"],
            frame["front_depth"],
            self._camera,
            kinds=self.kinds,
            exclude=np.asarray(frame["ee_pose"], dtype=np.float64)[:3],
        )
        return frame, blobs

    def _feed(self, frame: dict, blobs: list) -> None:
        self.ctx.current = frame
        for m in self.modules:
            m.frame(frame, blobs)

    def observe(self, executed: Subgoal | None, frames: list) -> None:
        """The frames recorded while ``executed`` ran (``info["frames"]``)."""
        self.trace.step += 1
        for f in frames:
            self._frame(f)
        if executed is not None:
            for m in self.modules:
                m.executed(executed, frames)

    # ------------------------------------------------------------------ access and rewrite
    def rewrite(self, proposal: Subgoal, obs: dict) -> tuple[Subgoal, dict]:
        check_keys(obs)
        record = {
            "proposal": proposal.text(),
            "read": False,
            "rewritten": False,
            "abstained": [],
            "modules": [m.name for m in self.modules],
        }
        if self.spec.empty:
            if not self._said_empty:
                self.trace.log("passthrough", reason="the instruction compiled to an empty specification")
                record["note"] = "instruction not understood: every proposal passes through unchanged"
                self._said_empty = True
            record["subgoal"] = proposal.text()
            return proposal, record
        obs = {**obs, "front_rgb": self._denoise(obs["front_rgb"])}
        self.ctx.current = obs
        view = self._detect(
            obs["front_rgb"],
            obs["front_depth"],
            self.ctx.camera,
            kinds=self.kinds,
            exclude=np.asarray(obs["ee_pose"], dtype=np.float64)[:3],
        )
        for m in self.modules:
            if hasattr(m, "note_proposal"):
                m.note_proposal(proposal)
        current = proposal
        for m in self.modules:
            if self.access == "always" or m.wants(current):
                record["read"] = True
                out = m.read(current, view)
                self.trace.log(
                    "read", module=m.name, proposal=current.text(), result=None if out is None else out.text()
                )
                if out is not None and out.point_outside(*obs["front_rgb"].shape[:2]) is not None:
                    # a remembered place projected off the image (possible with grounding disabled):
                    # no executor accepts it, so the proposal stands
                    self.trace.log("abstain", module=m.name, reason="the rewritten point lies outside the view")
                    out = None
                if out is None:
                    record["abstained"].append(m.name)
                else:
                    current = out
        record["rewritten"] = current != proposal
        record["subgoal"] = current.text()
        record["state"] = self.state()
        return current, record

    def state(self) -> dict:
        out = {}
        for m in self.modules:
            out.update(m.state())
        return _plain(out)


#: the families the vector's one-hot slots name ("": none understood)
FAMILIES = tuple(slot.split(":", 1)[1] for slot in VECTOR_LAYOUT if slot.startswith("family:"))
VECTOR_SIZE = len(VECTOR_LAYOUT)
_SLOT = {name: i for i, name in enumerate(VECTOR_LAYOUT)}


def memory_vector(memory: "SimpleARMMemory", record: dict) -> np.ndarray:
    """A fixed-size summary of the memory's state for learning agents (values in [0, 1]): the family,
    each module's own slots (``memory_module(vector=...)``), and whether this decision read the memory
    and rewrote the proposal.  The layout is :data:`~simplearm_gym.memory.registry.VECTOR_LAYOUT`."""
    v = np.zeros(VECTOR_SIZE, dtype=np.float32)
    fam = memory.spec.family if memory.spec.family in FAMILIES else ""
    v[_SLOT["family:" + fam]] = 1.0
    st = record.get("state") or memory.state()
    for m in memory.modules:
        for slot, value in m.vector(st).items():
            v[_SLOT[slot]] = value
    v[_SLOT["rewritten"]] = float(record.get("rewritten", False))
    v[_SLOT["read"]] = float(record.get("read", False))
    return v


def check_keys(obs: dict) -> None:
    missing = [k for k in REQUIRED_KEYS if k not in obs]
    if missing:
        raise KeyError(
            f"observation lacks {missing}; the memory needs {list(REQUIRED_KEYS)} "
            "(for RoboMME's list-valued format pass adapter='robomme')"
        )
