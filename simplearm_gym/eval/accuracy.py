"""Memory accuracy: did the state the memory held at a decisive read match the oracle?

This is evaluation code, so unlike the memory it may read ``info["oracle"]`` and the task's name.  A
read is decisive when the memory was consulted for a field that history determines (which container,
how many repetitions are done, the next move of the route).  Each comparator returns ``True`` or
``False`` for a decisive read and ``None`` for a read that decides nothing.
"""

from __future__ import annotations

import re
from typing import Callable

import numpy as np

Comparator = Callable[[dict, dict, dict], "bool | None"]
COMPARATORS: dict[str, Comparator] = {}


def comparator(task: str):
    def register(fn: Comparator) -> Comparator:
        COMPARATORS[task] = fn
        return fn

    return register


def _nearest(xy, positions: dict) -> tuple[str, float]:
    names = list(positions)
    d = [float(np.hypot(*(np.asarray(positions[n]) - np.asarray(xy)))) for n in names]
    i = int(np.argmin(d))
    return names[i], d[i]


@comparator("VideoUnmask")
@comparator("VideoUnmaskSwap")
@comparator("ButtonUnmask")
@comparator("ButtonUnmaskSwap")
def _unmask(record: dict, state: dict, oracle: dict):
    """At a container pick: the presses counted (tasks with buttons), and the cover bound to the
    colour due now is the container that really hides it (containers already lifted need no tracking)."""
    if not record["subgoal"].startswith("pick up the container"):
        return None
    tracks = {str(k): v for k, v in (state.get("tracks") or {}).items()}
    pressed = len(oracle.get("buttons_pressed") or [])
    if pressed and state.get("buttons_pressed") != pressed:
        return False
    binding = state.get("binding") or {}
    due = list(binding)[state.get("picks_done", 0) :][:1]  # the colour this pick is for (instruction order)
    for color in due:
        track = binding[color]
        if track is None or str(track) not in tracks:
            return False
        name, dist = _nearest(tracks[str(track)], oracle["container_positions"])
        if name != oracle["bindings"][color] or dist > 0.05:
            return False
    return True


@comparator("SwingXtimes")
def _swing_xtimes(record: dict, state: dict, oracle: dict):
    if "swings" not in state or oracle["subgoal_verb"] not in ("move_to", "put_down"):
        return None
    return state["swings"] == oracle["swings_done"] and len(state.get("sides_reached", [])) == oracle["zone_entries"]


@comparator("PatternLock")
def _pattern_lock(record: dict, state: dict, oracle: dict):
    if "route" not in state or oracle["route_index"] >= len(oracle["moves"]):
        return None
    return list(state["route"]) == list(oracle["moves"]) and state["route_index"] == oracle["route_index"]


@comparator("RouteStick")
def _route_stick(record: dict, state: dict, oracle: dict):
    """At a route proposal: the legs remembered are the demonstrated ones (neighbour and way round)
    and the progress is the oracle's, so the leg the memory proposes next is the one due."""
    if (
        "route" not in state
        or not record.get("proposal", record["subgoal"]).startswith("move to the nearest")
        or oracle["route_index"] >= len(oracle["legs"])
    ):
        return None
    return list(state["route"]) == list(oracle["legs"]) and state["route_index"] == oracle["route_index"]


@comparator("PickXtimes")
def _pick_xtimes(record: dict, state: dict, oracle: dict):
    """At a pick or a press with a free gripper: the cycles counted are the cycles done."""
    if "placements" not in state or oracle["subgoal_verb"] not in ("pick", "press"):
        return None
    return state["placements"] == oracle["placements_done"]


@comparator("PickTally")
def _pick_tally(record: dict, state: dict, oracle: dict):
    """As PickXtimes, and the discs counted are the discs shown."""
    placed = _pick_xtimes(record, state, oracle)
    return None if placed is None else placed and state.get("shown_count") == oracle["n_repeats"]


@comparator("BinFill")
def _bin_fill(record: dict, state: dict, oracle: dict):
    """At a pick or the press: the tally per colour is the bin's."""
    if "tally" not in state or oracle["subgoal_verb"] not in ("pick", "press", "wait"):
        return None
    return all(
        state["tally"].get(c, 0) == oracle["tally"].get(c, 0) for c in set(state["tally"]) | set(oracle["quota"])
    )


