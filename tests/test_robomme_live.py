"""``simplearm eval --env robomme``: live RoboMME episodes, on a fake RoboMME here.

The fake is what RoboMME's multi_choice environment looks like from outside: plain ``reset``/``step``,
list-valued observations (the conditioning video at reset), ``info["available_multi_choices"]``, the
simulator's clock only on ``env.unwrapped.elapsed_steps`` (never in its info: the harness must put it
there), and RoboMME's FailAwareWrapper way of reporting an error (``obs`` None, status ``error``).
The last test runs one real episode and needs RoboMME (its own venv).
"""

import json

import numpy as np
import pytest

from simplearm_gym.eval import robomme_live as live
from simplearm_gym.eval.protocol import ResultsFile, row_key
from simplearm_gym.eval.runner import execute
from simplearm_gym.wrappers.robomme import RoboMMEAdapter

INSTRUCTION = "watch the video carefully, then use the stick attached to the robot to retrace the same pattern"
MOVES = ("forward", "backward", "left", "right", "forward-left", "forward-right", "backward-left", "backward-right")
CHOICES = [{"label": chr(ord("a") + i), "action": f"move {m}", "need_parameter": False} for i, m in enumerate(MOVES)]
K = np.array([[64.0, 0, 32], [0, 64.0, 32], [0, 0, 1]])
E = np.array([[0.0, 1, 0, 0], [1, 0, 0, 0], [0, 0, -1, 0.8]])
RESET_STEPS, STEP_STEPS = 40, 30


class Kill(BaseException):
    """Stands for the run being killed (not an Exception: the harness must not turn it into a row)."""


class FakeRoboMME:
    """A RoboMME episode of ``length`` commands that ends in success, whatever is sent."""

    built: list = []  # (task, split, episode) of every environment made

    def __init__(self, task, split, episode, length=3, error_at=None, raise_at=None):
        self.task, self.split, self.episode = task, split, episode
        self.length, self.error_at, self.raise_at = length, error_at, raise_at
        self.received: list = []
        self.elapsed_steps = np.array([0], np.int32)  # like ManiSkill's tensor, one per sub-env
        self.closed = False

    @property
    def unwrapped(self):
        return self

    def _obs(self, n, tag):
        rgb = [np.full((64, 64, 3), (200, 110, 60), np.uint8) for _ in range(n)]
        for i, im in enumerate(rgb):
            im[0, 0] = (tag, i, 0)  # every frame differs (the composer's draw is seeded by the image)
        return {
            "front_rgb_list": rgb,
            "front_depth_list": [np.full((64, 64, 1), 800, np.int16)] * n,
            "eef_state_list": [np.array([0.0, 0.0, 0.3, np.pi, 0.0, 0.0])] * n,
            "gripper_state_list": [np.zeros(2)] * n,
            "joint_state_list": [np.zeros(7)] * n,
            "front_camera_extrinsic_list": [E] * n,
        }

    def _info(self, status="ongoing"):
        return {
            "task_goal": [INSTRUCTION, "another phrasing"],
            "front_camera_intrinsic": K,
            "available_multi_choices": [dict(c) for c in CHOICES],
            "status": status,
            "simple_subgoal_online": "move left",
            "grounded_subgoal_online": "move left",
        }

    def reset(self, **kwargs):
        assert not kwargs, "RoboMME's episode is fixed by the builder: reset takes nothing"
        self.elapsed_steps[:] = RESET_STEPS
        return self._obs(3, 0), self._info()

    def step(self, command):
        self.received.append(command)
        k = len(self.received)
        if k == self.raise_at:
            raise RuntimeError("the planner exploded")
        if k == self.error_at:
            return None, 0.0, True, False, {"status": "error", "error_message": "IK failed", "exception_type": "X"}
        self.elapsed_steps[:] += STEP_STEPS
        done = k >= self.length
        return self._obs(2, k), 0.0, done, False, self._info("success" if done else "ongoing")

    def close(self):
        self.closed = True


class FakeOracle:
    def __init__(self, env, task):
        self.env = env

    def decide(self, camera):
        intrinsic, extrinsic, shape = camera
        assert np.allclose(intrinsic, K) and np.allclose(extrinsic, E) and shape == (64, 64, 3)
        return {"choice": "C", "point": []}, {}, {}


