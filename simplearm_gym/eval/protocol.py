"""The evaluation protocol: which episodes run, and the results file that records them.

A protocol is tasks x agents x policy seeds x episodes of one split, run with one executor.  Every
finished episode is one JSON line in the results file, written and flushed as soon as it ends, so
that a run stopped at any point resumes with only the missing episodes: :func:`pending` drops the
jobs whose key (task, agent, seed, split, executor, episode) is already in the file.
"""

from __future__ import annotations

import json
import os
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

from .agents import parse_agent
from ..envs.registration import expand_tasks, suite_of  # noqa: F401 - the protocol's task names

DEFAULT_SEEDS = (7, 11, 23)  # the paper's policy seeds


@dataclass(frozen=True)
class Job:
    task: str
    agent: str
    seed: int
    episode: int
    split: str = "test"
    executor: str = "fast"
    noise: str = "clean"

    @property
    def key(self) -> tuple:
        return (self.task, self.agent, self.seed, self.split, self.executor, self.episode, self.noise)


def row_key(row: dict) -> tuple:
    return (
        row["task"],
        row["agent"],
        row["seed"],
        row["split"],
        row["executor"],
        row["episode"],
        row.get("noise", "clean"),
    )


@dataclass(frozen=True)
class Protocol:
    tasks: tuple
    agents: tuple
    seeds: tuple = DEFAULT_SEEDS
    episodes: int = 50
    split: str = "test"
    executor: str = "fast"
    first_episode: int = 0
    noise: tuple = ("clean",)

    def __post_init__(self):
        from ..envs.splits import SPLIT_SIZES

        object.__setattr__(self, "tasks", tuple(expand_tasks(self.tasks)))
        for a in self.agents:
            parse_agent(a)  # a clear error for an unknown name, before anything runs
        if self.split not in SPLIT_SIZES:
            raise ValueError(f"split {self.split!r} not known; accepted: {', '.join(SPLIT_SIZES)}")
        size = SPLIT_SIZES[self.split]
        if self.episodes < 1 or self.first_episode < 0 or self.first_episode + self.episodes > size:
            raise ValueError(
                f"episodes {self.first_episode}..{self.first_episode + self.episodes - 1} do not fit "
                f"the {self.split} split's {size} episodes (0..{size - 1})"
            )
        if not self.seeds:
            raise ValueError("seeds: give at least one policy seed")
        if any(n != "clean" for n in self.noise):
            from ..wrappers.noise import parse_noise

            for n in self.noise:
                if n != "clean":
                    parse_noise(n)

    def jobs(self) -> list[Job]:
        """Task-major, so that workers keep one task's environments; episodes before seeds and agents,
        so that a run stopped early covers every agent on the same episodes."""
        eps = range(self.first_episode, self.first_episode + self.episodes)
        return [
            Job(t, a, s, k, self.split, self.executor, n)
            for t in self.tasks
            for k in eps
            for s in self.seeds
            for n in self.noise
            for a in self.agents
        ]

    def to_dict(self) -> dict:
        return asdict(self)


class ResultsFile:
    """A JSON-lines file of episode results that is only ever appended to."""

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)

    def rows(self) -> list[dict]:
        """The results recorded so far; a line cut short by a crash mid-write is skipped with a warning."""
        if not self.path.exists():
            return []
        rows = []
        with self.path.open() as f:
            for n, line in enumerate(f, 1):
                if not line.strip():
                    continue
                try:
                    rows.append(json.loads(line))
                except json.JSONDecodeError:
                    warnings.warn(f"{self.path}:{n}: an unreadable line (cut short?) is ignored; its episode reruns")
        return rows

    def done_keys(self) -> set:
        return {row_key(r) for r in self.rows()}

    def open(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        f = self.path.open("a+")
        f.seek(0, os.SEEK_END)
        if f.tell():  # a line cut short must not swallow the next result
            f.seek(f.tell() - 1)
            if f.read(1) != "\n":
                f.write("\n")
        return _Appender(f)


class _Appender:
    def __init__(self, f):
        self.f = f

    def append(self, row: dict) -> None:
        self.f.write(json.dumps(row) + "\n")
        self.f.flush()
        os.fsync(self.f.fileno())

    def close(self):
        self.f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def pending(jobs: list[Job], results: ResultsFile) -> list[Job]:
    done = results.done_keys()
    return [j for j in jobs if j.key not in done]