@comparator("StopCube")
def _stop_cube(record: dict, state: dict, oracle: dict):
    """At the timed press: the visits counted are the visits made, and the press is timed inside the
    window of the visit asked for."""
    m = re.search(r"at step (\d+)", record["subgoal"])
    if "visits" not in state or not record["subgoal"].startswith("press") or not m:
        return None
    lo, hi = oracle["press_window"]
    return state["visits"] == oracle["visits_done"] and lo <= int(m.group(1)) <= hi


def _same_places(remembered, true_xy, tol: float = 0.03) -> bool:
    """Each true place has one remembered place within ``tol``, and nothing else is remembered."""
    if len(remembered) != len(true_xy):
        return False
    left = [np.asarray(p) for p in remembered]
    for xy in true_xy:
        d = [float(np.linalg.norm(p - np.asarray(xy))) for p in left]
        if not d or min(d) > tol:
            return False
        left.pop(int(np.argmin(d)))
    return True


@comparator("PickHighlight")
def _pick_highlight(record: dict, state: dict, oracle: dict):
    """At a pick: the cubes remembered as highlighted are the highlighted ones, and the count of
    those picked is right."""
    if "marks" not in state or not record["subgoal"].startswith("pick up"):
        return None
    return _same_places([m["xy"] for m in state["marks"]], oracle["highlighted"].values()) and state[
        "marks_picked"
    ] == len(oracle["highlighted_picked"])


@comparator("VideoRepick")
def _video_repick(record: dict, state: dict, oracle: dict):
    """At a pick: the cube followed from the video is the one it picked, and the repetitions counted
    are those done."""
    if "handled_xy" not in state or not record["subgoal"].startswith("pick up"):
        return None
    xy = state["handled_xy"]
    return (
        xy is not None
        and float(np.linalg.norm(np.subtract(xy, oracle["target_xy"]))) < 0.03
        and state["repicks"] == oracle["repicks_done"]
    )


@comparator("VideoPlaceButton")
@comparator("VideoPlaceOrder")
def _video_place(record: dict, state: dict, oracle: dict):
    """At the place: the target the memory answers with lies where the correct target is now (on its
    disc, and nearer to it than to any other target)."""
    if "answer_xy" not in state or not record["subgoal"].startswith("place"):
        return None
    xy = state["answer_xy"]
    if xy is None:
        return False
    name, dist = _nearest(xy, oracle["target_positions"])
    return dist < 0.04 and oracle["target_positions"][name] == oracle["correct_target_xy"]


@comparator("MoveCube")
def _move_cube(record: dict, state: dict, oracle: dict):
    """At any read: the manner the memory parsed from the video is the one it showed."""
    if "manner" not in state:
        return None
    return state["manner"] == oracle["manner"]


@comparator("InsertPeg")
def _insert_peg(record: dict, state: dict, oracle: dict):
    """At a pick or an insertion proposal: the end remembered lies where the demonstrated end of the
    demonstrated peg lay (nearer to it than to any of the other five ends), and the side is the
    demonstrated one."""
    proposal = record.get("proposal", record["subgoal"]).lower()
    if "grasped_end_xy" not in state or not proposal.startswith(("pick up the peg", "insert")):
        return None
    xy = state["grasped_end_xy"]
    if xy is None or state.get("insertion_side") != oracle["side"]:
        return False
    name, dist = _nearest(xy, oracle["end_positions"])
    return name == oracle["grasp_link"] and dist < 0.04


def score_read(task: str, memory_info: dict, oracle: dict) -> bool | None:
    """Score one step's ``info["memory"]`` against that step's ``info["oracle"]``."""
    fn = COMPARATORS.get(task)
    if fn is None or not memory_info.get("read") or not memory_info.get("state"):
        return None
    return fn(memory_info, memory_info["state"], oracle)


class AccuracyMeter:
    """Accumulates decisive reads over an episode."""

    def __init__(self, task: str):
        self.task = task
        self.reads = 0
        self.correct = 0

    def update(self, info: dict) -> None:
        if "memory" not in info or info.get("status", "ongoing") != "ongoing":
            return  # a read on the terminal observation decides nothing
        verdict = score_read(self.task, info["memory"], info["oracle"])
        if verdict is not None:
            self.reads += 1
            self.correct += int(verdict)

    def summary(self) -> dict:
        return {
            "decisive_reads": self.reads,
            "correct_reads": self.correct,
            "memory_accurate": (self.correct == self.reads) if self.reads else None,
        }