@pytest.fixture
def fake(monkeypatch):
    """RoboMME replaced by FakeRoboMME; ``fake.options`` are given to every environment made."""
    envs = []

    class Hook:
        options: dict = {}
        fail_episode = None  # an episode whose construction raises Kill

        def make_env(self, task, split, episode):
            if episode == self.fail_episode:
                raise Kill()
            env = FakeRoboMME(task, split, episode, **self.options.get(episode, {}))
            envs.append(env)
            return env, 1000 + episode, "easy"

    hook = Hook()
    hook.envs = envs
    monkeypatch.setattr(live, "make_env", hook.make_env)
    monkeypatch.setattr(live, "make_oracle", FakeOracle)
    monkeypatch.setattr(live, "robomme_available", lambda: True)
    return hook


def job(agent="nomem", episode=0, **kw):
    return live.RoboMMEJob("PatternLock", agent, 7, episode, "val", live.EXECUTOR, "clean", **kw)


ROW_KEYS = {
    "env",
    "task",
    "suite",
    "agent",
    "seed",
    "split",
    "executor",
    "episode",
    "noise",
    "action_space",
    "max_decisions",
    "episode_seed",
    "difficulty",
    "status",
    "success",
    "decisions",
    "steps",
    "frames",
    "seconds",
    "rewritten",
    "read",
    "commands",
    "instruction",
}


def test_rows_have_the_format_and_the_simulators_clock(fake):
    rows = {a: live.run_robomme_episode(job(a)) for a in ("nomem", "memory", "oracle")}
    for agent, row in rows.items():
        assert ROW_KEYS <= set(row), ROW_KEYS - set(row)
        assert json.loads(json.dumps(row)) == row  # one JSON line
        assert row_key(row) == ("PatternLock", agent, 7, "val", "robomme", 0, "clean")
        assert (row["env"], row["suite"], row["status"], row["success"]) == ("robomme", "Imitation", "success", True)
        assert row["decisions"] == 3 and len(row["commands"]) == 3
        assert row["steps"] == RESET_STEPS + 3 * STEP_STEPS and row["frames"] == 3 + 3 * 2
        assert row["episode_seed"] == 1000 and row["difficulty"] == "easy" and row["seconds"] >= 0
        assert row["instruction"] == INSTRUCTION
    assert rows["oracle"]["commands"] == [{"choice": "C", "point": []}] * 3
    assert rows["nomem"]["rewritten"] is None and rows["oracle"]["read"] is None
    mem = rows["memory"]
    assert isinstance(mem["rewritten"], int) and isinstance(mem["read"], int) and mem["rewritten"] <= 3
    assert mem["spec"] == "procedure grid_route" and "route" in mem["mechanisms"]
    assert all(env.closed for env in fake.envs)


def test_nomem_has_no_memory_wrapper_and_its_composer_sees_only_converted_observations(fake, monkeypatch):
    import simplearm_gym.control.pixel_composer as pc
    import simplearm_gym.wrappers.memory as memory

    class NoWrapper:
        def __init__(self, *a, **k):
            raise AssertionError("nomem constructed MemoryWrapper")

    monkeypatch.setattr(memory, "MemoryWrapper", NoWrapper)
    converted, clocks, seen = [], [], []
    real_convert = RoboMMEAdapter.convert

    def convert(self, obs, info, *, reset):
        clocks.append(info.get("elapsed_steps"))
        out = real_convert(self, obs, info, reset=reset)
        converted.append(out[0])
        return out

    class Spy(pc.PixelComposer):
        def __call__(self, obs):
            seen.append(obs)
            return super().__call__(obs)

    monkeypatch.setattr(RoboMMEAdapter, "convert", convert)
    monkeypatch.setattr(pc, "PixelComposer", Spy)
    row = live.run_robomme_episode(job("nomem"))
    assert row["status"] == "success" and row["decisions"] == 3
    # the composer got exactly the adapter's observations, one per decision (not the last, terminal one)
    assert len(seen) == 3 and all(o is c for o, c in zip(seen, converted))
    assert not any(k.endswith("_list") for o in seen for k in o) and all("available_choices" in o for o in seen)
    # the simulator's clock (only on env.unwrapped here) was put into every info the adapter saw
    assert clocks == [RESET_STEPS + k * STEP_STEPS for k in range(4)]
    assert fake.envs[0].received == [{"choice": c["choice"]} for c in row["commands"]]


