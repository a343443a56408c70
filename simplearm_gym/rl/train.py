"""Train one RL agent on one task with one seed, then measure it on the test split.

A run lives in ``OUT/TASK/AGENT/seedS/``:

- ``curve.csv``: one row per training episode (environment steps so far, success), appended as
  episodes end;
- ``checkpoints/``: the latest SB3 model saved between rollouts (four times a run); an interrupted
  run resumes from it, and a finished one removes it;
- ``tb/``: SB3's TensorBoard logs (when tensorboard is installed);
- ``monitor/``: SB3 ``Monitor`` files, one per environment process;
- ``model.zip`` (the trained policy: ``PPO.load`` / ``RecurrentPPO.load``) and ``summary.json``,
  written last: a run with a summary is finished and is skipped.

References (``nomem``, ``oracle``) learn nothing: their run is the test-split measurement alone.
"""

from __future__ import annotations

import csv
import json
import os
import platform
import re
import shutil
import time
from pathlib import Path

import numpy as np

from .agents import RLAgent, make_rl_env, rl_agent

# One set of hyperparameters for every learned agent: the comparison is about what they observe.
HYPERPARAMETERS = {
    "learning_rate": 1e-3,
    "n_steps": 64,
    "batch_size": 64,
    "n_epochs": 10,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "ent_coef": 0.01,
    "clip_range": 0.2,
}
NET_ARCH = [64, 64]
CHECKPOINTS_PER_RUN = 4


def run_dir(out: str | os.PathLike, task: str, agent: str, seed: int) -> Path:
    return Path(out) / task / agent / f"seed{seed}"


def load_summary(path: Path) -> dict | None:
    f = path / "summary.json"
    return json.loads(f.read_text()) if f.exists() else None


def _algorithm(agent: RLAgent):
    if agent.algorithm == "RecurrentPPO":
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    from stable_baselines3 import PPO

    return PPO


def _rollout_checkpoint_callback(folder: Path, every_rollouts: int):
    from stable_baselines3.common.callbacks import BaseCallback

    class RolloutCheckpoint(BaseCallback):
        """Saves ``rl_model_<steps>_steps.zip`` at the start of every ``every_rollouts``-th rollout,
        when the policy has been updated on everything collected so far, and at the end: resuming
        from one repeats no update and skips none (SB3's CheckpointCallback saves mid-rollout)."""

        def _on_training_start(self) -> None:
            folder.mkdir(parents=True, exist_ok=True)
            self._start, self._rollouts = self.num_timesteps, 0

        def _save(self) -> None:
            path = folder / f"rl_model_{self.num_timesteps}_steps.zip"
            self.model.save(path)
            for old in folder.glob("rl_model_*_steps.zip"):  # resuming needs only the latest
                if old != path:
                    old.unlink()

        def _on_rollout_start(self) -> None:
            if self.num_timesteps > self._start:
                self._rollouts += 1
                if self._rollouts % every_rollouts == 0:
                    self._save()

        def _on_step(self) -> bool:
            return True

        def _on_training_end(self) -> None:
            self._save()

    return RolloutCheckpoint()


def _success_curve_callback(path: Path, keep_until: int):
    from stable_baselines3.common.callbacks import BaseCallback

    class SuccessCurve(BaseCallback):
        """Appends (environment steps, success) to ``curve.csv`` whenever a training episode ends."""

        def _on_training_start(self) -> None:
            rows = read_curve(path)
            with path.open("w", newline="") as f:  # drop what came after the checkpoint resumed from
                w = csv.writer(f)
                w.writerow(["timesteps", "success"])
                w.writerows([t, s] for t, s in rows if t <= keep_until)
            self._file = path.open("a", newline="")
            self._writer = csv.writer(self._file)

        def _on_step(self) -> bool:
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if done and "is_success" in info:
                    self._writer.writerow([self.num_timesteps, int(bool(info["is_success"]))])
            self._file.flush()
            return True

        def _on_training_end(self) -> None:
            self._file.close()

    return SuccessCurve()


def read_curve(path: Path) -> list[tuple[int, int]]:
    if not path.exists():
        return []
    with path.open() as f:
        return [(int(r["timesteps"]), int(r["success"])) for r in csv.DictReader(f)]


def _latest_checkpoint(folder: Path) -> tuple[Path | None, int]:
    best, steps = None, 0
    for p in folder.glob("rl_model_*_steps.zip"):
        m = re.fullmatch(r"rl_model_(\d+)_steps\.zip", p.name)
        if m and int(m.group(1)) > steps:
            best, steps = p, int(m.group(1))
    return best, steps


def evaluate(
    task: str,
    agent: RLAgent,
    model=None,
    *,
    episodes: int = 20,
    split: str = "test",
    executor: str = "fast",
    seed: int = 0,
    image_size: int | None = None,
) -> list[int]:
    """Success (0/1) of each of the split's first ``episodes`` episodes: the model's deterministic
    choice, or option 0 (the composer's subgoal) for a reference."""
    env = make_rl_env(task, agent, split=split, executor=executor, composer_seed=seed, image_size=image_size)
    outcomes = []
    try:
        for k in range(episodes):
            obs, _ = env.reset(options={"episode": k})
            state, start, done, success = None, np.ones((1,), bool), False, False
            while not done:
                if model is None:
                    action = 0
                else:
                    action, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
                    action = int(np.asarray(action).reshape(-1)[0])
                obs, _, terminated, truncated, info = env.step(action)
                start = np.zeros((1,), bool)
                done = terminated or truncated
                success = bool(info.get("is_success", False))
            outcomes.append(int(success))
    finally:
        env.close()
    return outcomes


