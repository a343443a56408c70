"""The oracle's and the memory's decisions on the first val episode of every task, as a fixture.

    .venv/bin/python -m tests.decisions [--tasks PickTally]   # (re)record tasks into tests/data/decisions_val0.json

Refactors of the tasks, the control layer or the memory must leave these unchanged;
``test_refactors_leave_the_decisions_unchanged`` (slow tier) replays them and compares.
"""

from __future__ import annotations

import json
from pathlib import Path

FIXTURE = Path(__file__).parent / "data" / "decisions_val0.json"
AGENTS = ("oracle", "memory")


def decisions(task: str, agent: str, episode: int = 0) -> dict:
    """Every executed subgoal, the clock after it, and the outcome, of one episode."""
    from simplearm_gym.eval.agents import make_base_env, parse_agent, wrap_agent

    spec = parse_agent(agent)
    env = wrap_agent(make_base_env(task, spec, executor="fast", split="val"), spec)
    try:
        obs, info = env.reset(options={"episode": episode})
        steps = []
        while True:
            command = obs["subgoal"]
            obs, _, terminated, truncated, info = env.step(command)
            steps.append([command, int(info["elapsed_steps"])])
            if terminated or truncated:
                break
        return {"status": info["status"], "steps": steps}
    finally:
        env.close()


def main(argv=None):
    import argparse

    from simplearm_gym.envs.registration import expand_tasks

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=["all", "extra"], help="tasks to (re)record; the others are kept")
    a = ap.parse_args(argv)
    out = json.loads(FIXTURE.read_text()) if FIXTURE.exists() else {}
    out.update({f"{task}/{agent}": decisions(task, agent) for task in expand_tasks(a.tasks) for agent in AGENTS})
    FIXTURE.parent.mkdir(parents=True, exist_ok=True)
    FIXTURE.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {FIXTURE} ({len(out)} episodes)")


if __name__ == "__main__":
    main()
