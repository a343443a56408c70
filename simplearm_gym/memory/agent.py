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
from .modules import BindingModule, DepositModule, Module, PickPlaceModule, PressModule, RouteModule, \
    StickRouteModule, SwingModule, VisitModule
from .imitation import InsertionModule
from .perception import Camera, Denoiser, Detector
from .manner import MannerModule
from .reference import HandledModule, MarkModule, PlacementModule
from .spec import StateSpec, compile_instruction
from .stores import EntityStore, ProgressStore, Trace, TrajectoryStore, _plain

#: Mechanisms ``disable=`` may name, for ablations.
MECHANISMS = ("binding", "count", "route", "flow", "gates", "grounding")
ACCESS_MODES = ("structured", "always")
REQUIRED_KEYS = ("front_rgb", "front_depth", "front_intrinsic", "front_extrinsic", "ee_pose", "gripper",
                 "instruction", "subgoal")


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

    def __init__(self, *, disable=(), access: str = "structured",
                 compiler: Callable[[str], StateSpec] = compile_instruction):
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
        self.ctx = Context(self._camera, trace, EntityStore(trace), ProgressStore(trace), TrajectoryStore(trace),
                           self.disabled)
        self.modules = self._build_modules(self.spec)

    def predicted_mechanisms(self) -> tuple[str, ...]:
        """The ablation switches this episode's specification depends on: those that remove a module
        it builds, or that a built module consults."""
        used = set()
        for m in self.modules:
            used |= set(m.mechanisms)
        return tuple(x for x in MECHANISMS if x in used)

    def _build_modules(self, spec: StateSpec) -> list[Module]:
        mods: list[Module] = []
        binding = None
        relations = [] if "binding" in self.disabled else list(spec.relations)
        for rel in relations:
            if rel.relation == "hidden_under":
                binding = BindingModule(self.ctx, rel, spec.counters)
        for c in spec.counters:
            if "count" in self.disabled:
                continue
            if c.event == "button_press":
                mods.append(PressModule(self.ctx, c, next_stage=binding.pick_subgoal if binding else None))
            elif c.event in ("swing", "pick_place"):
                color = next((r.colors[0] for r in spec.relations if r.colors), None)
                cls = SwingModule if c.event == "swing" else PickPlaceModule
                mods.append(cls(self.ctx, c, color))
            elif c.event == "deposit":
                mods.append(DepositModule(self.ctx, c))
            elif c.event == "visit":
                mods.append(VisitModule(self.ctx, c))
        by_relation = {r.relation: r for r in relations}
        counters = {c.event: c for c in spec.counters}
        if "highlighted" in by_relation and "pick_marked" in counters:
            mods.append(MarkModule(self.ctx, counters["pick_marked"]))
        if "handled_in_demo" in by_relation and "repick" in counters:
            mods.append(HandledModule(self.ctx, counters["repick"], by_relation["handled_in_demo"]))
        if binding is not None:
            mods.append(binding)
        for p in spec.procedures:
            if p.kind == "grid_route" and "route" not in self.disabled:
                mods.append(RouteModule(self.ctx))
            elif p.kind == "manner" and "route" not in self.disabled:
                mods.append(MannerModule(self.ctx))
            elif p.kind == "placement_sequence" and "placed_on" in by_relation:
                mods.append(PlacementModule(self.ctx, p, by_relation["placed_on"]))
            elif p.kind == "stick_route" and "route" not in self.disabled:
                mods.append(StickRouteModule(self.ctx))
            elif p.kind == "insertion" and "handled_in_demo" in by_relation:
                mods.append(InsertionModule(self.ctx))
        return mods

    def _frame(self, frame: dict) -> None:
        if not self.modules:
            self.ctx.current = frame
            return
        self._feed(*self._perceive(frame))

    def _perceive(self, frame: dict) -> tuple[dict, list]:
        """The frame with its image denoised, and what the perception tools detect in it."""
        frame = {**frame, "front_rgb": self._denoise(frame["front_rgb"])}
        blobs = self._detect(frame["front_rgb"], frame["front_depth"], self._camera, kinds=self.kinds,
                             exclude=np.asarray(frame["ee_pose"], dtype=np.float64)[:3])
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
        record = {"proposal": proposal.text(), "read": False, "rewritten": False, "abstained": [],
                  "modules": [m.name for m in self.modules]}
        if self.spec.empty:
            if not self._said_empty:
                self.trace.log("passthrough", reason="the instruction compiled to an empty specification")
                record["note"] = "instruction not understood: every proposal passes through unchanged"
                self._said_empty = True
            record["subgoal"] = proposal.text()
            return proposal, record
        obs = {**obs, "front_rgb": self._denoise(obs["front_rgb"])}
        self.ctx.current = obs
        view = self._detect(obs["front_rgb"], obs["front_depth"], self.ctx.camera, kinds=self.kinds,
                            exclude=np.asarray(obs["ee_pose"], dtype=np.float64)[:3])
        for m in self.modules:
            if hasattr(m, "note_proposal"):
                m.note_proposal(proposal)
        current = proposal
        for m in self.modules:
            if self.access == "always" or m.wants(current):
                record["read"] = True
                out = m.read(current, view)
                self.trace.log("read", module=m.name, proposal=current.text(),
                               result=None if out is None else out.text())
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


FAMILIES = ("", "bin_fill", "pick_times", "swing", "stop_cube", "unmask", "highlight", "repick", "placement_button",
            "placement_sequence", "manner", "insertion", "grid_route", "stick_route")
VECTOR_SIZE = 24


def memory_vector(memory: "SimpleARMMemory", record: dict) -> np.ndarray:
    """A fixed-size summary of the memory's state for learning agents (values in [0, 1])."""
    v = np.zeros(VECTOR_SIZE, dtype=np.float32)
    fam = memory.spec.family if memory.spec.family in FAMILIES else ""
    v[FAMILIES.index(fam)] = 1.0
    st = record.get("state") or memory.state()
    count = next((st[k] for k in ("swings", "placements", "visits", "buttons_pressed") if k in st), None)
    target = st.get("target")
    if "tally" in st:
        count, target = sum(st["tally"].values()), sum(st["quota"].values())
    if count is not None and target:
        v[14] = min(1.0, count / target)
        v[15] = float(count >= target)
    route = st.get("route")
    if route:
        v[16] = min(1.0, st.get("route_index", 0) / len(route))
        v[17] = 1.0
    binding = st.get("binding") or {}
    for i, c in enumerate(list(binding)[:3]):
        v[18 + i] = float(binding[c] is not None)
    if binding:
        v[21] = min(1.0, st.get("picks_done", 0) / len(binding))
    v[22] = float(record.get("rewritten", False))
    v[23] = float(record.get("read", False))
    return v


def check_keys(obs: dict) -> None:
    missing = [k for k in REQUIRED_KEYS if k not in obs]
    if missing:
        raise KeyError(f"observation lacks {missing}; the memory needs {list(REQUIRED_KEYS)} "
                       "(for RoboMME's list-valued format pass adapter='robomme')")
