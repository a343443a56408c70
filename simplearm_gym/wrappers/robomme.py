"""Bridge between the real RoboMME benchmark and SimpleARM's observation and subgoal formats.

RoboMME returns every observation value as a list (the frames since the last step, or the
conditioning video at reset, with the current frame last), depth as int16 millimetres, the
end-effector as ``[x, y, z, roll, pitch, yaw]``, each finger's opening separately, the instruction
as ``info["task_goal"]`` (a list of phrasings), and, in its ``multi_choice`` action space, the
commands it accepts as ``info["available_multi_choices"]`` (``label``, ``action`` text,
``need_parameter``: whether the command takes a ``[y, x]`` point on the front image).

The bridge runs both ways:

* :meth:`RoboMMEAdapter.convert` turns RoboMME's observation and info into ours, checking shapes,
  dtypes and values, with the frames on the simulator's clock when the environment reports it;
* :meth:`RoboMMEAdapter.read_command` reads a RoboMME command ``{"choice", "point"}`` back as the
  subgoal it executes, and :meth:`RoboMMEAdapter.to_command` turns a subgoal into the command whose
  action text and verb match it.

RoboMME's own subgoal texts (``simple_subgoal_online``, ``grounded_subgoal_online``) are the
oracle's: the adapter leaves them where RoboMME put them, for evaluation
(:func:`simplearm_gym.eval.robomme.robomme_oracle`), and never reads them.  Nothing here imports a
simulator or relies on gymnasium 1.x behaviour of the environment, which on RoboMME is a gymnasium
0.29 one.
"""

from __future__ import annotations

import re
from typing import Any, Mapping

import gymnasium as gym
import numpy as np

from ..subgoal import SLOT, Subgoal, infer_verb, parse_subgoal

#: Observation keys the adapter needs, and the ones it uses when present.
ROBOMME_REQUIRED = (
    "front_rgb_list",
    "front_depth_list",
    "eef_state_list",
    "gripper_state_list",
    "front_camera_extrinsic_list",
)
ROBOMME_OPTIONAL = ("wrist_rgb_list", "wrist_depth_list", "joint_state_list", "wrist_camera_extrinsic_list")
INTRINSIC_KEYS = ("front_camera_intrinsic", "front_camera_intrinsic_list")
WRIST_INTRINSIC_KEYS = ("wrist_camera_intrinsic", "wrist_camera_intrinsic_list")
#: Info keys that may carry the simulator's elapsed control steps after the call.
CLOCK_KEYS = ("elapsed_steps", "sim_elapsed_steps")


def rpy_to_quat_wxyz(rpy) -> np.ndarray:
    """Roll-pitch-yaw (extrinsic x, y, z; the usual robot convention) to a unit quaternion (w, x, y, z)."""
    r, p, y = (float(v) / 2.0 for v in np.asarray(rpy, dtype=np.float64)[:3])
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


def _array(value, key: str, index: int | None = None) -> np.ndarray:
    """``value`` as an array (torch tensors and nested lists included), or an error naming the key."""
    where = key if index is None else f"{key}[{index}]"
    if hasattr(value, "detach"):  # a torch tensor, without importing torch
        value = value.detach().cpu().numpy()
    try:
        return np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"RoboMME observation {where} is not an array ({type(value).__name__}): {exc}") from None


def _as_list(value, key: str) -> list:
    if isinstance(value, (list, tuple)):
        if not value:
            raise ValueError(f"RoboMME observation {key!r} is an empty list; expected one entry per frame")
        return list(value)
    return [value]  # a single frame given without its list


def _scalar_int(value) -> int | None:
    if value is None:
        return None
    arr = _array(value, "elapsed_steps").reshape(-1)
    if arr.size == 0 or not np.issubdtype(arr.dtype, np.number) or not np.all(np.isfinite(arr)):
        return None
    return int(arr[-1])


