"""RL baselines: a short SB3 training run end to end, resuming, the agents' spaces, the report's numbers."""

import csv
import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed: pip install -e .[rl]")

from simplearm_gym.rl.agents import RL_AGENTS, SplitEpisodes, make_rl_env, rl_agent  # noqa: E402
from simplearm_gym.rl.report import binned_curve, final_table, load_runs, write_report  # noqa: E402
from simplearm_gym.rl.train import read_curve, run_dir, train_run  # noqa: E402


@pytest.mark.slow  # two minutes of training and evaluation; CI runs it after the default tier
def test_ppo_trains_over_subprocess_envs_checkpoints_and_resumes(tmp_path, monkeypatch):
    from simplearm_gym.rl import train

    logs = []
    folder = run_dir(tmp_path, "SwingXtimes", "ppo", 0)
    # a run stopped after its first rollout of 64 steps x 2 envs: its checkpoint is left behind
    with monkeypatch.context() as m:
        m.setattr(train.shutil, "rmtree", lambda *a, **k: None)
        first = train_run("SwingXtimes", "ppo", 0, steps=100, out=tmp_path, envs=2, eval_episodes=1)
    assert first["trained_steps"] == 128  # 100 rounded up to a whole rollout
    assert [p.name for p in (folder / "checkpoints").iterdir()] == ["rl_model_128_steps.zip"]
    curve = read_curve(folder / "curve.csv")
    for name in ("summary.json", "model.zip"):
        (folder / name).unlink()
    with (folder / "curve.csv").open("a", newline="") as f:
        csv.writer(f).writerow([999, 1])  # an episode logged after the checkpoint, lost with the stop
    # the full run resumes at 128 steps and trains the second rollout only
    s = train_run("SwingXtimes", "ppo", 0, steps=256, out=tmp_path, envs=2, eval_episodes=2, log=logs.append)
    assert any("resuming from rl_model_128_steps.zip" in line for line in logs)
    assert s["steps"] == s["trained_steps"] == 256 and s["algorithm"] == "PPO" and s["steps_per_second"] > 0
    assert s["eval_episodes"] == 2 and s["eval_successes"] == sum(s["eval_outcomes"]) and len(s["eval_outcomes"]) == 2
    resumed = read_curve(folder / "curve.csv")
    steps = [t for t, _ in resumed]
    assert steps == sorted(steps) and 128 < steps[-1] <= 256 and {x for _, x in resumed} <= {0, 1}
    assert [r for r in resumed if r[0] <= 128] == [r for r in curve if r[0] <= 128]
    assert not (folder / "checkpoints").exists() and (folder / "model.zip").exists()  # finished: the policy stays
    assert len(list((folder / "monitor").glob("*.monitor.csv"))) == 2 and any((folder / "tb").rglob("events.*"))
    # finished: a rerun returns the summary and trains nothing; one with another budget is refused
    assert train_run("SwingXtimes", "ppo", 0, steps=256, out=tmp_path, envs=2, eval_episodes=2) == s
    with pytest.raises(ValueError, match=r"made with steps=256; this one asks steps=512: give another output"):
        train_run("SwingXtimes", "ppo", 0, steps=512, out=tmp_path, envs=2, eval_episodes=2)


@pytest.mark.slow
def test_recurrent_and_stacked_agents_act_and_references_learn_nothing(tmp_path):
    s = train_run("PatternLock", "recurrent", 1, steps=32, out=tmp_path, envs=1, eval_episodes=1)
    assert s["algorithm"] == "RecurrentPPO" and s["policy"] == "MultiInputLstmPolicy"
    ref = train_run("PatternLock", "oracle", 1, steps=32, out=tmp_path, envs=1, eval_episodes=2)
    assert ref["steps"] == 0 and "steps_per_second" not in ref and ref["eval_outcomes"] == [1, 1]
    env = make_rl_env("PatternLock", "ppo-stack4")
    obs, _ = env.reset(seed=3)
    assert obs["options"].shape[:2] == (4, 8)
    assert not obs["options"][:3].any() and obs["mask"][3, 0] == 1  # zero padding before the first decision
    env.close()


