"""The evaluation harness: agents, statistics, resumable results, backends, report and videos."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from simplearm_gym.eval.agents import ABLATIONS, MAIN_AGENTS, make_agent_env, parse_agent
from simplearm_gym.eval.protocol import Job, Protocol, ResultsFile, pending, row_key
from simplearm_gym.eval.stats import mean_std, paired_bootstrap, wilson
from simplearm_gym.memory.windows import Keyframes, RecentFrames, SeenFrame

from .test_memory import HideOracle

ROOT = Path(__file__).resolve().parent.parent


# ------------------------------------------------------------------------------------------ statistics
def test_wilson_interval_matches_hand_computation():
    # 8/10: p = 0.8, z^2 = 3.8415; centre = (0.8 + 0.19207) / 1.38415 = 0.71681,
    # half = 1.95996 * sqrt(0.016 + 0.0096037) / 1.38415 = 0.22658
    lo, hi = wilson(8, 10)
    assert lo == pytest.approx(0.49016, abs=1e-4) and hi == pytest.approx(0.94331, abs=1e-4)
    # 0/10: the upper end is z^2 / (n + z^2) = 3.8415 / 13.8415
    assert wilson(0, 10) == (0.0, pytest.approx(0.27753, abs=1e-4))
    # 50/50: the lower end is n / (n + z^2) = 50 / 53.8415
    assert wilson(50, 50) == (pytest.approx(0.92865, abs=1e-4), 1.0)
    assert wilson(0, 0) == (0.0, 0.0)
    with pytest.raises(ValueError, match="successes"):
        wilson(11, 10)


def test_seed_mean_and_sample_std():
    m, sd = mean_std([0.5, 0.7, 0.9])
    assert m == pytest.approx(0.7) and sd == pytest.approx(0.2)  # sqrt((0.04 + 0 + 0.04) / 2)
    assert mean_std([0.4]) == (pytest.approx(0.4), 0.0)


def test_paired_bootstrap_matches_the_exact_bootstrap_distribution():
    # differences (1, 1, 1, 0): a resample's mean is j/4 with j ~ Binomial(4, 3/4), whose cumulative
    # probabilities are 1/256, 13/256, 67/256, 175/256, 1.  The 2.5% quantile is therefore 1/4 and
    # the 97.5% quantile 1; the mean difference is 3/4.
    diff, lo, hi = paired_bootstrap([1, 1, 1, 0], [0, 0, 0, 0], resamples=20000, seed=3)
    assert (diff, lo, hi) == (pytest.approx(0.75), pytest.approx(0.25), pytest.approx(1.0))
    # identical outcomes: no difference and no spread
    assert paired_bootstrap([1, 0, 1], [1, 0, 1]) == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="paired"):
        paired_bootstrap([1, 0], [1])


# ------------------------------------------------------------------------------------------ agents
def test_agent_names_and_clear_errors():
    assert {parse_agent(a).history for a in MAIN_AGENTS} == {"none", "recent", "keyframes", "memory"}
    assert parse_agent("recent16").size == 16 and parse_agent("keyframes").size == 16
    assert parse_agent("memory-no-flow").disable == ("flow",) and parse_agent("memory-always").access == "always"
    assert all(parse_agent(a).history == "memory" for a in ABLATIONS)
    for bad in ("bogus", "recent0", "memory-no-magic", "keyframes1"):
        with pytest.raises(ValueError, match="accepted: nomem"):
            parse_agent(bad)


def _seen(i, level):
    return SeenFrame(i, {"front_rgb": np.full((64, 64, 3), level, np.uint8)}, [])


def test_recent_frames_keep_only_the_window():
    sel = RecentFrames(3)
    for i in range(7):
        sel.add(_seen(i, i))
    assert [s.index for s in sel.selected()] == [4, 5, 6]
    with pytest.raises(ValueError, match="positive"):
        RecentFrames(0)


def test_keyframes_are_chosen_by_change_within_the_budget():
    sel = Keyframes(budget=3, threshold=0.5)
    for i, level in enumerate([10, 10, 40, 41, 90, 91, 200]):  # frame 1 shows no change at all
        sel.add(_seen(i, level))
    kept = sel.selected()
    assert kept[0].index == 0  # the first frame is never dropped
    # changes: 2: +30, 3: +1, 4: +49 (over budget: 3 goes, 4 is rescored against 2: +50), 5: +1
    # (goes at once), 6: +110 (over budget: 2 goes, 4 is rescored against 0: +80)
    assert [s.index for s in kept] == [0, 4, 6]
    assert kept[1].change == pytest.approx(80.0) and kept[2].change == pytest.approx(110.0)


def test_history_baselines_rebuild_state_from_their_frames_only():
    """recent4 sees too little of SwingXtimes to count its swings; recent32 and the memory see enough.
    None of them reads the oracle or the task's name (HideOracle poisons both beneath the wrapper)."""
    from simplearm_gym.wrappers.baselines import RecentFramesWrapper
    from simplearm_gym.wrappers.memory import MemoryWrapper

    outcomes = {}
    for name, window in (("recent4", 4), ("recent32", 32), ("memory", None)):
        hidden = HideOracle(gym.make("SimpleARM/SwingXtimes-v0", split="test", composer_seed=7))
        env = MemoryWrapper(hidden) if window is None else RecentFramesWrapper(hidden, window=window)
        obs, info = env.reset(options={"episode": 0})
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(obs["subgoal"])
            done = term or trunc
        outcomes[name] = info["status"]
        replays = [e for e in env.memory.trace.events if e["op"] == "replay"]
        if window:
            assert replays and all(len(e["frames"]) <= window for e in replays)
        env.close()
    assert outcomes == {"recent4": "fail", "recent32": "success", "memory": "success"}


