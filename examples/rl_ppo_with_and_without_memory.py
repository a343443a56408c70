"""Train PPO on one memory task with and without MemoryWrapper, then print both test success rates.

    python examples/rl_ppo_with_and_without_memory.py --task ButtonUnmaskSwap --steps 256

Both agents choose among the same subgoals offered at each decision (``SubgoalChoiceWrapper``)
with the same PPO settings and budget; the second one acts on MemoryWrapper's observation: option 0
is the memory's rewrite of the proposal, and ``obs["memory"]`` its state vector.  A few minutes on
two CPU cores with the defaults (the memory renders every frame between decisions, so its steps
cost more).  The runs are kept under ``--out``; running again reuses them.
"""

from __future__ import annotations

import argparse
import tempfile


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="ButtonUnmaskSwap")
    ap.add_argument("--steps", type=int, default=256, help="environment steps (subgoal decisions) of training")
    ap.add_argument("--envs", type=int, default=2, help="environment processes per run")
    ap.add_argument("--eval-episodes", type=int, default=10, help="test-split episodes measured after training")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="folder for the runs (default: a temporary one)")
    a = ap.parse_args(argv)
    from simplearm_gym.rl.train import train_run

    out = a.out or tempfile.mkdtemp(prefix="simplearm_rl_")
    rates = {}
    for agent in ("ppo", "ppo-memory"):
        s = train_run(a.task, agent, a.seed, steps=a.steps, out=out, envs=a.envs, eval_episodes=a.eval_episodes)
        rates[agent] = s["eval_success_rate"]
        print(
            f"{agent:>10}: {s['eval_successes']}/{s['eval_episodes']} test episodes solved after {s['steps']} "
            f"steps ({s['steps_per_second']} steps/s)"
        )
    print(f"runs in {out}; TensorBoard: tensorboard --logdir {out}")
    return rates


if __name__ == "__main__":
    main()
