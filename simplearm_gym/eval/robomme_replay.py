"""Recorded RoboMME episodes replayed through MemoryWrapper, offline, and the memory's decisions scored.

A recording (``scripts/record_robomme.py``) is one folder per episode: ``frames.npz`` holds every
frame RoboMME returned, stacked (``front_rgb``, ``front_depth``, ``eef_state``, ...), with
``step_of_frame`` saying which call returned it (0: reset, k: the k-th step); ``steps.jsonl`` has one
line per call: the command that RoboMME's oracle sent, and the info (``task_goal``,
``available_multi_choices``, intrinsics, the simulator's elapsed steps), plus, for scoring only,
where each choice's candidate objects appeared in the front image.

The replay serves the recorded calls in order to :class:`~simplearm_gym.wrappers.memory.MemoryWrapper`
with ``adapter="robomme"``: the memory sees what it would have seen live, and the command read back at
each step is the oracle's (the trajectory is the oracle's).  At every decision a *proposer* gives the
proposal: ``"oracle"`` proposes the oracle's next command, ``"blind"`` the same with its
history-dependent part replaced by a wrong alternative (another container, the other button, press
instead of going on, another move): what a composer without memory may propose.  The memory's subgoal
is turned into a RoboMME command and compared with the oracle's (same choice, and for a choice with a
point, the same candidate object).  This module reads only the recording; it imports no simulator.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

#: frames.npz arrays -> RoboMME observation keys
OBS_KEYS = {
    "front_rgb": "front_rgb_list",
    "front_depth": "front_depth_list",
    "eef_state": "eef_state_list",
    "gripper_state": "gripper_state_list",
    "joint_state": "joint_state_list",
    "front_camera_extrinsic": "front_camera_extrinsic_list",
    "wrist_rgb": "wrist_rgb_list",
    "wrist_depth": "wrist_depth_list",
    "wrist_camera_extrinsic": "wrist_camera_extrinsic_list",
}
#: info entries served back to the adapter (the oracle's texts are left out: nothing may read them)
INFO_KEYS = (
    "task_goal",
    "available_multi_choices",
    "front_camera_intrinsic",
    "wrist_camera_intrinsic",
    "status",
    "elapsed_steps",
)
COMPLETE = "complete"


@dataclass
class Call:
    """One reset or step of a recorded episode."""

    obs: dict
    info: dict
    command: dict | None  # what the oracle sent to get here (None at reset)
    candidates: dict  # choice label -> [(y, x), ...] of its candidate objects (scoring only)
    candidate_names: dict = field(default_factory=dict)  # choice label -> the candidates' names
    terminated: bool = False
    truncated: bool = False


@dataclass
class Recording:
    task: str
    episode: int
    split: str
    calls: list[Call] = field(default_factory=list)
    status: str = ""

    @property
    def decisions(self) -> int:
        return len(self.calls) - 1


def recording_folders(root: str | Path, tasks: Iterable[str] | None = None, split: str = "val") -> list[Path]:
    """The complete recordings under ``root/split/<Task>/ep<k>/``, by task and episode."""
    base = Path(root) / split
    if not base.is_dir():
        raise FileNotFoundError(f"no recordings under {base}; make them with scripts/record_robomme.py")
    wanted = set(tasks) if tasks else None
    out = []
    for task_dir in sorted(p for p in base.iterdir() if p.is_dir()):
        if wanted is not None and task_dir.name not in wanted:
            continue
        eps = [p for p in task_dir.glob("ep*") if (p / COMPLETE).exists()]
        out += sorted(eps, key=lambda p: int(p.name[2:]))
    return out


def load_recording(folder: str | Path) -> Recording:
    folder = Path(folder)
    lines = [json.loads(x) for x in (folder / "steps.jsonl").read_text().splitlines() if x.strip()]
    with np.load(folder / "frames.npz", allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    which = arrays.pop("step_of_frame")
    # per-call arrays (e.g. the wrist kept only at each call's last frame) have their own index
    rec = Recording(task=folder.parent.name, episode=int(folder.name[2:]), split=folder.parent.parent.name)
    for k, line in enumerate(lines):
        sel = np.flatnonzero(which == k)
        obs = {}
        for key, name in OBS_KEYS.items():
            if key in arrays and len(arrays[key]) == len(which):
                obs[name] = list(arrays[key][sel])
            elif f"{key}_last" in arrays:  # one per call
                obs[name] = [arrays[f"{key}_last"][k]] * len(sel)
        info = {key: line["info"][key] for key in INFO_KEYS if key in line.get("info", {})}
        for key in ("front_camera_intrinsic", "wrist_camera_intrinsic"):
            if key in info:
                info[key] = np.asarray(info[key], dtype=np.float64)
        if "sim_elapsed_steps" in line:
            info["elapsed_steps"] = line["sim_elapsed_steps"]
        cands = {
            str(lbl).lower(): [tuple(map(int, p)) for p in pts] for lbl, pts in (line.get("candidates") or {}).items()
        }
        names = {
            str(lbl).lower(): list(v) for lbl, v in ((line.get("oracle") or {}).get("candidate_names") or {}).items()
        }
        rec.calls.append(
            Call(
                obs, info, line.get("command"), cands, names, bool(line.get("terminated")), bool(line.get("truncated"))
            )
        )
        rec.status = str(line.get("info", {}).get("status", rec.status))
    return rec


class ReplayEnv:
    """Serves a recording's calls in order, whatever command it is sent (the trajectory is the oracle's)."""

    observation_space = action_space = None
    metadata: dict = {}

    def __init__(self, recording: Recording):
        self.recording = recording
        self.k = 0

    def reset(self, seed=None, options=None):
        self.k = 0
        call = self.recording.calls[0]
        return call.obs, dict(call.info)

    def step(self, action):
        self.k += 1
        call = self.recording.calls[self.k]
        return call.obs, 0.0, call.terminated, call.truncated, dict(call.info)

    def close(self):
        pass


# ------------------------------------------------------------------ what depends on history
@dataclass(frozen=True)
class HistoryRule:
    """Which of a task's decisions depend on history, as RoboMME's choice action texts.

    ``confusable``: groups of actions a memoryless composer cannot tell apart (go on or stop, which
    button, which side, which move); an oracle action in a group gets another of the group as its
    wrong alternative.  ``object_choice``: actions whose object (the point) is history (which
    container, which cube the video picked); the wrong alternative points at another candidate.
    """

    confusable: tuple[tuple[str, ...], ...] = ()
    object_choice: tuple[str, ...] = ()
    alike_by_color: tuple[str, ...] = ()  # actions for which any candidate of the same colour will do
    #: actions whose objects the instruction asks for as a set, in any order (RoboMME's success checks
    #: count each object once, whenever): a command naming an object that the oracle itself takes with
    #: the same action later in the episode is as right as the oracle's own
    order_free: tuple[str, ...] = ()


_MOVES = tuple(
    f"move {d}"
    for d in (
        "forward",
        "backward",
        "left",
        "right",
        "forward-left",
        "forward-right",
        "backward-left",
        "backward-right",
    )
)
_ROUTES = tuple(
    f"move to the nearest {s} target by circling around the stick {r}"
    for r in ("clockwise", "counterclockwise")
    for s in ("left", "right")
)
#: Evaluation knowledge of RoboMME's sixteen tasks (never seen by the memory).
HISTORY_RULES: dict[str, HistoryRule] = {
    "BinFill": HistoryRule(
        confusable=(("pick up the cube", "press the button"),),
        alike_by_color=("pick up the cube",),
        order_free=("pick up the cube",),
    ),
    "PickXtimes": HistoryRule(
        confusable=(("pick up the cube", "press the button to stop"),), alike_by_color=("pick up the cube",)
    ),
    "SwingXtimes": HistoryRule(confusable=(("move to the top of the target", "put the cube on the table"),)),
    "StopCube": HistoryRule(confusable=(("remain static", "press button to stop the cube"),)),
    "VideoUnmask": HistoryRule(object_choice=("pick up the container",)),
    "VideoUnmaskSwap": HistoryRule(object_choice=("pick up the container",)),
    "ButtonUnmask": HistoryRule(object_choice=("pick up the container",)),
    "ButtonUnmaskSwap": HistoryRule(
        confusable=(("press the first button", "press the second button"),), object_choice=("pick up the container",)
    ),
    "PickHighlight": HistoryRule(
        object_choice=("pick up the highlighted cube",), order_free=("pick up the highlighted cube",)
    ),
    "VideoRepick": HistoryRule(
        confusable=(("pick up the cube", "press the button to finish"),), object_choice=("pick up the cube",)
    ),
    "VideoPlaceButton": HistoryRule(object_choice=("drop onto",)),
    "VideoPlaceOrder": HistoryRule(object_choice=("drop onto",)),
    "MoveCube": HistoryRule(
        confusable=(("pick up the peg", "close gripper and push the cube to the target", "pick up the cube"),)
    ),
    "InsertPeg": HistoryRule(
        confusable=(("insert the peg from the right side", "insert the peg from the left side"),),
        object_choice=("pick up the peg by grasping one end",),
    ),
    "PatternLock": HistoryRule(confusable=(_MOVES,)),
    "RouteStick": HistoryRule(confusable=(_ROUTES,)),
}


def _choices(call: Call) -> dict[str, dict]:
    return {str(c["label"]).lower(): c for c in call.info.get("available_multi_choices") or []}


def _nearest(point, candidates) -> int | None:
    if point is None or not candidates:
        return None
    d = [np.hypot(point[0] - c[0], point[1] - c[1]) for c in candidates]
    return int(np.argmin(d))


_COLORS = ("red", "green", "blue", "yellow", "purple", "orange", "white", "black", "grey", "gray", "pink", "cyan")


def _color_of(name: str | None) -> str | None:
    words = set(str(name or "").lower().replace("-", "_").split("_"))
    return next((c for c in _COLORS if c in words), None)


def same_command(a: dict | None, b: dict | None, call: Call, alike_by_color: bool = False) -> bool:
    """Whether two RoboMME commands do the same thing: one choice, and where it takes a point, the
    same candidate object (the one nearest each point, as RoboMME resolves a point), or, where any
    will do (``alike_by_color``), a candidate of the same colour."""
    if a is None or b is None:
        return a is b
    la, lb = str(a.get("choice", "")).lower(), str(b.get("choice", "")).lower()
    if la != lb:
        return False
    pa, pb = (c.get("point") if c.get("point") is not None and np.size(c.get("point")) else None for c in (a, b))
    if pa is None or pb is None:
        return pa is None and pb is None or la not in call.candidates
    cands = call.candidates.get(la)
    if cands:
        ia, ib = _nearest(pa, cands), _nearest(pb, cands)
        names = call.candidate_names.get(la) or []
        if ia != ib and alike_by_color and len(names) == len(cands):
            return _color_of(names[ia]) is not None and _color_of(names[ia]) == _color_of(names[ib])
        return ia == ib
    return bool(np.hypot(pa[0] - pb[0], pa[1] - pb[1]) <= 12)


def object_of(command: dict | None, call: Call, by_color: bool = False) -> str | None:
    """The candidate object a command's point names (its colour with ``by_color``); None for a
    command without a point or a choice whose candidates are not named."""
    if not command or command.get("point") is None or not np.size(command.get("point")):
        return None
    label = str(command.get("choice", "")).lower()
    cands, names = call.candidates.get(label), call.candidate_names.get(label) or []
    if not cands or len(names) != len(cands):
        return None
    name = names[_nearest(command["point"], cands)]
    return _color_of(name) if by_color else name


def action_of(command: dict | None, call: Call) -> str | None:
    return _choices(call).get(str((command or {}).get("choice", "")).lower(), {}).get("action")


def taken_later(calls: list[Call], rule: HistoryRule) -> list[set]:
    """For each decision k, the (action, object) pairs of the oracle's order-free commands from k on
    (the oracle's command at decision k is ``calls[k + 1].command``, chosen from ``calls[k]``)."""
    out, seen = [set() for _ in calls], set()
    for j in range(len(calls) - 1, 0, -1):
        action = action_of(calls[j].command, calls[j - 1])
        if action in rule.order_free:
            seen = seen | {(action, object_of(calls[j].command, calls[j - 1], action in rule.alike_by_color))}
        out[j - 1] = seen
    return out


def is_right(command: dict | None, oracle: dict, call: Call, rule: HistoryRule, later: set) -> bool:
    """Whether ``command`` does what the oracle's does at ``call``, or, for an order-free action,
    takes an object the oracle itself takes later (``later``: :func:`taken_later`'s set)."""
    action = action_of(oracle, call)
    if same_command(command, oracle, call, action in rule.alike_by_color):
        return True
    if action not in rule.order_free or action_of(command, call) != action:
        return False
    name = object_of(command, call, action in rule.alike_by_color)
    return name is not None and (action, name) in later


def wrong_alternative(
    task: str, call: Call, oracle: dict, rng: np.random.Generator, also_right: Callable[[dict], bool] | None = None
) -> dict | None:
    """A command a memoryless composer might give instead of the oracle's, differing only in what
    depends on history; None where the decision does not depend on history.  ``also_right`` tells
    the commands that would be as right as the oracle's (another object of an order-free set): they
    are no alternative."""
    rule = HISTORY_RULES.get(task, HistoryRule())
    choices = _choices(call)
    label = str(oracle.get("choice", "")).lower()
    action = choices.get(label, {}).get("action")
    by_action = {c["action"]: lbl for lbl, c in choices.items()}
    options = []
    for group in rule.confusable:
        if action in group:
            for other in group:
                if other != action and other in by_action:
                    alt_label = by_action[other]
                    cmd = {"choice": alt_label.upper()}
                    if choices[alt_label].get("need_parameter"):
                        pts = call.candidates.get(alt_label) or []
                        if not pts:
                            continue
                        cmd["point"] = list(pts[int(rng.integers(len(pts)))])
                    options.append(cmd)
    if action in rule.object_choice and np.size(oracle.get("point") or []):
        pts = call.candidates.get(label) or []
        mine = _nearest(oracle["point"], pts)
        others = [p for i, p in enumerate(pts) if i != mine]
        options += [{"choice": label.upper(), "point": list(p)} for p in others]
    if also_right is not None:
        options = [o for o in options if not also_right(o)]
    if not options:
        return None
    return options[int(rng.integers(len(options)))]


# ------------------------------------------------------------------ the replay
@dataclass
class Decision:
    task: str
    episode: int
    index: int
    oracle: dict
    proposal: dict
    memory: dict | None
    history: bool  # the decision depends on history (a wrong alternative exists)
    right: bool  # the memory's command does what the oracle's does
    proposal_right: bool  # the proposal itself did
    rewritten: bool
    error: str = ""

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def replay(
    recording: Recording, proposer: str = "blind", seed: int = 0, wrapper_kwargs: dict | None = None
) -> list[Decision]:
    """Replay ``recording`` through MemoryWrapper with ``proposer`` ("blind" or "oracle") proposals."""
    from ..wrappers.memory import MemoryWrapper
    from ..wrappers.robomme import RoboMMEAdapter

    if proposer not in ("blind", "oracle"):
        raise ValueError(f"proposer={proposer!r} not known; accepted: 'blind', 'oracle'")
    rng = np.random.default_rng([seed, recording.episode, len(recording.task)])
    adapter = RoboMMEAdapter()
    state = {"k": 0, "proposal": None, "history": False}
    calls = recording.calls

    rule = HISTORY_RULES.get(recording.task, HistoryRule())
    later = taken_later(calls, rule)

    def right(command, oracle, k) -> bool:
        return is_right(command, oracle, calls[k], rule, later[k])

    def compose(obs):
        k = state["k"]
        oracle = calls[k + 1].command if k + 1 < len(calls) else None
        if oracle is None:
            state["proposal"], state["history"] = None, False
            return "do nothing"
        alt = wrong_alternative(recording.task, calls[k], oracle, rng, also_right=lambda c: right(c, oracle, k))
        state["history"] = alt is not None
        chosen = alt if (proposer == "blind" and alt is not None) else oracle
        state["proposal"] = chosen
        return adapter.read_command(chosen)

    env = MemoryWrapper(ReplayEnv(recording), adapter=adapter, composer=compose, **(wrapper_kwargs or {}))
    out: list[Decision] = []
    obs, info = env.reset()
    for k in range(len(calls) - 1):
        oracle = calls[k + 1].command
        proposal = state["proposal"]
        try:
            mem_cmd = adapter.to_command(obs["subgoal"])
            err = ""
        except ValueError as exc:
            mem_cmd, err = None, str(exc)
        out.append(
            Decision(
                recording.task,
                recording.episode,
                k,
                oracle,
                proposal,
                mem_cmd,
                state["history"],
                right(mem_cmd, oracle, k),
                right(proposal, oracle, k),
                bool(info["memory"]["rewritten"]),
                err,
            )
        )
        state["k"] = k + 1
        obs, _, _, _, info = env.step(oracle)  # what ran is the oracle's command
    return out


def summarize(decisions: list[Decision]) -> dict:
    """Per task: the history-dependent decisions whose proposal was wrong and how many of them the
    memory set right, and the decisions whose proposal was right and how many the memory overturned."""
    table: dict[str, dict] = {}
    for d in decisions:
        row = table.setdefault(
            d.task,
            {
                "episodes": set(),
                "decisions": 0,
                "to_set_right": 0,
                "set_right": 0,
                "correct_proposals": 0,
                "overturned": 0,
            },
        )
        row["episodes"].add(d.episode)
        row["decisions"] += 1
        if d.history and not d.proposal_right:
            row["to_set_right"] += 1
            row["set_right"] += int(d.right)
        if d.proposal_right:
            row["correct_proposals"] += 1
            row["overturned"] += int(not d.right)
    for row in table.values():
        row["episodes"] = len(row["episodes"])
    return table


def replay_all(
    folders: Iterable[Path], proposer: str, seed: int = 0, progress: Callable[[str], None] | None = None
) -> list[Decision]:
    out = []
    for folder in folders:
        rec = load_recording(folder)
        got = replay(rec, proposer, seed)
        out += got
        if progress:
            row = summarize(got)[rec.task]
            progress(
                f"{rec.task} ep{rec.episode} ({proposer}): set right {row['set_right']}/{row['to_set_right']}, "
                f"overturned {row['overturned']}/{row['correct_proposals']}"
            )
    return out