def test_memory_sends_the_commands_that_to_command_made(fake, monkeypatch):
    made, clocks = [], []
    real_to_command, real_convert = RoboMMEAdapter.to_command, RoboMMEAdapter.convert

    def to_command(self, subgoal):
        out = real_to_command(self, subgoal)
        made.append(out)
        return out

    def convert(self, obs, info, *, reset):
        clocks.append(info.get("elapsed_steps"))
        new_obs, new_info = real_convert(self, obs, info, reset=reset)
        assert self.clock == "simulator"
        return new_obs, new_info

    monkeypatch.setattr(RoboMMEAdapter, "to_command", to_command)
    monkeypatch.setattr(RoboMMEAdapter, "convert", convert)
    row = live.run_robomme_episode(job("memory"))
    received = fake.envs[0].received
    assert row["status"] == "success" and len(received) == 3
    assert received == made and all(r is m for r, m in zip(received, made))
    assert all(r["choice"].lower() in {c["label"] for c in CHOICES} for r in received)
    assert clocks == [RESET_STEPS + k * STEP_STEPS for k in range(4)]


def test_errors_become_rows(fake):
    fake.options = {0: {"raise_at": 2}, 1: {"error_at": 2}, 2: {"length": 100}}
    harness = live.run_robomme_episode(job("memory", 0))
    assert harness["status"] == "error" and not harness["success"] and harness["error_source"] == "harness"
    assert "planner exploded" in harness["error"] and harness["decisions"] == 2 and "traceback" in harness
    robomme = live.run_robomme_episode(job("nomem", 1))
    assert (robomme["status"], robomme["error_source"], robomme["error"]) == ("error", "robomme", "IK failed")
    assert robomme["decisions"] == 2 and robomme["steps"] == RESET_STEPS + STEP_STEPS
    capped = live.run_robomme_episode(job("oracle", 2, max_decisions=5))
    assert capped["status"] == "max_decisions" and capped["decisions"] == 5 and not capped["success"]
    assert all(env.closed for env in fake.envs)
    for r in (harness, robomme, capped):
        json.dumps(r)


def test_a_killed_run_resumes_with_only_the_missing_episodes(fake, tmp_path):
    out = tmp_path / "robomme.jsonl"
    protocol = live.RoboMMEProtocol(tasks=("PatternLock",), agents=("oracle",), seeds=(7,), episodes=3, split="val")
    fake.fail_episode = 1
    with pytest.raises(Kill):
        execute(protocol, out, workers=1, progress=False, episode_fn=live.run_robomme_episode)
    first = ResultsFile(out).rows()
    assert [r["episode"] for r in first] == [0] and [e.episode for e in fake.envs] == [0]
    fake.fail_episode = None
    rows = execute(protocol, out, workers=1, progress=False, episode_fn=live.run_robomme_episode)
    assert [e.episode for e in fake.envs] == [0, 1, 2]  # only the two missing episodes ran again
    assert ResultsFile(out).rows()[:1] == first and len({row_key(r) for r in rows}) == len(rows) == 3
    assert (
        execute(protocol, out, workers=1, progress=False, episode_fn=live.run_robomme_episode) and len(fake.envs) == 3
    )  # a finished protocol runs nothing


def test_worker_processes_run_the_robomme_episodes(tmp_path):
    """The local pool (spawned workers) runs run_robomme_episode; without RoboMME here, every
    episode is an error row that says where RoboMME lives, and the run goes on."""
    protocol = live.RoboMMEProtocol(
        tasks=("PatternLock",), agents=("oracle", "nomem"), seeds=(7,), episodes=2, split="val"
    )
    rows = execute(protocol, tmp_path / "r.jsonl", workers=2, progress=False, episode_fn=live.run_robomme_episode)
    assert sorted(row_key(r) for r in rows) == sorted(j.key for j in protocol.jobs())
    if not live.robomme_available():
        assert all(r["status"] == "error" and ".venv-robomme" in r["error"] for r in rows)


