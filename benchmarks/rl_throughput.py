"""Training throughput of each RL agent: environment steps (subgoal decisions) per second.

    python benchmarks/rl_throughput.py --task ButtonUnmaskSwap --steps 128 --envs 1 --threads 1

For each agent: build its vectorised environment (not timed), then time ``model.learn(steps)``
(environment steps and PPO updates together, as training sees them) with torch on ``--threads``
threads.  Prints one row per agent and its speed relative to the first agent, measured in this one
run.  Run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import time


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="ButtonUnmaskSwap")
    ap.add_argument("--agents", nargs="+", default=["ppo", "ppo-stack4", "ppo-stack16", "recurrent", "ppo-memory"])
    ap.add_argument("--steps", type=int, default=128, help="timed environment steps per agent (whole rollouts)")
    ap.add_argument("--envs", type=int, default=1)
    ap.add_argument("--threads", type=int, nargs="+", default=[1], help="torch threads (one row per value)")
    a = ap.parse_args(argv)
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from simplearm_gym.rl.agents import make_rl_env, rl_agent
    from simplearm_gym.rl.train import HYPERPARAMETERS, NET_ARCH, _algorithm

    print(f"task {a.task}, {a.steps} steps per agent, {a.envs} env process(es)")
    print("| agent | torch threads | steps | seconds | steps/s | relative |")
    print("|---|---|---|---|---|---|")
    first = None
    for threads in a.threads:
        torch.set_num_threads(threads)
        for name in a.agents:
            agent = rl_agent(name)
            vec = make_vec_env(
                make_rl_env,
                n_envs=a.envs,
                seed=0,
                env_kwargs={"task": a.task, "agent": name, "split": "train"},
                vec_env_cls=SubprocVecEnv if a.envs > 1 else DummyVecEnv,
            )
            model = _algorithm(agent)(
                agent.policy, vec, seed=0, verbose=0, policy_kwargs={"net_arch": NET_ARCH}, **HYPERPARAMETERS
            )
            t0 = time.time()
            model.learn(a.steps)
            seconds = time.time() - t0
            vec.close()
            rate = model.num_timesteps / seconds
            first = first or rate
            print(
                f"| {name} | {threads} | {model.num_timesteps} | {seconds:.1f} | {rate:.2f} | {rate / first:.2f}x |",
                flush=True,
            )


if __name__ == "__main__":
    main()
