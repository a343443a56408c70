"""The agents the protocol compares, by their command-line names.

=================  ===================================================================================
``nomem``          the memoryless current-view composer alone
``recent<K>``      that composer with history-dependent fields resolved from the last K frames
                   (``recent4``, ``recent16``, ``recent32``; any K >= 1), no state kept
``keyframes``      the same from a budget of 16 keyframes chosen by visual change (``keyframes<B>``
                   for another budget)
``memory``         that composer under MemoryWrapper (the SimpleARM method)
``memory-no-<m>``  MemoryWrapper with mechanism ``m`` disabled (an ablation; ``m`` in MECHANISMS)
``memory-always``  MemoryWrapper reading memory for every proposal (unstructured access)
``oracle``         the privileged oracle composer (the ceiling)
=================  ===================================================================================
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..memory.agent import MECHANISMS

MAIN_AGENTS = ("nomem", "recent4", "recent16", "recent32", "keyframes", "memory", "oracle")
ABLATIONS = tuple(f"memory-no-{m}" for m in MECHANISMS) + ("memory-always",)
DEFAULT_KEYFRAMES = 16


@dataclass(frozen=True)
class AgentSpec:
    name: str
    composer: str  # the environment's built-in composer: "current_view" or "oracle"
    history: str  # "none" | "memory" | "recent" | "keyframes"
    size: int = 0  # window or keyframe budget
    disable: tuple = ()
    access: str = "structured"

    @property
    def uses_memory(self) -> bool:
        """Whether a memory or history baseline wraps the composer.  Those read the frames between
        decisions; the others get only their decision frames rendered, which changes no outcome of
        a composer that reads nothing else."""
        return self.history != "none"


def parse_agent(name: str) -> AgentSpec:
    """The :class:`AgentSpec` of a command-line agent name; ``ValueError`` naming the accepted ones."""
    if name == "nomem":
        return AgentSpec(name, "current_view", "none")
    if name == "oracle":
        return AgentSpec(name, "oracle", "none")
    if name == "memory":
        return AgentSpec(name, "current_view", "memory")
    if name == "memory-always":
        return AgentSpec(name, "current_view", "memory", access="always")
    if name.startswith("memory-no-") and name[len("memory-no-") :] in MECHANISMS:
        return AgentSpec(name, "current_view", "memory", disable=(name[len("memory-no-") :],))
    m = re.fullmatch(r"recent([1-9][0-9]*)", name)
    if m:
        return AgentSpec(name, "current_view", "recent", int(m.group(1)))
    m = re.fullmatch(r"keyframes([1-9][0-9]*)?", name)
    if m and (m.group(1) is None or int(m.group(1)) >= 2):
        return AgentSpec(name, "current_view", "keyframes", int(m.group(1) or DEFAULT_KEYFRAMES))
    raise ValueError(
        f"agent {name!r} not known; accepted: {', '.join(MAIN_AGENTS)}, recent<K> (K >= 1), "
        f"keyframes<B> (B >= 2), {', '.join(ABLATIONS)}"
    )


def make_agent_env(
    task: str,
    agent: str | AgentSpec,
    *,
    executor: str = "fast",
    split: str = "test",
    seed: int | None = None,
    noise: str = "clean",
    record_frames: bool = False,
):
    """The environment that runs ``agent`` on ``task``: the task's env with the agent's composer
    (seeded with the policy seed ``seed``), wrapped as the agent needs.  Agents that read no history
    get only their decision frames rendered unless ``record_frames`` (for videos)."""
    spec = agent if isinstance(agent, AgentSpec) else parse_agent(agent)
    base = make_base_env(task, spec, executor=executor, split=split, record_frames=record_frames)
    base.unwrapped.composer_seed = seed
    return wrap_agent(base, spec, noise=noise)


def base_env_key(task: str, spec: AgentSpec, *, executor: str, split: str, record_frames: bool = False) -> tuple:
    """Agents whose keys are equal can share one task environment (only the wrappers differ)."""
    return (
        task,
        spec.composer,
        spec.uses_memory or record_frames,
        not (spec.uses_memory and not record_frames),
        executor,
        split,
    )


def make_base_env(
    task: str, spec: AgentSpec, *, executor: str = "fast", split: str = "test", record_frames: bool = False
):
    """The task's environment with the agent's built-in composer and the frames it needs."""
    from .protocol import expand_tasks

    if expand_tasks([task]) != [task]:
        raise ValueError(f"task {task!r}: give one task, not a suite")
    import gymnasium as gym

    import simplearm_gym  # noqa: F401

    _, _, frames, both_views, _, _ = base_env_key(
        task, spec, executor=executor, split=split, record_frames=record_frames
    )
    return gym.make(
        f"SimpleARM/{task}-v0",
        composer=spec.composer,
        executor=executor,
        split=split,
        frame_interval=None if frames else 0,
        # the memory and the baselines read only the front view between decisions
        frame_views="front+wrist" if both_views else "front",
    )


def wrap_agent(env, spec: AgentSpec, *, noise: str = "clean"):
    """``env`` with the image noise and the memory or history baseline that ``spec`` names (fresh
    wrappers: they hold the agent's state, the environment under them none)."""
    if noise != "clean":
        from ..wrappers.noise import ImageNoise, parse_noise

        env = ImageNoise(env, **parse_noise(noise))
    if spec.history == "memory":
        from ..wrappers.memory import MemoryWrapper

        env = MemoryWrapper(env, disable=spec.disable, access=spec.access)
    elif spec.history == "recent":
        from ..wrappers.baselines import RecentFramesWrapper

        env = RecentFramesWrapper(env, window=spec.size)
    elif spec.history == "keyframes":
        from ..wrappers.baselines import KeyframeWrapper

        env = KeyframeWrapper(env, budget=spec.size)
    return env