def test_protocol_jobs_and_clear_errors():
    p = live.RoboMMEProtocol(tasks=("Imitation",), seeds=(7, 11), episodes=2, split="val")
    jobs = p.jobs()
    assert p.tasks == ("MoveCube", "InsertPeg", "PatternLock", "RouteStick")
    oracle = [j for j in jobs if j.agent == "oracle"]
    assert len(jobs) == 4 * 2 * (2 * 2 + 1) and {j.seed for j in oracle} == {7}  # the oracle has no seed
    assert all(j.executor == "robomme" and j.max_decisions == 60 for j in jobs)
    # episode-major: a run cut short has as many episodes of every task
    assert [j.episode for j in jobs] == sorted(j.episode for j in jobs)
    assert {j.task for j in jobs[: len(jobs) // 2]} == set(p.tasks)
    with pytest.raises(ValueError, match="not available on RoboMME"):
        live.RoboMMEProtocol(tasks=("PatternLock",), agents=("recent4",))
    with pytest.raises(ValueError, match="not a RoboMME task"):
        live.RoboMMEProtocol(tasks=("PatternLok",))
    with pytest.raises(ValueError, match="do not fit"):
        live.RoboMMEProtocol(tasks=("PatternLock",), episodes=51, split="test")


def test_cli_and_report_give_robomme_its_own_table(fake, tmp_path, capsys):
    from simplearm_gym.eval import cli, report
    from simplearm_gym.eval.stats import wilson

    out = tmp_path / "robomme.jsonl"
    fake.options = {1: {"error_at": 1}}
    rc = cli.main(
        [
            "--env",
            "robomme",
            "--tasks",
            "PatternLock",
            "--agents",
            "main",
            "--split",
            "val",
            "--episodes",
            "2",
            "--seeds",
            "7",
            "--workers",
            "1",
            "--quiet",
            "--out",
            str(out),
        ]
    )
    printed = capsys.readouterr().out
    assert rc == 0 and "6/6 episodes recorded" in printed and "develop on" not in printed
    rows = ResultsFile(out).rows()
    assert {r["agent"] for r in rows} == {"nomem", "memory", "oracle"} and all(r["env"] == "robomme" for r in rows)
    # our own tasks' rows in the same report keep their table; RoboMME's are in their own
    own = [
        dict(
            task="SwingXtimes",
            suite="Counting",
            agent=a,
            seed=7,
            split="test",
            executor="fast",
            episode=e,
            noise="clean",
            success=e == 0,
            status="success" if e == 0 else "fail",
            required_state="counter swing",
            mechanisms=None,
        )
        for a in ("nomem", "memory")
        for e in range(2)
    ]
    mine = tmp_path / "own.jsonl"
    mine.write_text("".join(json.dumps(r) + "\n" for r in own))
    md = report.write_report([mine, out], tmp_path / "rep").read_text()
    main_table, robomme = md.split("## RoboMME")
    assert "PatternLock" not in main_table.split("## Per seed")[0] and "| Counting | SwingXtimes |" in main_table
    lo, hi = wilson(1, 2)
    assert "| suite | task | nomem | memory | oracle |" in robomme
    assert f"| Imitation | PatternLock | {50.0:.1f} [{100 * lo:.0f}, {100 * hi:.0f}] |" in robomme
    assert "| the paper, reported (16 tasks; not ours) | 32.70 | 67.17 | 84.08 |" in robomme
    assert "| ours, val split (tasks covered) | 50.0 (1/16) | 50.0 (1/16) | 50.0 (1/16) |" in robomme
    alone = report.write_report([out], tmp_path / "rep2").read_text()
    assert "## RoboMME" in alone and "## Main table" not in alone


def test_one_real_robomme_episode_for_the_oracle():
    """Needs RoboMME (its venv, with pytest: .venv-robomme/bin/python -m pytest tests/test_robomme_live.py);
    about five minutes on two busy cores."""
    pytest.importorskip(
        "robomme",
        reason="RoboMME is not importable here: it lives in its own venv "
        "(gymnasium 0.29); run this test with .venv-robomme/bin/python",
    )
    row = live.run_robomme_episode(job("oracle", 0, max_decisions=20))
    assert row["status"] == "success", row
    assert row["decisions"] >= 1 and row["steps"] > 0 and row["episode_seed"] is not None
