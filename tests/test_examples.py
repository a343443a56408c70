"""Examples are run so that they never rot."""

import importlib.util
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_run_composers_example_writes_videos(tmp_path):
    mod = load("run_composers")
    results = mod.main(["--task", "ButtonUnmaskSwap", "--episode", "0", "--out", str(tmp_path)])
    assert results["oracle"] == "success"
    assert results["current_view"] in ("success", "fail", "timeout")
    videos = sorted(tmp_path.glob("*.mp4"))
    assert len(videos) == 2 and all(v.stat().st_size > 10_000 for v in videos)


def test_wrapping_your_own_composer_and_policy(capsys):
    results = load("wrap_your_agent").main(["--episodes", "2"])
    assert results["with"] == ["success", "success"]
    assert "fail" in results["without"]  # a guessed move is wrong somewhere along the route
    assert "with MemoryWrapper: 2/2 succeeded" in capsys.readouterr().out


def test_reading_a_memory_trace(tmp_path):
    out = load("read_memory_trace").main(["--task", "SwingXtimes", "--episode", "0", "--out", str(tmp_path)])
    assert out["status"] == "success"
    assert out["ops"]["specify"] == 1 and out["ops"]["write"] >= 6 and out["ops"]["read"] >= 6
    assert Path(out["path"]).exists()


def test_demo_runs_one_episode_three_ways(tmp_path, capsys):
    from simplearm_gym.cli import main

    assert main(["demo", "--task", "PatternLock", "--episode", "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "outcomes: nomem=fail" in out and "memory=success" in out and "oracle=success" in out
    assert "memory rewrote" in out
    assert len(list(tmp_path.glob("*.mp4"))) == 3 and len(list(tmp_path.glob("*_trace.jsonl"))) == 1


@pytest.mark.slow  # trains twice (about 3 minutes on 2 cores); the RL smoke test in the default tier trains once
def test_rl_example_trains_ppo_with_and_without_memory(tmp_path, capsys):
    pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed: pip install -e .[rl]")
    rates = load("rl_ppo_with_and_without_memory").main(
        ["--task", "SwingXtimes", "--steps", "64", "--envs", "1", "--eval-episodes", "1", "--out", str(tmp_path)]
    )
    assert set(rates) == {"ppo", "ppo-memory"} and all(r in (0.0, 1.0) for r in rates.values())
    out = capsys.readouterr().out
    assert "ppo-memory: " in out and "after 64 steps" in out