def test_training_episodes_come_from_the_train_split_only():
    import gymnasium as gym

    import simplearm_gym  # noqa: F401
    from simplearm_gym.envs.splits import episodes

    env = SplitEpisodes(gym.make("SimpleARM/SwingXtimes-v0", frame_interval=0, split="train"))
    train_seeds = {e.seed for e in episodes("SwingXtimes", "train")}
    test_seeds = {e.seed for e in episodes("SwingXtimes", "test")}
    seen = []
    for k in range(4):
        _, info = env.reset(seed=5 if k == 0 else None)
        seen.append(info["episode_seed"])
    assert set(seen) <= train_seeds and not set(seen) & test_seeds
    env.reset(seed=5)
    assert env.reset()[1]["episode_seed"] == seen[1]  # the draw is reproducible from the seed
    assert env.reset(options={"episode": 0})[1]["episode_seed"] == episodes("SwingXtimes", "train")[0].seed
    env.close()


def test_unknown_agent_and_bad_budgets_are_refused():
    from simplearm_gym.rl.cli import main

    with pytest.raises(ValueError, match="accepted: ppo, ppo-stack4"):
        rl_agent("dqn")
    with pytest.raises(SystemExit, match="RL agent 'dqn' not known"):
        main(["train", "--agents", "dqn", "--out", "unused"])
    with pytest.raises(SystemExit, match="must be positive integers"):
        main(["train", "--steps", "0", "--out", "unused"])
    with pytest.raises(SystemExit, match="--image-size 8 not accepted; accepted: 36..256"):
        main(["train", "--image-size", "8", "--out", "unused"])
    with pytest.raises(SystemExit, match="not offered for ppo-stack4, ppo-stack16"):
        main(["train", "--image-size", "64", "--out", "unused"])
    assert set(RL_AGENTS) == {
        "ppo",
        "ppo-stack4",
        "ppo-stack16",
        "recurrent",
        "ppo-memory",
        "nomem",
        "memory",
        "oracle",
    }


def _fake_run(root, task, agent, seed, outcomes, curve, steps=100):
    folder = run_dir(root, task, agent, seed)
    folder.mkdir(parents=True)
    summary = {
        "task": task,
        "agent": agent,
        "seed": seed,
        "steps": steps,
        "envs": 2,
        "eval_episodes": len(outcomes),
        "eval_outcomes": outcomes,
        "eval_successes": sum(outcomes),
        "eval_success_rate": sum(outcomes) / len(outcomes),
        "machine": "m",
        "cpus": 2,
    }
    if steps:
        summary.update(algorithm="PPO", steps_per_second=10.0 * (seed + 1))
    (folder / "summary.json").write_text(json.dumps(summary))
    with (folder / "curve.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["timesteps", "success"])
        w.writerows(curve)


def test_report_numbers_by_hand(tmp_path):
    _fake_run(tmp_path, "T", "ppo", 0, [1, 0, 0, 0], [(10, 0), (60, 1), (90, 1)])
    _fake_run(tmp_path, "T", "ppo", 1, [1, 1, 0, 0], [(20, 1), (70, 0)])
    _fake_run(tmp_path, "T", "nomem", 0, [0, 0, 0, 1], [], steps=0)
    runs = load_runs(tmp_path)
    table = final_table(runs)
    # ppo: rates 25% and 50% -> mean 37.5 (shown 38), sample sd 17.7 (shown 18); pooled 3/8, Wilson [14, 69]
    assert "| T | 38 ± 18 (3/8, [14, 69], 2 seeds) | 25 ± 0 (1/4, [5, 70], 1 seeds) |" in table
    x, rates = binned_curve([(10, 0), (60, 1), (90, 1)], 100, bins=2)
    assert list(x) == [50, 100] and list(rates) == [0.0, 1.0]
    assert np.isnan(binned_curve([], 100, bins=2)[1]).all()
    path = write_report(tmp_path, tmp_path / "rep")
    text = path.read_text()
    assert "| ppo | PPO | 15.00 | 10.00–20.00 | 2 |" in text
    assert (tmp_path / "rep" / "learning_curves.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="no finished runs"):
        write_report(tmp_path / "empty")