def train_run(
    task: str,
    agent_name: str,
    seed: int,
    *,
    steps: int,
    out: str | os.PathLike,
    envs: int = 2,
    eval_episodes: int = 20,
    executor: str = "fast",
    image_size: int | None = None,
    log=print,
) -> dict:
    """Train (or, for a reference, only measure) and write the run's folder; returns its summary.
    A finished run is not redone (one made with another budget or observation is an error: give
    another ``out``); an interrupted one resumes from its latest checkpoint."""
    agent = rl_agent(agent_name)
    rollout = HYPERPARAMETERS["n_steps"] * envs
    steps = -(-int(steps) // rollout) * rollout  # SB3 trains whole rollouts: the budget is rounded up to one
    folder = run_dir(out, task, agent.name, seed)
    done = load_summary(folder)
    if done is not None:
        asked = {
            "steps": steps if agent.learns else 0,
            "executor": executor,
            "eval_episodes": eval_episodes,
            "image_size": image_size,
        }
        differs = {k: (done.get(k), v) for k, v in asked.items() if done.get(k) != v}
        if differs:
            raise ValueError(
                f"{folder} holds a finished run made with "
                + ", ".join(f"{k}={was!r}" for k, (was, _) in differs.items())
                + "; this one asks "
                + ", ".join(f"{k}={now!r}" for k, (_, now) in differs.items())
                + ": give another output folder, or the same settings to reuse it"
            )
        return done
    folder.mkdir(parents=True, exist_ok=True)
    import torch

    torch.set_num_threads(1)  # SB3 on small networks: one thread was ~10x faster than two here (another ManiSkill task)
    summary = {
        "task": task,
        "agent": agent.name,
        "seed": seed,
        "steps": steps if agent.learns else 0,
        "envs": envs,
        "executor": executor,
        "eval_split": "test",
        "eval_episodes": eval_episodes,
        "image_size": image_size,
        "machine": platform.node(),
        "cpus": os.cpu_count(),
    }
    model = None
    if agent.learns:
        model, seconds, trained = _learn(
            task, agent, seed, steps=steps, envs=envs, executor=executor, image_size=image_size, folder=folder, log=log
        )
        # throughput of the last (uninterrupted) stretch of training, environment time included
        summary.update(
            trained_steps=int(model.num_timesteps),
            train_seconds=round(seconds, 1),
            steps_per_second=round(trained / max(seconds, 1e-9), 2),
            algorithm=agent.algorithm,
            policy=agent.policy,
            hyperparameters=HYPERPARAMETERS,
            net_arch=NET_ARCH,
        )
    t0 = time.time()
    outcomes = evaluate(task, agent, model, episodes=eval_episodes, executor=executor, seed=seed, image_size=image_size)
    summary.update(
        eval_successes=int(sum(outcomes)),
        eval_success_rate=float(np.mean(outcomes)),
        eval_outcomes=outcomes,
        eval_seconds=round(time.time() - t0, 1),
    )
    (folder / "summary.json").write_text(json.dumps(summary, indent=1))
    shutil.rmtree(folder / "checkpoints", ignore_errors=True)  # finished: model.zip is the policy
    log(
        f"{task} {agent.name} seed {seed}: test success {sum(outcomes)}/{len(outcomes)}"
        + (f", {summary['steps_per_second']} steps/s" if agent.learns else "")
    )
    return summary


def _learn(
    task: str,
    agent: RLAgent,
    seed: int,
    *,
    steps: int,
    envs: int,
    executor: str,
    image_size: int | None,
    folder: Path,
    log,
):
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    vec = make_vec_env(
        make_rl_env,
        n_envs=envs,
        seed=seed,
        env_kwargs={
            "task": task,
            "agent": agent.name,
            "split": "train",
            "executor": executor,
            "composer_seed": seed,
            "image_size": image_size,
        },
        monitor_dir=str(folder / "monitor"),
        monitor_kwargs={"info_keywords": ("is_success",)},
        vec_env_cls=SubprocVecEnv if envs > 1 else DummyVecEnv,
    )
    algo = _algorithm(agent)
    checkpoint, done_steps = _latest_checkpoint(folder / "checkpoints")
    tb = str(folder / "tb") if _has_tensorboard() else None
    if checkpoint is not None:
        log(f"{task} {agent.name} seed {seed}: resuming from {checkpoint.name}")
        model = algo.load(checkpoint, env=vec, tensorboard_log=tb)
    else:
        model = algo(
            agent.policy,
            vec,
            seed=seed,
            verbose=0,
            tensorboard_log=tb,
            policy_kwargs={"net_arch": NET_ARCH},
            **HYPERPARAMETERS,
        )
    rollouts = steps // (HYPERPARAMETERS["n_steps"] * envs)
    callbacks = CallbackList(
        [
            _rollout_checkpoint_callback(folder / "checkpoints", max(1, rollouts // CHECKPOINTS_PER_RUN)),
            _success_curve_callback(folder / "curve.csv", keep_until=done_steps),
        ]
    )
    t0 = time.time()
    try:
        model.learn(
            max(0, steps - done_steps), callback=callbacks, reset_num_timesteps=checkpoint is None, tb_log_name="run"
        )
    finally:
        vec.close()
    seconds = time.time() - t0
    model.save(folder / "model.zip")
    return model, seconds, max(0, steps - done_steps)


def _has_tensorboard() -> bool:
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return False
    return True