def _instruction(info: dict, goal_index: int) -> str:
    goal = info.get("task_goal")
    if goal is None:
        raise KeyError("RoboMME info lacks 'task_goal' (the instruction, a list of phrasings)")
    if isinstance(goal, (list, tuple)):
        if not goal:
            raise ValueError("RoboMME info['task_goal'] is an empty list")
        return str(goal[min(goal_index, len(goal) - 1)])
    return str(goal)


def _matrix(source: Mapping, keys: tuple[str, ...], shape: tuple[int, int], what: str):
    """The first of ``keys`` in ``source`` as a ``shape`` matrix (the last one of a list of them)."""
    for key in keys:
        if key in source and source[key] is not None:
            arr = _array(source[key], key).astype(np.float64)
            if arr.ndim == 3:  # one matrix per frame: the current one
                arr = arr[-1]
            if arr.size != shape[0] * shape[1] or not np.all(np.isfinite(arr)):
                raise ValueError(
                    f"RoboMME {key} ({what}) must be {shape[0]}x{shape[1]} finite numbers; got shape {arr.shape}"
                )
            return arr.reshape(shape).astype(np.float32)
    return None


def normalize_choices(choices) -> tuple[dict, ...]:
    """RoboMME's ``available_multi_choices`` as ``({"label", "action", "need_parameter"}, ...)``,
    labels lower-case; anything else named in the error."""
    if choices is None:
        return ()
    if not isinstance(choices, (list, tuple)):
        raise ValueError(
            "RoboMME info['available_multi_choices'] must be a list of "
            f"{{'label', 'action', 'need_parameter'}} dicts; got {type(choices).__name__}"
        )
    out = []
    for i, c in enumerate(choices):
        if not isinstance(c, Mapping) or "label" not in c or "action" not in c:
            raise ValueError(
                f"RoboMME info['available_multi_choices'][{i}] must be a dict with 'label' and "
                f"'action' (and 'need_parameter'); got {c!r}"
            )
        out.append(
            {
                "label": str(c["label"]).strip().lower(),
                "action": str(c["action"]),
                "need_parameter": bool(c.get("need_parameter", False)),
            }
        )
    return tuple(out)


_WORD = re.compile(r"[a-z]+")
_POINT_FREE = re.compile(r"<[^>]*>")
_STOP = frozenset("the a an to of at on onto into in it its and with by for from up down this that".split())


def _content_words(text: str) -> set[str]:
    return {w for w in _WORD.findall(_POINT_FREE.sub(" ", text.lower())) if w not in _STOP}


_AT_STEP = re.compile(r"\bat step (\d+)\b")


def choice_verb(action: str) -> str | None:
    """The subgoal verb a RoboMME choice's action text expresses (None when it names none)."""
    try:
        return infer_verb(action)
    except ValueError:
        return None


