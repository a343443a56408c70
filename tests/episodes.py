"""What the memory saw on the first val episode of every task, as fixtures replayed with no simulator.

    .venv/bin/python -m tests.episodes          # rewrite tests/data/episodes/

Each task's episode (the memory agent: MemoryWrapper over the current-view composer, fast executor)
is saved with ``MemoryWrapper(record_episode=True)`` as ``tests/data/episodes/<Task>.npz``, and what
the memory answered at every decision goes to ``tests/data/episodes/answers.json``.
``tests/test_episodes.py`` replays the files through :func:`~simplearm_gym.memory.episode.replay_episode`
in the default tier and checks the answers, so the memory is tested on every family without a
simulator.
"""

from __future__ import annotations

import json
from pathlib import Path

FOLDER = Path(__file__).parent / "data" / "episodes"
ANSWERS = FOLDER / "answers.json"
#: observation entries the memory never reads, left out of the files (a third of their size)
UNREAD = ("wrist_rgb", "wrist_depth")


def answers(records: list[dict]) -> list[dict]:
    """The part of the memory's per-decision records that a refactor must keep."""
    return [
        {
            "proposal": r["proposal"],
            "subgoal": r["subgoal"],
            "read": r["read"],
            "rewritten": r["rewritten"],
            "state": r.get("state"),
        }
        for r in records
    ]


def record(task: str, episode: int = 0) -> tuple[Path, list[dict], str]:
    from simplearm_gym.eval.agents import make_base_env, parse_agent
    from simplearm_gym.memory.episode import save_episode
    from simplearm_gym.wrappers.memory import MemoryWrapper

    env = MemoryWrapper(make_base_env(task, parse_agent("memory"), executor="fast", split="val"), record_episode=True)
    try:
        obs, info = env.reset(options={"episode": episode})
        while True:
            obs, _, terminated, truncated, info = env.step(obs["subgoal"])
            if terminated or truncated:
                break
        path = save_episode(FOLDER / f"{task}.npz", env.episode, drop_keys=UNREAD)
        return path, answers(env.records), info["status"]
    finally:
        env.close()


def main(argv=None):
    import argparse

    from simplearm_gym.envs.registration import expand_tasks

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=["all", "extra"])
    a = ap.parse_args(argv)
    FOLDER.mkdir(parents=True, exist_ok=True)
    table = json.loads(ANSWERS.read_text()) if ANSWERS.exists() else {}
    for task in expand_tasks(a.tasks):
        path, ans, status = record(task)
        table[task] = {"status": status, "answers": json.loads(json.dumps(ans))}
        print(f"{task}: {status}, {len(ans)} decisions, {path.stat().st_size / 1e3:.0f} kB", flush=True)
    ANSWERS.write_text(json.dumps(dict(sorted(table.items())), indent=1) + "\n")


if __name__ == "__main__":
    main()
