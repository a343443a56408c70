"""The RL agents compared at the subgoal level, and the environments each one learns on.

Every learned agent acts through :class:`~simplearm_gym.rl.wrappers.SubgoalChoiceWrapper` (pick one
of the subgoals offered now) and differs only in what it observes and how it remembers:

============== ============================================================================
``ppo``          PPO (``MultiInputPolicy``) on the current decision's observation alone
``ppo-stack4``   PPO on the last 4 decisions' observations (``FrameStackObservation``)
``ppo-stack16``  PPO on the last 16 decisions' observations
``recurrent``    sb3-contrib ``RecurrentPPO`` (``MultiInputLstmPolicy``, an LSTM over decisions)
``ppo-memory``   PPO on the observation under MemoryWrapper: option 0 is the memory's rewritten
                 subgoal, and ``obs["memory"]`` is the memory's state vector
============== ============================================================================

The references are executed directly, without learning: ``nomem`` always takes the memoryless
composer's proposal (option 0 of the plain offer), ``memory`` MemoryWrapper's subgoal (option 0
under the memory: what ``ppo-memory`` would reach by always choosing it), ``oracle`` the
privileged composer's.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from ..envs.splits import SPLIT_SIZES

LEARNED = ("ppo", "ppo-stack4", "ppo-stack16", "recurrent", "ppo-memory")
REFERENCES = ("nomem", "memory", "oracle")
RL_AGENTS = LEARNED + REFERENCES


@dataclass(frozen=True)
class RLAgent:
    name: str
    algorithm: str | None  # "PPO", "RecurrentPPO", or None for a reference executed directly
    stack: int = 0  # decisions stacked by FrameStackObservation (0: none)
    memory: bool = False  # under MemoryWrapper, with its state vector in the observation
    composer: str = "current_view"

    @property
    def learns(self) -> bool:
        return self.algorithm is not None

    @property
    def policy(self) -> str:
        return "MultiInputLstmPolicy" if self.algorithm == "RecurrentPPO" else "MultiInputPolicy"


def rl_agent(name: str) -> RLAgent:
    """The agent called ``name`` (one of :data:`RL_AGENTS`)."""
    table = {
        "ppo": RLAgent("ppo", "PPO"),
        "ppo-stack4": RLAgent("ppo-stack4", "PPO", stack=4),
        "ppo-stack16": RLAgent("ppo-stack16", "PPO", stack=16),
        "recurrent": RLAgent("recurrent", "RecurrentPPO"),
        "ppo-memory": RLAgent("ppo-memory", "PPO", memory=True),
        "nomem": RLAgent("nomem", None),
        "memory": RLAgent("memory", None, memory=True),
        "oracle": RLAgent("oracle", None, composer="oracle"),
    }
    if name not in table:
        raise ValueError(f"RL agent {name!r} not known; accepted: {', '.join(RL_AGENTS)}")
    return table[name]


class SplitEpisodes(gym.Wrapper):
    """Reset to a random episode of the environment's split (drawn with a generator seeded by the
    first ``reset(seed=...)``) unless ``options["episode"]`` names one: training sees only its
    split's scenes, never the test split's."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self._draw = np.random.default_rng()

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._draw = np.random.default_rng(seed)
        options = dict(options or {})
        if "episode" not in options:
            options["episode"] = int(self._draw.integers(SPLIT_SIZES[self.env.unwrapped.split]))
        return self.env.reset(options=options)


def make_rl_env(
    task: str,
    agent: RLAgent | str,
    *,
    split: str = "train",
    executor: str = "fast",
    max_options: int = 8,
    composer_seed: int | None = None,
    image_size: int | None = None,
) -> gym.Env:
    """The environment ``agent`` acts in on ``task``: SubgoalChoiceWrapper over the task (under
    MemoryWrapper for ``ppo-memory``), stacked for ``ppo-stackK``; episodes drawn from ``split``;
    ``image_size`` adds the current view as a small image (not with stacking)."""
    import simplearm_gym  # noqa: F401  (registers the tasks)
    from ..wrappers.memory import MemoryWrapper
    from .wrappers import SubgoalChoiceWrapper

    agent = rl_agent(agent) if isinstance(agent, str) else agent
    if image_size and agent.stack:
        raise ValueError(
            f"image_size={image_size} not accepted for {agent.name}: stacked images are not offered; "
            "accepted with an image: ppo, recurrent, ppo-memory and the references"
        )
    if agent.memory:  # the memory needs the frames between decisions; the others act on decision frames
        env = MemoryWrapper(
            gym.make(
                f"SimpleARM/{task}-v0",
                executor=executor,
                split=split,
                frame_views="front",
                composer=agent.composer,
                composer_seed=composer_seed,
            ),
            memory_vector=True,
        )
    else:
        env = gym.make(
            f"SimpleARM/{task}-v0",
            executor=executor,
            split=split,
            frame_interval=0,
            composer=agent.composer,
            composer_seed=composer_seed,
        )
    env = SubgoalChoiceWrapper(SplitEpisodes(env), max_options=max_options, image_size=image_size)
    if agent.stack:
        env = gym.wrappers.FrameStackObservation(env, agent.stack, padding_type="zero")
    return env