class RoboMMEAdapter:
    """Convert RoboMME observations and infos to the SimpleARM format, and subgoals to RoboMME commands.

    Args:
        goal_index: which phrasing of ``info["task_goal"]`` is the instruction.
        intrinsic: the front camera's 3x3 intrinsic matrix, if neither the observation nor the info
            carries ``front_camera_intrinsic``.
        wrist_intrinsic: the same for the wrist camera (``info["wrist_camera_intrinsic"]``); without
            either, the front one stands in (the memory reads only the front view).
        press_lead_steps: for a timed press (``"... at step T"``), how many control steps before T
            the press command must start.
        press_tolerance_steps: how many steps early a timed press may still start (a cube crossing
            a target at RoboMME's fastest, 1 cm a step, is on it for about that long).  Earlier,
            :meth:`to_command` answers the "remain static" choice when one is offered: a press that
            lands early misses the moment for certain, while a wait may end in time (how long one
            lasts is the environment's to say; RoboMME's end at its own checkpoints).

    Example:
        >>> import numpy as np
        >>> from simplearm_gym.wrappers.robomme import RoboMMEAdapter
        >>> K = np.array([[128.0, 0, 128], [0, 128.0, 128], [0, 0, 1]])
        >>> E = np.hstack([np.eye(3), np.zeros((3, 1))])
        >>> frame = dict(front_rgb_list=[np.zeros((256, 256, 3), np.uint8)],
        ...              front_depth_list=[np.full((256, 256, 1), 1500, np.int16)],
        ...              eef_state_list=[np.zeros(6)], gripper_state_list=[np.array([0.04, 0.04])],
        ...              front_camera_extrinsic_list=[E])
        >>> info = {"task_goal": ["press the button"], "front_camera_intrinsic": K,
        ...         "available_multi_choices": [{"label": "a", "action": "press the button", "need_parameter": False}]}
        >>> adapter = RoboMMEAdapter()
        >>> obs, _ = adapter.convert(frame, info, reset=True)
        >>> float(obs["front_depth"][0, 0, 0]), obs["instruction"]
        (1.5, 'press the button')
        >>> adapter.to_command("press the button at <40, 121>")
        {'choice': 'A'}
    """

    def __init__(
        self,
        goal_index: int = 0,
        intrinsic=None,
        wrist_intrinsic=None,
        press_lead_steps: int = 30,
        press_tolerance_steps: int = 3,
    ):
        self.goal_index = goal_index
        self.intrinsic = None if intrinsic is None else np.asarray(intrinsic, dtype=np.float32).reshape(3, 3)
        self.wrist_intrinsic = (
            None if wrist_intrinsic is None else np.asarray(wrist_intrinsic, dtype=np.float32).reshape(3, 3)
        )
        self.press_lead_steps = int(press_lead_steps)
        self.press_tolerance_steps = int(press_tolerance_steps)
        self.instruction = ""
        self.elapsed = 0
        self.clock = "frames"  # or "simulator" once the environment reports its elapsed steps
        self.choices: tuple[dict, ...] = ()

    # ------------------------------------------------------------------ observations
    def _intrinsics(self, obs: dict, info: dict) -> tuple[np.ndarray, np.ndarray]:
        front = (
            _matrix(obs, INTRINSIC_KEYS, (3, 3), "front camera intrinsic")
            if any(k in obs for k in INTRINSIC_KEYS)
            else _matrix(info, INTRINSIC_KEYS, (3, 3), "front camera intrinsic")
        )
        if front is None:
            front = self.intrinsic
        if front is None:
            raise KeyError(
                f"RoboMME observation and info carry none of {list(INTRINSIC_KEYS)}; pass "
                "include_front_camera_intrinsic=True to RoboMME or RoboMMEAdapter(intrinsic=K)"
            )
        wrist = _matrix(info, WRIST_INTRINSIC_KEYS, (3, 3), "wrist camera intrinsic")
        if wrist is None:
            wrist = _matrix(obs, WRIST_INTRINSIC_KEYS, (3, 3), "wrist camera intrinsic")
        if wrist is None:
            wrist = self.wrist_intrinsic if self.wrist_intrinsic is not None else front
        return front, wrist

    def convert(self, obs: dict, info: dict, *, reset: bool) -> tuple[dict, dict]:
        if not isinstance(obs, Mapping):
            raise TypeError(f"RoboMME observation must be a dict of lists; got {type(obs).__name__}")
        info = info if isinstance(info, Mapping) else {}
        missing = [k for k in ROBOMME_REQUIRED if k not in obs]
        if missing:
            raise KeyError(
                f"RoboMME observation lacks {missing}; the adapter needs {list(ROBOMME_REQUIRED)} "
                f"(and uses {list(ROBOMME_OPTIONAL)} when present); RoboMME adds depth and "
                "extrinsics with include_front_depth=True and include_front_camera_extrinsic=True"
            )
        if reset:
            self.instruction = _instruction(info, self.goal_index)
            self.elapsed = 0
        K, K_wrist = self._intrinsics(obs, info)
        self.choices = normalize_choices(info.get("available_multi_choices"))
        lists = {k: _as_list(obs[k], k) for k in ROBOMME_REQUIRED + ROBOMME_OPTIONAL if k in obs and obs[k] is not None}
        n = len(lists["front_rgb_list"])
        bad = {k: len(v) for k, v in lists.items() if len(v) != n}
        if bad:
            raise ValueError(f"RoboMME lists differ in length: front_rgb_list has {n} frames, {bad}")
        stamps = self._stamps(n, info, reset)
        frames = []
        for i in range(n):
            frame = self._frame(lists, i)
            frame["elapsed_steps"] = stamps[i]
            # at reset, every frame before the current one is the conditioning video
            frame["demonstration"] = bool(reset and i < n - 1)
            frames.append(frame)
        current = dict(frames[-1])
        out = {
            k: current[k]
            for k in (
                "front_rgb",
                "front_depth",
                "wrist_rgb",
                "wrist_depth",
                "ee_pose",
                "joint_pos",
                "gripper",
                "wrist_extrinsic",
            )
        }
        out["front_intrinsic"] = K
        out["front_extrinsic"] = current["front_extrinsic"]
        out["wrist_intrinsic"] = K_wrist
        out["instruction"] = self.instruction
        out["subgoal"] = ""  # RoboMME proposes nothing: the proposal comes from the user's composer
        out["available_choices"] = self.choices
        for f in frames:
            f.pop("front_extrinsic", None)
        new_info = {
            "frames": frames,
            "status": info.get("status", "ongoing"),
            "elapsed_steps": self.elapsed,
            "clock": self.clock,
        }
        return out, new_info

    def _stamps(self, n: int, info: Mapping, reset: bool) -> list[int]:
        """Each frame's control step: the simulator's clock when the info reports it (the frames of a
        call spread evenly over the steps it took), else one step per frame."""
        reported = next((_scalar_int(info[k]) for k in CLOCK_KEYS if k in info), None)
        if reported is not None:
            self.clock = "simulator"
            if reset:  # the conditioning video is not on the episode's clock
                self.elapsed = reported
                return [0] * (n - 1) + [reported]
            start, span = self.elapsed, max(0, reported - self.elapsed)
            self.elapsed = max(self.elapsed, reported)
            return [start + int(round(span * (i + 1) / n)) for i in range(n)]
        self.clock = "frames"
        stamps = list(range(self.elapsed + 1, self.elapsed + n + 1))
        self.elapsed += n
        return stamps

    @staticmethod
    def _frame(lists: dict, i: int) -> dict:
        def get(key):
            return _array(lists[key][i], key, i) if key in lists else None

        rgb = get("front_rgb_list")
        if rgb.ndim != 3 or rgb.shape[-1] != 3:
            raise ValueError(f"RoboMME observation front_rgb_list[{i}] must be (H, W, 3); got shape {rgb.shape}")
        if rgb.dtype != np.uint8:
            if not np.issubdtype(rgb.dtype, np.number) or rgb.size and (np.nanmin(rgb) < 0 or np.nanmax(rgb) > 255):
                raise ValueError(f"RoboMME observation front_rgb_list[{i}] must be uint8 in [0, 255]; got {rgb.dtype}")
            rgb = rgb.astype(np.uint8)
        h, w = rgb.shape[:2]
        depth = _depth_metres(get("front_depth_list"), "front_depth_list", i, (h, w))
        eef = get("eef_state_list").astype(np.float64).reshape(-1)
        if eef.size < 6 or not np.all(np.isfinite(eef[:6])):
            raise ValueError(
                f"RoboMME observation eef_state_list[{i}] must be 6 finite numbers "
                f"[x, y, z, roll, pitch, yaw]; got {eef.size} values"
            )
        fingers = get("gripper_state_list").astype(np.float32).reshape(-1)
        if fingers.size < 1 or not np.all(np.isfinite(fingers)):
            raise ValueError(
                f"RoboMME observation gripper_state_list[{i}] must be finite finger openings; got {fingers!r}"
            )
        extrinsic = get("front_camera_extrinsic_list").astype(np.float64)
        if extrinsic.size not in (12, 16) or not np.all(np.isfinite(extrinsic)):
            raise ValueError(
                f"RoboMME observation front_camera_extrinsic_list[{i}] must be a finite 3x4 "
                f"(or 4x4) world->camera matrix; got shape {extrinsic.shape}"
            )
        extrinsic = extrinsic.reshape(-1, 4)[:3].astype(np.float32)
        wrist_rgb = get("wrist_rgb_list")
        wrist_depth = get("wrist_depth_list")
        wrist_ext = get("wrist_camera_extrinsic_list")
        joints = get("joint_state_list")
        return {
            "front_rgb": rgb,
            "front_depth": depth,
            "front_extrinsic": extrinsic,
            "wrist_rgb": wrist_rgb.astype(np.uint8) if wrist_rgb is not None else np.zeros_like(rgb),
            "wrist_depth": (
                _depth_metres(wrist_depth, "wrist_depth_list", i, None)
                if wrist_depth is not None
                else np.zeros(rgb.shape[:2] + (1,), np.float32)
            ),
            "wrist_extrinsic": (
                wrist_ext.astype(np.float32).reshape(-1, 4)[:3]
                if wrist_ext is not None
                else np.zeros((3, 4), np.float32)
            ),
            "ee_pose": np.concatenate([eef[:3], rpy_to_quat_wxyz(eef[3:6])]).astype(np.float32),
            "joint_pos": (joints.astype(np.float32).reshape(-1)[:7] if joints is not None else np.zeros(7, np.float32)),
            # RoboMME gives each finger's opening in [0, 0.04]; ours is the total width
            "gripper": np.array([float(fingers.sum()) if fingers.size > 1 else float(fingers[0])], np.float32),
        }

    # ------------------------------------------------------------------ commands
    def read_command(self, command) -> Subgoal | None:
        """The subgoal a RoboMME command ``{"choice": label, "point": [y, x]}`` executes, read from the
        choices offered with the last observation.  None for a command that is not a choice dict, and
        when no choices were offered (RoboMME not in its ``multi_choice`` action space): then the
        wrapper takes the command for the subgoal it last emitted."""
        if not isinstance(command, Mapping) or "choice" not in command or not self.choices:
            return None
        label = str(command["choice"]).strip().lower()
        choice = next((c for c in self.choices if c["label"] == label), None)
        if choice is None:
            offered = ", ".join(f"{c['label'].upper()}={c['action']!r}" for c in self.choices) or "none"
            raise ValueError(
                f"RoboMME command choice {command['choice']!r} is not among the offered choices ({offered})"
            )
        verb = choice_verb(choice["action"]) or "none"
        point = command.get("point")
        if point is not None and np.size(point) == 0:  # RoboMME's "no point"
            point = None
        if point is not None:
            arr = np.asarray(point, dtype=np.float64).reshape(-1)
            if arr.size < 2 or not np.all(np.isfinite(arr[:2])):
                raise ValueError(f"RoboMME command point must be [y, x]; got {point!r}")
            return Subgoal(verb, f"{choice['action']} at {SLOT}", ((int(round(arr[0])), int(round(arr[1]))),))
        return Subgoal(verb, choice["action"], ())

    def to_command(self, subgoal) -> dict:
        """The RoboMME command that carries out ``subgoal`` (a :class:`Subgoal` or its text): the offered
        choice of the same verb whose action text shares most words with it, with the subgoal's point
        when the choice takes one.  A timed press that would start more than ``press_tolerance_steps``
        before its time less ``press_lead_steps`` becomes the "remain static" choice, where one is
        offered."""
        sg = subgoal if isinstance(subgoal, Subgoal) else parse_subgoal(str(subgoal))
        if not self.choices:
            raise ValueError(
                "no RoboMME choices are known: the environment must be built with "
                "action_space='multi_choice' (info['available_multi_choices'])"
            )
        verb = sg.verb
        timed = _AT_STEP.search(sg.text())
        if verb == "press" and timed:
            early = int(timed.group(1)) - self.elapsed - self.press_lead_steps  # steps a press now comes early
            if early > self.press_tolerance_steps and any(choice_verb(c["action"]) == "wait" for c in self.choices):
                verb = "wait"
        candidates = [c for c in self.choices if choice_verb(c["action"]) == verb]
        if not candidates:
            offered = "; ".join(f"{c['label'].upper()}: {c['action']}" for c in self.choices)
            raise ValueError(
                f"subgoal {sg.text()!r} (verb {verb!r}) matches none of the offered RoboMME choices ({offered})"
            )
        words = _content_words(sg.phrase)
        best = max(
            candidates,
            key=lambda c: (len(words & _content_words(c["action"])), -len(_content_words(c["action"]) - words)),
        )
        command: dict[str, Any] = {"choice": best["label"].upper()}
        if best["need_parameter"]:
            if sg.point is None:
                raise ValueError(
                    f"RoboMME choice {best['action']!r} needs a point [y, x]; subgoal {sg.text()!r} has none"
                )
            command["point"] = [int(sg.point[0]), int(sg.point[1])]
        return command