def test_agents_get_the_wrapper_they_name():
    from simplearm_gym.wrappers.baselines import KeyframeWrapper, RecentFramesWrapper
    from simplearm_gym.wrappers.memory import MemoryWrapper

    env = make_agent_env("SwingXtimes", "keyframes8", seed=11)
    assert isinstance(env, KeyframeWrapper) and env.memory.selector.budget == 8
    assert env.unwrapped.composer_seed == 11
    assert isinstance(make_agent_env("SwingXtimes", "recent16"), RecentFramesWrapper)
    ablation = make_agent_env("SwingXtimes", "memory-no-gates")
    assert type(ablation) is MemoryWrapper and ablation.memory.disabled == {"gates"}
    plain = make_agent_env("SwingXtimes", "nomem")
    assert not hasattr(plain, "memory") and plain.unwrapped.frame_interval == 0
    with pytest.raises(ValueError, match="one task"):
        make_agent_env("Counting", "nomem")


# ------------------------------------------------------------------------------------------ protocol
def test_protocol_validates_and_orders_its_jobs():
    p = Protocol(tasks=("Counting",), agents=("nomem", "oracle"), seeds=(7, 11), episodes=2)
    jobs = p.jobs()
    assert len(jobs) == 4 * 2 * 2 * 2 and jobs[0].task == "BinFill"
    assert {j.key for j in jobs[:4]} == {
        ("BinFill", a, s, "test", "fast", 0, "clean") for a in ("nomem", "oracle") for s in (7, 11)
    }
    with pytest.raises(ValueError, match="accepted: 'all'"):
        Protocol(tasks=("Nope",), agents=("nomem",))
    with pytest.raises(ValueError, match="do not fit"):
        Protocol(tasks=("SwingXtimes",), agents=("nomem",), episodes=51)
    with pytest.raises(ValueError, match="not known"):
        Protocol(tasks=("SwingXtimes",), agents=("memroy",))


def test_results_file_skips_a_line_cut_short_and_keeps_appending(tmp_path):
    path = tmp_path / "r.jsonl"
    row = dict(task="SwingXtimes", agent="nomem", seed=7, split="test", executor="fast", episode=0, success=True)
    path.write_text(json.dumps(row) + "\n" + '{"task": "SwingXt')  # a crash mid-write
    results = ResultsFile(path)
    with pytest.warns(UserWarning, match="cut short"):
        assert results.rows() == [row]
    with results.open() as sink:
        sink.append({**row, "episode": 1})
    with pytest.warns(UserWarning):
        assert [r["episode"] for r in results.rows()] == [0, 1]
    jobs = [Job("SwingXtimes", "nomem", 7, k) for k in range(3)]
    with pytest.warns(UserWarning):
        assert [j.episode for j in pending(jobs, results)] == [2]


