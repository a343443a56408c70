"""The RL view of a SimpleARM environment: discrete subgoal choices and a compact vector observation."""

from __future__ import annotations

import cv2
import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..subgoal import VERBS, parse_subgoal
from .choices import action_key, composer_options, option_order

KINDS = ("cube", "container", "button", "target", "peg", "box", "board", "obstacle")
COLORS = ("red", "green", "blue")
IMAGE_SIZE = 256.0
IMAGE_SIZES = range(36, 257)  # the optional image's side: SB3's CNN needs 36 pixels, the camera gives 256
OPTION_FEATURES = len(VERBS) + 4  # verb one-hot, y, x, has point, offered
OBJECT_FEATURES = len(KINDS) + len(COLORS) + 3  # kind one-hot, colour one-hot, y, x, seen


class SubgoalChoiceWrapper(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Turn a subgoal-level SimpleARM environment into one with a ``Discrete`` action space.

    At every decision the agent is offered up to ``max_options`` grounded subgoals: option 0 is the
    subgoal in the wrapped observation (the composer's proposal, or MemoryWrapper's rewrite of it),
    the others every subgoal the memoryless composer could have proposed from the current view, in
    a canonical order.  Choosing an index with no option offered executes option 0 (``obs["mask"]``
    says which are offered).  The observation is a dictionary of fixed-size vectors:

    - ``options``: per option, its verb (one-hot), pixel point (scaled to [0, 1]), whether it has
      one, and whether it is offered;
    - ``view``: the objects visible now (kind, colour, pixel), at most ``max_objects``;
    - ``proprio``: the end-effector pose and the gripper opening;
    - ``progress``: decisions and control steps used, as fractions of the budget;
    - ``memory``: MemoryWrapper's state vector, when it is wrapped with ``memory_vector=True``;
    - ``image``: with ``image_size=S``, the current front view scaled to ``S x S`` (``uint8``, channels
      last: SB3's ``MultiInputPolicy`` gives it its CNN, which needs ``S >= 36``).

    The reward is 1 when the episode ends in success and 0 otherwise; ``info["is_success"]`` says
    the same at the episode's end (what SB3's ``Monitor`` and success-rate logging read).  The info
    leaves out the rendered frames and the task's oracle record unless ``full_info=True``: they are
    large to send between processes, and a learner has no use for them.

    Example:
        >>> import gymnasium as gym
        >>> import simplearm_gym
        >>> from simplearm_gym.rl.wrappers import SubgoalChoiceWrapper
        >>> env = SubgoalChoiceWrapper(gym.make("SimpleARM/SwingXtimes-v0", frame_interval=0))
        >>> obs, info = env.reset(seed=0)
        >>> env.action_space.n, bool(obs["mask"][0])
        (8, True)
    """

    def __init__(
        self,
        env: gym.Env,
        *,
        max_options: int = 8,
        max_objects: int = 12,
        full_info: bool = False,
        image_size: int | None = None,
    ):
        gym.utils.RecordConstructorArgs.__init__(
            self, max_options=max_options, max_objects=max_objects, full_info=full_info, image_size=image_size
        )
        self.full_info = bool(full_info)
        super().__init__(env)
        if max_options < 2:
            raise ValueError(f"max_options={max_options!r} not accepted; accepted: an int >= 2")
        if image_size is not None and not (isinstance(image_size, (int, np.integer)) and image_size in IMAGE_SIZES):
            raise ValueError(
                f"image_size={image_size!r} not accepted; accepted: None (no image) or an int in "
                "36..256 (SB3's CNN needs at least 36 pixels a side)"
            )
        self.image_size = None if image_size is None else int(image_size)
        self.max_options, self.max_objects = int(max_options), int(max_objects)
        base = env.unwrapped
        if not hasattr(base, "task_cls") or base.control != "subgoal":
            raise ValueError("SubgoalChoiceWrapper needs a SimpleARM environment with control='subgoal'")
        inner = env.observation_space.spaces
        obs_spaces = {
            "options": spaces.Box(0.0, 1.0, (self.max_options, OPTION_FEATURES), np.float32),
            "mask": spaces.MultiBinary(self.max_options),
            "view": spaces.Box(0.0, 1.0, (self.max_objects, OBJECT_FEATURES), np.float32),
            "proprio": spaces.Box(-10.0, 10.0, (8,), np.float32),
            "progress": spaces.Box(0.0, 1.0, (2,), np.float32),
        }
        if "memory" in inner:
            obs_spaces["memory"] = inner["memory"]
        if self.image_size:
            obs_spaces["image"] = spaces.Box(0, 255, (self.image_size, self.image_size, 3), np.uint8)
        self.observation_space = spaces.Dict(obs_spaces)
        self.action_space = spaces.Discrete(self.max_options)
        self.options: list = []

    # ------------------------------------------------------------------ the offer
    def _offer(self, obs) -> list:
        base = self.env.unwrapped
        view = base.current_view()
        first = parse_subgoal(str(obs["subgoal"]))
        others = composer_options(lambda rng: base.task_cls.propose_from_view(obs["instruction"], view, rng))
        others = sorted((o for o in others if action_key(o) != action_key(first)), key=option_order)
        return [first] + others[: self.max_options - 1]

    def _vector(self, obs) -> dict:
        base = self.env.unwrapped
        opts = np.zeros((self.max_options, OPTION_FEATURES), np.float32)
        for i, sg in enumerate(self.options):
            opts[i, VERBS.index(sg.verb)] = 1.0
            if sg.points:
                opts[i, len(VERBS) : len(VERBS) + 2] = np.clip(np.asarray(sg.points[0], np.float32) / IMAGE_SIZE, 0, 1)
                opts[i, len(VERBS) + 2] = 1.0
            opts[i, len(VERBS) + 3] = 1.0
        objs = np.zeros((self.max_objects, OBJECT_FEATURES), np.float32)
        for i, o in enumerate(base.current_view().objects[: self.max_objects]):
            if o.kind in KINDS:
                objs[i, KINDS.index(o.kind)] = 1.0
            if o.color in COLORS:
                objs[i, len(KINDS) + COLORS.index(o.color)] = 1.0
            objs[i, -3:-1] = np.clip(np.asarray(o.pixel, np.float32) / IMAGE_SIZE, 0, 1)
            objs[i, -1] = 1.0
        proprio = np.concatenate(
            [
                np.asarray(obs["ee_pose"], np.float32).reshape(-1)[:7],
                np.asarray(obs["gripper"], np.float32).reshape(-1)[:1],
            ]
        )
        progress = np.array(
            [min(1.0, base._decisions / base.max_decisions), min(1.0, base.task.clock / base.max_steps)], np.float32
        )
        out = {
            "options": opts,
            "mask": np.array([i < len(self.options) for i in range(self.max_options)], np.int8),
            "view": objs,
            "proprio": np.clip(proprio, -10, 10),
            "progress": progress,
        }
        if "memory" in self.observation_space.spaces:
            out["memory"] = np.asarray(obs["memory"], np.float32)
        if self.image_size:
            out["image"] = cv2.resize(
                np.asarray(obs["front_rgb"], np.uint8), (self.image_size, self.image_size), interpolation=cv2.INTER_AREA
            )
        return out

    def _lean(self, info: dict) -> dict:
        return info if self.full_info else {k: v for k, v in info.items() if k not in ("frames", "oracle")}

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.options = self._offer(obs)
        info = dict(self._lean(info), options=[o.text() for o in self.options])
        return self._vector(obs), info

    def step(self, action):
        if isinstance(action, np.ndarray):
            action = action.reshape(-1)[0] if action.size == 1 else action
        if not isinstance(action, (int, np.integer)) or not 0 <= int(action) < self.max_options:
            raise ValueError(f"action {action!r} not accepted; accepted: an int in 0..{self.max_options - 1}")
        chosen = self.options[int(action)] if int(action) < len(self.options) else self.options[0]
        obs, _, terminated, truncated, info = self.env.step(chosen)
        reward = float(terminated and info["status"] == "success")
        info = dict(self._lean(info), chosen=chosen.text())
        if terminated or truncated:
            info["is_success"] = info["status"] == "success"
        if not (terminated or truncated):
            self.options = self._offer(obs)
            info["options"] = [o.text() for o in self.options]
        return self._vector(obs), reward, terminated, truncated, info
