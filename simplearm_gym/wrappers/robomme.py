"""Adapter from the real RoboMME benchmark's observation format to SimpleARM's.

RoboMME returns every observation value as a list (the frames since the last step, or the
conditioning video at reset, with the current frame last), depth as int16 millimetres, the
end-effector as ``[x, y, z, roll, pitch, yaw]``, each finger's opening separately, and the
instruction as ``info["task_goal"]``, a list of phrasings.  RoboMME's own subgoal texts are the
oracle's: the adapter leaves them where RoboMME put them, for evaluation
(:func:`simplearm_gym.eval.robomme.robomme_oracle`), and never reads them; the proposal comes from
the user's composer.

Nothing here imports a simulator or relies on gymnasium 1.x behaviour of the environment, which on
RoboMME is a gymnasium 0.29 one.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np

#: Observation keys the adapter needs, and the ones it uses when present.
ROBOMME_REQUIRED = ("front_rgb_list", "front_depth_list", "eef_state_list", "gripper_state_list",
                    "front_camera_extrinsic_list")
ROBOMME_OPTIONAL = ("wrist_rgb_list", "wrist_depth_list", "joint_state_list", "wrist_camera_extrinsic_list")
INTRINSIC_KEYS = ("front_camera_intrinsic", "front_camera_intrinsic_list")


def rpy_to_quat_wxyz(rpy) -> np.ndarray:
    """Roll-pitch-yaw (extrinsic x, y, z; the usual robot convention) to a unit quaternion (w, x, y, z)."""
    r, p, y = (float(v) / 2.0 for v in np.asarray(rpy, dtype=np.float64)[:3])
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def _as_list(value, key: str) -> list:
    if isinstance(value, (list, tuple)):
        if not value:
            raise ValueError(f"RoboMME observation {key!r} is an empty list; expected one entry per frame")
        return list(value)
    arr = np.asarray(value)
    return [arr]  # a single frame given without its list


def _depth_metres(depth) -> np.ndarray:
    d = np.asarray(depth)
    if d.dtype.kind in "iu":  # RoboMME: int16 millimetres
        d = d.astype(np.float32) / 1000.0
    d = d.astype(np.float32)
    return d[..., None] if d.ndim == 2 else d


def _instruction(info: dict, goal_index: int) -> str:
    goal = info.get("task_goal")
    if goal is None:
        raise KeyError("RoboMME info lacks 'task_goal' (the instruction, a list of phrasings)")
    if isinstance(goal, (list, tuple)):
        if not goal:
            raise ValueError("RoboMME info['task_goal'] is an empty list")
        return str(goal[min(goal_index, len(goal) - 1)])
    return str(goal)


class RoboMMEAdapter:
    """Convert RoboMME observations and infos to the SimpleARM format, one call per reset or step.

    Args:
        goal_index: which phrasing of ``info["task_goal"]`` is the instruction.
        intrinsic: the front camera's 3x3 intrinsic matrix, if neither the observation nor the info
            carries ``front_camera_intrinsic``.

    Example:
        >>> import numpy as np
        >>> from simplearm_gym.wrappers.robomme import RoboMMEAdapter
        >>> K = np.array([[128.0, 0, 128], [0, 128.0, 128], [0, 0, 1]])
        >>> E = np.hstack([np.eye(3), np.zeros((3, 1))])
        >>> frame = dict(front_rgb_list=[np.zeros((256, 256, 3), np.uint8)],
        ...              front_depth_list=[np.full((256, 256, 1), 1500, np.int16)],
        ...              eef_state_list=[np.zeros(6)], gripper_state_list=[np.array([0.04, 0.04])],
        ...              front_camera_extrinsic_list=[E])
        >>> obs, info = RoboMMEAdapter(intrinsic=K).convert(frame, {"task_goal": ["press the button"]}, reset=True)
        >>> float(obs["front_depth"][0, 0, 0]), obs["instruction"]
        (1.5, 'press the button')
    """

    def __init__(self, goal_index: int = 0, intrinsic=None):
        self.goal_index = goal_index
        self.intrinsic = None if intrinsic is None else np.asarray(intrinsic, dtype=np.float32)
        self.instruction = ""
        self.elapsed = 0

    def _intrinsic(self, obs: dict, info: dict) -> np.ndarray:
        for source in (obs, info):
            for key in INTRINSIC_KEYS:
                if key in source:
                    value = source[key]
                    value = value[-1] if isinstance(value, (list, tuple)) else value
                    return np.asarray(value, dtype=np.float32).reshape(3, 3)
        if self.intrinsic is not None:
            return self.intrinsic
        raise KeyError(f"RoboMME observation and info carry none of {list(INTRINSIC_KEYS)}; "
                       "pass the front camera's intrinsic matrix as RoboMMEAdapter(intrinsic=K)")

    def convert(self, obs: dict, info: dict, *, reset: bool) -> tuple[dict, dict]:
        missing = [k for k in ROBOMME_REQUIRED if k not in obs]
        if missing:
            raise KeyError(f"RoboMME observation lacks {missing}; the adapter needs {list(ROBOMME_REQUIRED)} "
                           f"(and uses {list(ROBOMME_OPTIONAL)} when present)")
        if reset:
            self.instruction = _instruction(info, self.goal_index)
            self.elapsed = 0
        K = self._intrinsic(obs, info)
        lists = {k: _as_list(obs[k], k) for k in ROBOMME_REQUIRED + ROBOMME_OPTIONAL if k in obs}
        n = len(lists["front_rgb_list"])
        bad = {k: len(v) for k, v in lists.items() if len(v) != n}
        if bad:
            raise ValueError(f"RoboMME lists differ in length: front_rgb_list has {n} frames, {bad}")
        frames = []
        for i in range(n):
            frame = self._frame(lists, i)
            self.elapsed += 1
            frame["elapsed_steps"] = self.elapsed
            # at reset, every frame before the current one is the conditioning video
            frame["demonstration"] = bool(reset and i < n - 1)
            frames.append(frame)
        current = dict(frames[-1])
        out = {k: current[k] for k in ("front_rgb", "front_depth", "wrist_rgb", "wrist_depth", "ee_pose",
                                       "joint_pos", "gripper", "wrist_extrinsic")}
        out["front_intrinsic"] = K
        out["front_extrinsic"] = np.asarray(lists["front_camera_extrinsic_list"][-1], dtype=np.float32).reshape(3, 4)
        out["wrist_intrinsic"] = K  # RoboMME states the wrist intrinsic only in its dataset set-up
        out["instruction"] = self.instruction
        out["subgoal"] = ""  # RoboMME proposes nothing: the proposal comes from the user's composer
        new_info = {"frames": frames, "status": info.get("status", "ongoing")}
        return out, new_info

    @staticmethod
    def _frame(lists: dict, i: int) -> dict:
        def get(key, default=None):
            return lists[key][i] if key in lists else default

        rgb = np.asarray(get("front_rgb_list"), dtype=np.uint8)
        eef = np.asarray(get("eef_state_list"), dtype=np.float64).reshape(-1)
        if eef.size < 6:
            raise ValueError(f"RoboMME eef_state has {eef.size} values; expected [x, y, z, roll, pitch, yaw]")
        fingers = np.asarray(get("gripper_state_list"), dtype=np.float32).reshape(-1)
        wrist_rgb = get("wrist_rgb_list")
        wrist_depth = get("wrist_depth_list")
        wrist_ext = get("wrist_camera_extrinsic_list")
        return {
            "front_rgb": rgb,
            "front_depth": _depth_metres(get("front_depth_list")),
            "wrist_rgb": np.asarray(wrist_rgb, dtype=np.uint8) if wrist_rgb is not None else np.zeros_like(rgb),
            "wrist_depth": (_depth_metres(wrist_depth) if wrist_depth is not None
                            else np.zeros(rgb.shape[:2] + (1,), np.float32)),
            "wrist_extrinsic": (np.asarray(wrist_ext, dtype=np.float32).reshape(3, 4) if wrist_ext is not None
                                else np.zeros((3, 4), np.float32)),
            "ee_pose": np.concatenate([eef[:3], rpy_to_quat_wxyz(eef[3:6])]).astype(np.float32),
            "joint_pos": np.asarray(get("joint_state_list", np.zeros(7)), dtype=np.float32).reshape(-1)[:7],
            # RoboMME gives each finger's opening in [0, 0.04]; ours is the total width
            "gripper": np.array([float(fingers.sum()) if fingers.size > 1 else float(fingers[0])], np.float32),
        }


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
    raise ValueError(f"adapter={adapter!r} not known; accepted: None, {', '.join(map(repr, ADAPTERS))}, "
                     "or an object with a convert(obs, info, reset=...) method")
