"""The manner of moving an object, read from a demonstration and used to constrain the verb.

The SimpleARM paper's schema had no field for *how* a demonstration moved something; this module
adds one.  The manner is parsed from what the demonstration's gripper did, in proprioception and
detections only:

* it closed on the cube (a cube between the fingers, still there as the hand rose): pick and place;
* it closed on something else (the fingers stopped at an object's width away from the cube), and
  the cube ended elsewhere: hooked with a tool;
* it closed on nothing (the fingers shut) low down, and the cube ended elsewhere, or the shut hand
  swept on from the cube (a pushing hand often ends over the cube and hides it): pushed with the
  gripper.

It is decided once the demonstration is over (the arm hides the cube for much of a push).

The agent's proposal keeps its objects where it named them, but its verb follows the manner.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..subgoal import Subgoal
from .modules import GripWatch, Module, ee, holding, procedure
from .perception import nearest
from .registry import memory_module
from .stores import VERIFIED

MANNERS = ("peg_push", "gripper_push", "grasp_putdown")
CLOSED_EMPTY = 0.01  # the fingers shut on nothing
MOVED = 0.02  # a cube that ends this far from where it began was moved
LIFT = 0.03  # a closing is a grasp once the hand has risen this much with the fingers still on something
NEAR_CUBE = 0.05  # a shut hand this near the cube's last sighting (centre to centre) is at the cube


@dataclass(frozen=True)
class MannerState:
    manner: str | None  # one of MANNERS, once the demonstration is over
    manner_evidence: list


@memory_module(order=51)
class MannerModule(Module):
    name = "manner"
    mechanisms = ("route",)
    kinds = ("cube", "target", "block")
    State = MannerState

    @classmethod
    def from_spec(cls, ctx, spec, disabled):
        return cls(ctx) if procedure(spec, "manner") and "route" not in disabled else None

    def __init__(self, ctx):
        super().__init__(ctx)
        self.grip = GripWatch()
        self.manner: str | None = None
        self.evidence: list[str] = []
        self.grasped_cube = self.grasped_other = self.closed_low = False
        self.seen_demo = self.decided = False
        self.grasp: tuple[float, bool] | None = None  # (hand height, on the cube) of a closing not yet confirmed
        self.first_cube: np.ndarray | None = None
        self.last_cube: np.ndarray | None = None
        self.recent_cubes: list = []
        self.sweep: list | None = None  # where the shut, low hand began (by the cube) and last was

    # ------------------------------------------------------------------ the demonstration
    def frame(self, frame, blobs):
        if self.manner is not None or self.decided:
            return
        if not frame.get("demonstration"):
            if self.seen_demo:  # the demonstration is over: what did it do?
                self._finish()
            return
        self.seen_demo = True
        hand, width = ee(frame), float(np.asarray(frame["gripper"]).reshape(-1)[0])
        cubes = [b for b in blobs if b.kind == "cube"]
        event = self.grip.update(frame)
        if event == "grasp":  # a candidate: the fingers pass through an object's width as they shut, too
            on_cube = nearest(self.recent_cubes or cubes, hand, "cube", 0.035) is not None or (
                self.last_cube is not None and float(np.linalg.norm(self.last_cube - hand[:2])) < 0.035
            )  # hidden by the hand
            self.grasp = (hand[2], on_cube)
        elif event == "release":
            self.grasp = None
        elif self.grasp is not None and self.grip.was_holding and hand[2] > self.grasp[0] + LIFT:
            if self.grasp[1]:  # still held as the hand rose: it was a grasp
                self.grasped_cube = True
            else:
                self.grasped_other = True
            self.grasp = None
        if width < CLOSED_EMPTY and hand[2] < 0.06:
            self.closed_low = True
            near = self.last_cube is not None and float(np.linalg.norm(self.last_cube - hand[:2])) < NEAR_CUBE
            if self.sweep is None and near:
                self.sweep = [hand[:2].copy(), hand[:2].copy()]
            elif self.sweep is not None:
                self.sweep[1] = hand[:2].copy()
        if cubes:
            cube = min(
                cubes,
                key=lambda b: np.linalg.norm(
                    b.position[:2] - (self.last_cube if self.last_cube is not None else b.position[:2])
                ),
            )
            if self.first_cube is None:
                self.first_cube = cube.position[:2].copy()
            self.last_cube = cube.position[:2].copy()
        self.recent_cubes = cubes

    def _finish(self) -> None:
        self.decided = True
        moved = self.first_cube is not None and float(np.linalg.norm(self.last_cube - self.first_cube)) > MOVED
        # the hand that pushes often ends over the cube and hides it: its own sweep from the cube counts
        swept = self.sweep is not None and float(np.linalg.norm(self.sweep[1] - self.sweep[0])) > MOVED
        if self.grasped_cube:
            manner, why = "grasp_putdown", "the fingers closed on the cube"
        elif self.grasped_other and moved:
            manner, why = "peg_push", "the fingers closed on another object, and the cube moved"
        elif self.closed_low and (moved or swept):
            why = "the cube moved" if moved else "the hand swept on from the cube"
            manner, why = "gripper_push", f"the fingers shut on nothing low down, and {why}"
        else:
            self.ctx.entities.write("manner", "procedure", gate=False, evidence="no grasp or push of the cube seen")
            return
        self.evidence.append(why)
        self.ctx.entities.write(
            "manner", "procedure", gate=True, evidence=why, status=VERIFIED, extra={"manner": manner}
        )
        self.manner = manner

    # ------------------------------------------------------------------ reading
    def wants(self, proposal):
        return proposal.verb in ("pick", "push", "hook", "place", "put_down", "wait")

    def read(self, proposal, view):
        if self.manner is None:
            self.ctx.trace.log("abstain", module=self.name, reason="no manner seen in the demonstration")
            return None
        cube = max((b for b in view if b.kind == "cube"), key=lambda b: b.area, default=None)
        goal = max((b for b in view if b.kind == "target" and b.area >= 20), key=lambda b: b.area, default=None)
        held = holding(self.ctx.current)
        if self.manner == "grasp_putdown":
            if held:
                return self._with(goal, lambda g: Subgoal("place", "place the cube onto the target at <>", (g.pixel,)))
            return self._with(cube, lambda c: Subgoal("pick", "Pick up the cube at <>", (c.pixel,)))
        if self.manner == "gripper_push":
            if held:
                self.ctx.trace.log("abstain", module=self.name, reason="something is held; a push needs a free gripper")
                return None
            return self._two(cube, goal, "push", "Close the gripper and push the cube at <> to the target at <>")
        if held:
            return self._two(cube, goal, "hook", "Hook the cube at <> to the target at <> with the peg")
        if proposal.verb == "pick" and "peg" in proposal.phrase and proposal.point:
            return proposal
        tool = self._tool(view, cube)
        return self._with(tool, lambda t: Subgoal("pick", "Pick up the peg at <>", (t.pixel,)))

    def _tool(self, view, cube):
        """The tool: a low object that is not the cube (the cube stands out by colour)."""
        cands = [
            b
            for b in view
            if b.kind == "block"
            and b.area >= 20
            and (cube is None or np.linalg.norm(b.position[:2] - cube.position[:2]) > 0.05)
        ]
        return max(cands, key=lambda b: b.area, default=None)

    def _with(self, blob, make):
        if blob is None:
            self.ctx.trace.log("abstain", module=self.name, reason="what the manner acts on is not in view")
            return None
        return make(blob)

    def _two(self, cube, goal, verb, phrase):
        if cube is None or goal is None:
            self.ctx.trace.log("abstain", module=self.name, reason="the cube or the target is not in view")
            return None
        return Subgoal(verb, phrase, (cube.pixel, goal.pixel))

    def snapshot(self):
        return MannerState(self.manner, list(self.evidence))
