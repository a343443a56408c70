"""The Gymnasium environment users make with ``gym.make("SimpleARM/<Task>-v0")``.

It owns one ManiSkill task (:class:`~simplearm_gym.envs.base.SimpleARMTask`), an executor and a
composer, and speaks the observation and info format the memory reads: numpy arrays of fixed shape, the
instruction and proposed subgoal as text plus structured fields, every frame seen since the last
step in ``info["frames"]``, ``info["status"]`` (and ``info["is_success"]``, as Stable-Baselines3's
callbacks read it), and the oracle's values only in ``info["oracle"]``.  The reward is sparse: 1.0 on
the step that ends the episode in success, 0.0 otherwise.
"""

from __future__ import annotations

import string
import zlib
from typing import Any, Callable

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..control.composers import make_composer
from ..control.executors import EXECUTORS, make_executor
from ..subgoal import VERBS, Subgoal, coerce_subgoal
from .base import FRONT_RESOLUTION, SimpleARMTask
from .splits import DIFFICULTIES, SPLIT_SIZES, difficulty_for_seed, episodes

TEXT_CHARSET = frozenset(string.printable)
TEXT_MAX = 512
STATUSES = ("ongoing", "success", "fail", "timeout", "error")
LOW_LEVEL_MODES = ("pd_joint_pos", "pd_joint_delta_pos", "pd_ee_delta_pos", "pd_ee_delta_pose")
DEFAULT_FRAME_INTERVAL = {"fast": 4, "motion_planning": 2}
FRAME_VIEWS = ("front+wrist", "front")
FRAME_KEYS = (
    "front_rgb",
    "front_depth",
    "wrist_rgb",
    "wrist_depth",
    "wrist_extrinsic",
    "ee_pose",
    "joint_pos",
    "gripper",
)