def _eval(out, *extra):
    return [
        sys.executable,
        "-m",
        "simplearm_gym.eval",
        "--tasks",
        "SwingXtimes",
        "--agents",
        "nomem",
        "oracle",
        "--seeds",
        "7",
        "--episodes",
        "4",
        "--workers",
        "1",
        "--quiet",
        "--out",
        str(out),
        *extra,
    ]


def test_a_run_killed_halfway_resumes_with_exactly_one_result_per_episode(tmp_path):
    out = tmp_path / "results.jsonl"
    proc = subprocess.Popen(
        _eval(out), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    deadline = time.time() + 240
    while time.time() < deadline and (not out.exists() or len(out.read_text().splitlines()) < 3):
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    first = [json.loads(line) for line in out.read_text().splitlines() if line.strip()]
    assert 3 <= len(first) < 8, "the run was to be killed halfway"
    done = subprocess.run(_eval(out), cwd=ROOT, capture_output=True, text=True, timeout=400)
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"{len(first)} of 8 episodes already done" in done.stdout
    rows = ResultsFile(out).rows()
    keys = [row_key(r) for r in rows]
    assert len(keys) == len(set(keys)) == 8
    assert rows[: len(first)] == first  # finished episodes were neither redone nor lost
    # another machine's file: its episodes count as done, and none is copied or run here
    other = tmp_path / "other.jsonl"
    merged = subprocess.run(
        _eval(other, "--skip-done", str(out)), cwd=ROOT, capture_output=True, text=True, timeout=400
    )
    assert merged.returncode == 0 and "8 episodes are already in" in merged.stdout, merged.stdout + merged.stderr
    assert "0/8 episodes recorded" in merged.stdout and ResultsFile(other).rows() == []


@pytest.mark.slow
def test_ray_backend_gives_the_local_backend_outcomes(tmp_path):
    ray = pytest.importorskip("ray", reason="Ray is not installed: pip install 'simplearm-gym[ray]'")
    from simplearm_gym.eval.runner import execute

    protocol = Protocol(tasks=("SwingXtimes",), agents=("nomem", "oracle"), seeds=(7,), episodes=3)
    local = execute(protocol, tmp_path / "local.jsonl", workers=1, progress=False)
    remote = execute(protocol, tmp_path / "ray.jsonl", workers=2, ray_address="local", progress=False)
    assert not ray.is_initialized()  # the backend shut down the cluster it started

    def outcome(rows):
        return {row_key(r): (r["status"], r["decisions"], r["steps"], r["fail_reason"]) for r in rows}

    assert len(remote) == 6 and outcome(remote) == outcome(local)


# ------------------------------------------------------------------------------------------ report
def _rows():
    rng = np.random.default_rng(0)
    rows = []
    rates = {
        "nomem": 0.2,
        "recent16": 0.5,
        "memory": 0.9,
        "memory-no-count": 0.3,
        "memory-no-route": 0.9,
        "oracle": 1.0,
    }
    for task, suite, mech in (
        ("SwingXtimes", "Counting", ["count", "gates"]),
        ("PatternLock", "Imitation", ["route", "gates"]),
    ):
        for agent, p in rates.items():
            for seed in (7, 11, 23):
                for ep in range(10):
                    ok = bool(rng.random() < p)
                    rows.append(
                        dict(
                            task=task,
                            suite=suite,
                            agent=agent,
                            seed=seed,
                            split="test",
                            executor="fast",
                            episode=ep,
                            noise="clean",
                            success=ok,
                            status="success" if ok else "fail",
                            required_state="counter swing" if suite == "Counting" else "procedure grid_route",
                            mechanisms=mech if agent.startswith("memory") else None,
                        )
                    )
    return rows


def test_report_tables_and_figures(tmp_path):
    from simplearm_gym.eval import report

    rows = _rows()
    path = tmp_path / "r.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    md = report.write_report([path], tmp_path / "out", command="simplearm eval ...").read_text()
    cell = [r for r in rows if r["task"] == "SwingXtimes" and r["agent"] == "memory"]
    k = sum(r["success"] for r in cell)
    lo, hi = wilson(k, 30)
    assert f"{100 * k / 30:.1f} [{100 * lo:.0f}, {100 * hi:.0f}]" in md
    assert "| suite | task | required state | nomem | recent16 | memory | oracle |" in md
    m = report.matched(rows, "nomem")["Counting"]
    ours = {(r["seed"], r["episode"]): r["success"] for r in cell}
    base = {
        (r["seed"], r["episode"]): r["success"] for r in rows if r["task"] == "SwingXtimes" and r["agent"] == "nomem"
    }
    assert m["ours_only"] == sum(ours[e] and not base[e] for e in ours)
    assert m["baseline_only"] == sum(base[e] and not ours[e] for e in ours)
    assert m["lo"] <= m["diff"] <= m["hi"]
    # the ablation matrix marks count on the counting task and route on the route task, not the reverse
    ablation = md.split("## Ablations")[1].split("## Figures")[0]
    swing = next(line for line in ablation.splitlines() if line.startswith("| SwingXtimes"))
    lock = next(line for line in ablation.splitlines() if line.startswith("| PatternLock"))
    assert swing.split("|")[3].strip().endswith(report.PREDICTED) and not swing.split("|")[4].strip().endswith(
        report.PREDICTED
    )
    assert lock.split("|")[4].strip().endswith(report.PREDICTED) and not lock.split("|")[3].strip().endswith(
        report.PREDICTED
    )
    for png in ("success_by_suite.png", "ablation_matrix.png", "paired_differences.png"):
        data = (tmp_path / "out" / png).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    per_seed = md.split("## Per seed")[1].split("##")[0]
    mem = [
        np.mean(
            [
                np.mean([r["success"] for r in rows if r["agent"] == "memory" and r["seed"] == s and r["task"] == t])
                for t in ("SwingXtimes", "PatternLock")
            ]
        )
        for s in (7, 11, 23)
    ]
    mean, sd = mean_std(mem)
    assert (
        f"| memory | {100 * mem[0]:.1f} | {100 * mem[1]:.1f} | {100 * mem[2]:.1f} | {100 * mean:.1f} ± {100 * sd:.1f} |"
    ) in per_seed
    # a seed that holds fewer of an agent's tasks is marked and left out of its mean and sd
    partial = [r for r in rows if not (r["agent"] == "memory" and r["seed"] == 23 and r["task"] == "SwingXtimes")]
    lone = np.mean(
        [r["success"] for r in rows if r["agent"] == "memory" and r["seed"] == 23 and r["task"] == "PatternLock"]
    )
    mean, sd = mean_std(mem[:2])
    assert (
        f"| memory | {100 * mem[0]:.1f} | {100 * mem[1]:.1f} | {100 * lone:.1f} (1/2 tasks) | "
        f"{100 * mean:.1f} ± {100 * sd:.1f} |"
    ) in report.seed_table(partial, ["memory"])


def test_cli_errors_name_what_is_accepted(tmp_path):
    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "simplearm_gym.cli", *args], cwd=ROOT, capture_output=True, text=True, timeout=120
        )

    bad = run("eval", "--agents", "memroy", "--out", str(tmp_path / "x.jsonl"))
    assert bad.returncode != 0 and "accepted: nomem" in bad.stderr
    missing = run("report", str(tmp_path / "none.jsonl"), "--out", str(tmp_path))
    assert missing.returncode != 0 and "no such results file" in missing.stderr
    assert "--agent" in run("record", "--help").stdout
    absent = run(
        "eval", "--agents", "nomem", "--skip-done", str(tmp_path / "gone.jsonl"), "--out", str(tmp_path / "x.jsonl")
    )
    assert absent.returncode != 0 and "--skip-done: no such results file" in absent.stderr