def _depth_metres(depth: np.ndarray, key: str, i: int, hw) -> np.ndarray:
    d = depth
    if d.ndim == 3 and d.shape[-1] == 1:
        d = d[..., 0]
    if d.ndim != 2 or (hw is not None and d.shape != tuple(hw)):
        want = f"({hw[0]}, {hw[1]}) or ({hw[0]}, {hw[1]}, 1), like front_rgb_list" if hw else "(H, W) or (H, W, 1)"
        raise ValueError(f"RoboMME observation {key}[{i}] must be {want}; got shape {depth.shape}")
    if d.dtype.kind in "iu":  # RoboMME: int16 millimetres
        d = d.astype(np.float32) / 1000.0
    elif d.dtype.kind == "f":
        d = d.astype(np.float32)
        if not np.all(np.isfinite(d)):
            raise ValueError(
                f"RoboMME observation {key}[{i}] has non-finite depth values "
                f"({int(np.sum(~np.isfinite(d)))} pixels); expected millimetres or metres"
            )
    else:
        raise ValueError(
            f"RoboMME observation {key}[{i}] must be integer millimetres or float metres; got dtype {d.dtype}"
        )
    return d[..., None]


class ForeignEnv(gym.Env):
    """A gymnasium 1.x face for an environment that is not a ``gymnasium.Env`` of this install
    (RoboMME's gymnasium 0.29 environments, a real robot's driver): only ``reset``, ``step`` and
    ``close`` are called, with the signatures both versions share."""

    def __init__(self, inner):
        for method in ("reset", "step"):
            if not callable(getattr(inner, method, None)):
                raise TypeError(f"cannot wrap {type(inner).__name__}: it has no {method}() method")
        self.inner = inner
        for name in ("observation_space", "action_space"):
            space = getattr(inner, name, None)
            if isinstance(space, gym.spaces.Space):
                setattr(self, name, space)
        self.metadata = dict(getattr(inner, "metadata", None) or {})

    def reset(self, *, seed=None, options=None):
        return self.inner.reset(seed=seed, options=options)

    def step(self, action):
        return self.inner.step(action)

    def close(self):
        close = getattr(self.inner, "close", None)
        if callable(close):
            close()


ADAPTERS = {"robomme": RoboMMEAdapter}


def make_adapter(adapter):
    """``None``, ``"robomme"``, or an object with ``convert(obs, info, reset=...)``."""
    if adapter is None or hasattr(adapter, "convert"):
        return adapter
    if isinstance(adapter, str) and adapter in ADAPTERS:
        return ADAPTERS[adapter]()
    raise ValueError(
        f"adapter={adapter!r} not known; accepted: None, {', '.join(map(repr, ADAPTERS))}, "
        "or an object with a convert(obs, info, reset=...) method"
    )