class SimpleARMEnv(gym.Env):
    """A SimpleARM memory task.

    Args:
        task_cls: the ManiSkill task class (the registered ids pass it for you).
        composer: ``"current_view"`` (memoryless, default), ``"oracle"``, ``None`` (no proposal), or a
            callable ``obs -> Subgoal | str``.
        executor: ``"fast"`` (kinematic, keyframes) or ``"motion_planning"`` (mplib, physics).
        control: ``"subgoal"`` (an action is a grounded subgoal) or a ManiSkill control mode such as
            ``"pd_joint_pos"`` (an action is one low-level control step).
        difficulty: ``"easy" | "medium" | "hard"``, or None to take the episode's own.
        split: ``"train" | "val" | "test"``: the episodes ``reset(options={"episode": k})`` picks from.
        frame_interval: clock steps between recorded frames (default 4 fast, 2 motion planning); 0
            records only the frames decisions are made on (an agent that reads no history runs far
            faster, since rendering is most of an episode's cost; the simulation is the same).
        max_decisions / max_steps: the budget in subgoals and in control steps.
        composer_seed: the memoryless composer's seed (default: the episode seed).
        frame_views: ``"front+wrist"`` (default) or ``"front"``: the recorded frames between
            decisions carry the front camera's images only (rendering them costs about half; the
            memory reads only the front view).  Observations always have both views.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        task_cls: type[SimpleARMTask],
        *,
        composer: str | Callable | None = "current_view",
        executor: str = "fast",
        control: str = "subgoal",
        difficulty: str | None = None,
        split: str = "train",
        frame_interval: int | None = None,
        max_decisions: int | None = None,
        max_steps: int | None = None,
        composer_seed: int | None = None,
        frame_views: str = "front+wrist",
        render_mode: str | None = "rgb_array",
    ):
        if executor not in EXECUTORS:
            raise ValueError(f"executor={executor!r} is not known; accepted: {', '.join(EXECUTORS)}")
        if control != "subgoal" and control not in LOW_LEVEL_MODES:
            raise ValueError(f"control={control!r} is not known; accepted: 'subgoal', {', '.join(LOW_LEVEL_MODES)}")
        if difficulty is not None and difficulty not in DIFFICULTIES:
            raise ValueError(f"difficulty={difficulty!r} is not known; accepted: None, {', '.join(DIFFICULTIES)}")
        if split not in SPLIT_SIZES:
            raise ValueError(f"split={split!r} is not known; accepted: {', '.join(SPLIT_SIZES)}")
        self.task_cls, self.control, self.split = task_cls, control, split
        self.executor_name, self.fixed_difficulty = executor, difficulty
        self.render_mode = render_mode
        if frame_interval is not None and (not isinstance(frame_interval, (int, np.integer)) or frame_interval < 0):
            raise ValueError(
                f"frame_interval={frame_interval!r} not accepted; accepted: None, 0 (decision frames "
                "only) or a positive int"
            )
        self.frame_interval = DEFAULT_FRAME_INTERVAL[executor] if frame_interval is None else int(frame_interval)
        if frame_views not in FRAME_VIEWS:
            raise ValueError(f"frame_views={frame_views!r} not known; accepted: {', '.join(FRAME_VIEWS)}")
        self.frame_views = frame_views
        self.max_decisions = int(max_decisions or task_cls.max_decisions)
        self.max_steps = int(max_steps or task_cls.max_steps)
        self.composer_seed = composer_seed
        self.task: SimpleARMTask = task_cls(
            obs_mode="rgb+depth+segmentation",
            reward_mode="none",
            control_mode="pd_joint_pos" if control == "subgoal" else control,
            render_mode="rgb_array",
            sim_backend="physx_cpu",
            num_envs=1,
            difficulty=difficulty or "easy",
        )
        self.composer = make_composer(composer)
        self._frames: list[dict] = []
        self._executor = make_executor(executor, self.task, self._after_tick)
        self._recording_demo = False
        self._record = True
        self._last_frame: dict | None = None
        self._status = "ongoing"
        self._decisions = 0
        self.episode_seed = None
        self._instruction = ""
        self._proposal = Subgoal("none", "do nothing")
        self._build_spaces()

    # ------------------------------------------------------------------ spaces
    def _build_spaces(self):
        H = W = FRONT_RESOLUTION
        img = spaces.Box(0, 255, (H, W, 3), np.uint8)
        depth = spaces.Box(0.0, np.inf, (H, W, 1), np.float32)
        text = spaces.Text(max_length=TEXT_MAX, min_length=0, charset=TEXT_CHARSET)
        self.observation_space = spaces.Dict(
            {
                "front_rgb": img,
                "front_depth": depth,
                "wrist_rgb": img,
                "wrist_depth": depth,
                "front_intrinsic": spaces.Box(-np.inf, np.inf, (3, 3), np.float32),
                "front_extrinsic": spaces.Box(-np.inf, np.inf, (3, 4), np.float32),
                "wrist_intrinsic": spaces.Box(-np.inf, np.inf, (3, 3), np.float32),
                "wrist_extrinsic": spaces.Box(-np.inf, np.inf, (3, 4), np.float32),
                "ee_pose": spaces.Box(-np.inf, np.inf, (7,), np.float32),
                "joint_pos": spaces.Box(-np.inf, np.inf, (7,), np.float32),
                "gripper": spaces.Box(0.0, 0.1, (1,), np.float32),
                "instruction": text,
                "subgoal": text,
                "subgoal_verb": spaces.Discrete(len(VERBS)),
                "subgoal_point": spaces.Box(0, max(H, W) - 1, (2,), np.int64),
                "subgoal_has_point": spaces.Discrete(2),
            }
        )
        if self.control == "subgoal":
            self.action_space = spaces.Dict(
                {"verb": spaces.Discrete(len(VERBS)), "point": spaces.Box(0, H - 1, (2,), np.int64)}
            )
        else:
            self.action_space = self.task.single_action_space

    # ------------------------------------------------------------------ frames
    def _after_tick(self):
        every = self.frame_interval
        if self._record and ((every and self.task.clock % every == 0) or self.task.done):
            self._capture(wrist=self.frame_views == "front+wrist")

    def _capture(self, wrist: bool = True) -> dict:
        frame = self.task.capture(wrist=wrist)
        frame["elapsed_steps"] = self.task.clock
        frame["demonstration"] = self._recording_demo
        self._last_frame = frame
        if self._record:
            self._frames.append(frame)
        return frame

    @staticmethod
    def _public_frame(frame: dict) -> dict:
        out = {k: frame[k] for k in FRAME_KEYS if k in frame}
        out["elapsed_steps"] = frame["elapsed_steps"]
        out["demonstration"] = frame["demonstration"]
        return out

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"instruction", "episode", "difficulty"}
        if unknown:
            raise ValueError(
                f"reset options {sorted(unknown)} not known; accepted: 'instruction', 'episode', 'difficulty'"
            )
        instruction = options.get("instruction")
        if "instruction" in options and (not isinstance(instruction, str) or not instruction.strip()):
            raise ValueError(f"options['instruction'] must be a non-empty string; got {instruction!r}")
        if instruction is not None and not set(instruction) <= TEXT_CHARSET:
            raise ValueError("options['instruction'] must be printable ASCII text")
        name = self.task_cls.task_name
        if "episode" in options:
            eps = episodes(name, self.split)
            k = options["episode"]
            if not isinstance(k, (int, np.integer)) or not 0 <= k < len(eps):
                raise ValueError(
                    f"options['episode'] must be an int in 0..{len(eps) - 1} for split {self.split!r}; got {k!r}"
                )
            ep_seed, difficulty = eps[k].seed, eps[k].difficulty
        else:
            ep_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31 - 1))
            difficulty = difficulty_for_seed(name, ep_seed)
        difficulty = options.get("difficulty", self.fixed_difficulty or difficulty)
        if difficulty not in DIFFICULTIES:
            raise ValueError(f"difficulty {difficulty!r} not known; accepted: {', '.join(DIFFICULTIES)}")
        self.episode_seed, self.difficulty = ep_seed, difficulty
        self.task.difficulty = difficulty
        self.task.reset(seed=ep_seed)
        self._executor.reset()
        if instruction is not None:
            self.task.instruction = instruction
        self._instruction = self.task.instruction
        self._status, self._decisions, self._frames = "ongoing", 0, []
        if self.composer is not None:
            self.composer.reset(seed=self.composer_seed if self.composer_seed is not None else ep_seed)
        self._play_demonstration()
        self._capture()  # the first frame the agent acts on
        self._settle()
        return self._observe(), self._info()

    def _play_demonstration(self):
        script = self.task.demonstration()
        if not script:
            return
        self._recording_demo = True
        self.task.judging = False  # the video's own actions are not the agent's
        for item, recorded in script:
            self._record = recorded
            if callable(item):  # an unrecorded set-up of the scene
                item(self._executor)
            else:
                self._executor.execute(item, self.task.capture())
        self._record = True
        self._recording_demo = False
        self.task.after_demonstration()
        self.task.stage, self.task.judging = 0, True

    def _settle(self):
        """Wait out blocking scene events so that decisions are made on a scene at rest."""
        while self.task.blocking_event_active() and not self.task.done and self.task.clock < self.max_steps:
            self._executor.idle(1)
        if not self._frames or self._frames[-1]["elapsed_steps"] != self.task.clock:
            self._capture()
        elif "wrist_rgb" not in self._frames[-1]:  # the frame decided on has both views
            self._frames.pop()
            self._capture()

    def step(self, action: Any):
        if self._status != "ongoing":
            raise RuntimeError(f"step() called on an episode that ended with status {self._status!r}; call reset()")
        self._frames = []
        error = ""
        if self.control == "subgoal":
            sg = coerce_subgoal(action, (FRONT_RESOLUTION, FRONT_RESOLUTION))
            self.executed = sg
            error = self._executor.execute(sg, self._last_frame)
            self._decisions += 1
            self._settle()
        else:
            arr = np.asarray(action, dtype=np.float32)
            if arr.shape != self.action_space.shape:
                raise ValueError(
                    f"action: shape {arr.shape} not accepted; expected {self.action_space.shape} "
                    f"for control={self.control!r}"
                )
            self.executed = None
            self.task.tick(arr, physics=True)
            self._decisions += 1
            self._capture()
        terminated = self.task.done
        if self.task.succeeded:
            self._status = "success"
        elif self.task.failed:
            self._status = "fail"
        limit = self._decisions >= self.max_decisions or self.task.clock >= self.max_steps
        truncated = bool(limit and not terminated)
        if truncated:
            self._status = "timeout"
        obs = self._observe()
        info = self._info()
        info["execution_error"] = error
        reward = float(terminated and self._status == "success")  # sparse: 1.0 on the step that succeeds
        return obs, reward, bool(terminated), truncated, info

    def _observe(self) -> dict:
        frame = self._last_frame
        obs = {
            k: frame[k]
            for k in (
                "front_rgb",
                "front_depth",
                "wrist_rgb",
                "wrist_depth",
                "front_intrinsic",
                "front_extrinsic",
                "wrist_intrinsic",
                "wrist_extrinsic",
                "ee_pose",
                "joint_pos",
                "gripper",
            )
        }
        obs["front_depth"] = np.clip(obs["front_depth"], 0, None)
        obs["wrist_depth"] = np.clip(obs["wrist_depth"], 0, None)
        obs["gripper"] = np.clip(obs["gripper"], 0.0, 0.1)
        obs["instruction"] = self._instruction[:TEXT_MAX]
        proposal = self._propose(obs, frame)
        self._proposal = proposal
        obs.update(subgoal_fields(proposal))
        return obs

    def _propose(self, obs: dict, frame: dict) -> Subgoal:
        if self.composer is None:
            return Subgoal("none", "do nothing")
        return self.composer.propose(obs, self, frame)

    def _info(self) -> dict:
        frame = self._last_frame
        return {
            "status": self._status,
            "is_success": self._status == "success",
            "frames": [self._public_frame(f) for f in self._frames],
            "elapsed_steps": self.task.clock,
            "decisions": self._decisions,
            "episode_seed": self.episode_seed,
            "difficulty": self.difficulty,
            "task": self.task_cls.task_name,
            "oracle": self.task.oracle_info(frame),
        }

    def render(self):
        return None if self._last_frame is None else self._last_frame["front_rgb"]

    def close(self):
        self.task.close()

    # ------------------------------------------------------------------ composer support
    def current_view(self, frame: dict | None = None):
        return self.task.current_view(frame or self._last_frame)

    @staticmethod
    def view_seed(composer_seed: int, frame: dict) -> tuple[int, int, int]:
        """Seed of the memoryless composer's draw: (composer seed, time stamp, current image).

        The time stamp only varies the draw (a memoryless policy that samples again in a scene that
        looks the same must not repeat itself forever); it never enters the candidates."""
        return (
            int(composer_seed) & 0xFFFFFFFF,
            int(frame["elapsed_steps"]),
            int(zlib.crc32(frame["front_rgb"].tobytes())),
        )


def subgoal_fields(sg: Subgoal) -> dict:
    text = sg.text()[:TEXT_MAX]
    point = np.array(sg.point if sg.point else (0, 0), dtype=np.int64)
    point = np.clip(point, 0, FRONT_RESOLUTION - 1)
    return {
        "subgoal": text,
        "subgoal_verb": sg.verb_id,
        "subgoal_point": point,
        "subgoal_has_point": int(sg.point is not None),
    }