# ------------------------------------------------------------------------------------------ videos
def test_record_writes_an_annotated_video(tmp_path):
    import imageio.v2 as imageio

    from simplearm_gym.eval.record import HOLD, record_episode

    path, outcome = record_episode("SwingXtimes", agent="memory", episode=0, out=tmp_path)
    assert outcome["status"] == "success"
    frames = [f for f in imageio.get_reader(path)]
    assert len(frames) > outcome["decisions"] * HOLD
    assert frames[0].shape[1] == 768  # the front view at twice its size beside the wrist view and panel


def test_front_only_frames_change_nothing_the_memory_sees():
    """The harness renders the frames between decisions with the front camera alone (the memory
    reads no other view): the memory's trace and the outcome are the same as with both views."""
    import json as _json

    from simplearm_gym.wrappers.memory import MemoryWrapper

    traces = {}
    for views in ("front+wrist", "front"):
        env = MemoryWrapper(gym.make("SimpleARM/SwingXtimes-v0", split="test", composer_seed=7, frame_views=views))
        obs, info = env.reset(options={"episode": 0})
        frames = list(info["frames"])
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(obs["subgoal"])
            frames += info["frames"]
            assert "wrist_rgb" in info["frames"][-1] and obs["wrist_rgb"].shape == (256, 256, 3)
            done = term or trunc
        traces[views] = (info["status"], _json.dumps(env.memory.trace.events))
        partial = sum("wrist_rgb" not in f for f in frames)
        assert (partial > len(frames) // 2) if views == "front" else partial == 0
        env.close()
    assert traces["front"] == traces["front+wrist"]
    with pytest.raises(ValueError, match="accepted: front\\+wrist, front"):
        gym.make("SimpleARM/SwingXtimes-v0", frame_views="wrist")


def test_an_episode_that_raises_is_recorded_as_an_error_and_the_run_goes_on(tmp_path, monkeypatch):
    from simplearm_gym.eval import runner

    real = runner._run_episode

    def flaky(job, trace_dir):
        if job.episode == 0:
            raise RuntimeError("planner exploded")
        return real(job, trace_dir)

    monkeypatch.setattr(runner, "_run_episode", flaky)
    protocol = Protocol(tasks=("SwingXtimes",), agents=("oracle",), seeds=(7,), episodes=2)
    rows = runner.execute(protocol, tmp_path / "r.jsonl", workers=1, progress=False)
    by_episode = {r["episode"]: r for r in rows}
    assert by_episode[0]["status"] == "error" and "planner exploded" in by_episode[0]["error"]
    assert not by_episode[0]["success"] and by_episode[1]["status"] == "success"


@pytest.mark.slow
def test_an_ablation_of_an_unused_mechanism_is_the_memory_itself_and_is_not_run(tmp_path):
    """SwingXtimes' specification uses counting and gates, not routes or bindings: switching those
    off changes no write, read or decision, which is why the protocol skips such ablations."""
    from simplearm_gym.eval.runner import run_episode, unused_ablation_keys

    rows = {
        a: run_episode(Job("SwingXtimes", a, 7, 1), str(tmp_path / a))
        for a in ("memory", "memory-no-route", "memory-no-binding")
    }
    assert rows["memory"]["mechanisms"] == ["count", "gates"]
    traces = {a: (tmp_path / a).rglob("*.jsonl").__next__().read_text() for a in rows}
    for a in ("memory-no-route", "memory-no-binding"):
        assert traces[a] == traces["memory"]
        assert {k: rows[a][k] for k in ("status", "decisions", "steps")} == {
            k: rows["memory"][k] for k in ("status", "decisions", "steps")
        }
    jobs = [
        Job("SwingXtimes", a, 7, e) for a in ("memory-no-route", "memory-no-count", "memory-always") for e in (1, 2)
    ]
    assert unused_ablation_keys(jobs, [rows["memory"]]) == {Job("SwingXtimes", "memory-no-route", 7, 1).key}
