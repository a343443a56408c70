"""Live evaluation on the real RoboMME benchmark, in its ``multi_choice`` action space.

    .venv-robomme/bin/python -m simplearm_gym.eval --env robomme --tasks all --agents nomem memory oracle \\
        --split test --episodes 10 --workers 2 --out results/eval/robomme.jsonl

Runs in RoboMME's venv (gymnasium 0.29, RoboMME on stock mani-skill 3.0.1 patched by
:func:`simplearm_gym.robomme_compat.install`, called before RoboMME is imported).  Nothing here
imports our simulator stack or ``simplearm_gym.envs`` tasks; the memory, the adapter and the
pixel composer need only numpy, OpenCV and whichever gymnasium is installed.

Agents (each episode is a fresh RoboMME environment built as ``scripts/record_robomme.py`` builds
it):

* ``nomem``: no MemoryWrapper.  :class:`~simplearm_gym.wrappers.robomme.RoboMMEAdapter` converts each
  observation, ``PixelComposer(seed)`` proposes from it alone, ``adapter.to_command(proposal)`` is sent.
* ``memory`` (and the ablations ``memory-no-<m>``, ``memory-always``):
  ``MemoryWrapper(robomme_env, adapter="robomme", composer=PixelComposer(seed))``, stepped with
  ``obs["subgoal"]`` (the wrapper sends the matching RoboMME command).
* ``oracle``: RoboMME's own next command (:class:`RoboMMEOracle`, the mechanism of the recorder's
  ``Oracle.decide``: the task's current subgoal mapped to its option label, the point the subgoal's
  object projected into the front image).  The oracle has no policy seed: it runs once per episode,
  under the first ``--seeds`` value.

After every call (reset and steps) the simulator's clock is put into the info that the adapter and
the wrapper see, ``info["elapsed_steps"] = int(env.unwrapped.elapsed_steps)``: RoboMME returns fewer
frames than control steps, and the adapter spreads each call's frames over this clock.  An episode
ends on ``terminated or truncated``, on ``info["status"]`` in success/fail/timeout/error, when a
call returns no frames (``no_frames``), or after ``--max-decisions`` commands (``max_decisions``).
An exception inside an episode becomes a row with status ``error`` (``error_source``: ``robomme``
for an error RoboMME's FailAwareWrapper reported, ``harness`` for one raised here), never a crash of
the run.  Results are the JSON-lines file of :class:`~simplearm_gym.eval.protocol.ResultsFile`, keyed
like our own rows (``executor`` is ``"robomme"``) and marked ``"env": "robomme"``; an interrupted
run (kill -9 included) redoes no finished episode.

Splits: ``--split test`` is for the final table only; development (debugging agents, tuning the
composer) uses ``train`` and ``val``.
"""

from __future__ import annotations

import os
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .agents import ABLATIONS, parse_agent
from ..envs.registration import EXTRA_TASKS, SEED_ORDER
from .protocol import DEFAULT_SEEDS, Job, suite_of

#: RoboMME's sixteen tasks in its BenchmarkEnvBuilder.get_task_list order, which is our table's seed order
ROBOMME_TASKS = tuple(t for t in SEED_ORDER if t not in EXTRA_TASKS)
#: Episodes in each split of RoboMME's metadata (env_metadata/<split>/record_dataset_<Task>_metadata.json).
ROBOMME_SPLIT_SIZES = {"train": 100, "val": 50, "test": 50}
ROBOMME_AGENTS = ("nomem", "memory", "oracle")
EXECUTOR = "robomme"  # the row_key's executor field: RoboMME's oracle planner executes the commands
FINAL_STATUSES = ("success", "fail", "timeout", "error")
DEFAULT_MAX_DECISIONS = 60


# ------------------------------------------------------------------------------ small helpers
def plain(value):
    """A JSON-ready copy of a RoboMME value (tensors and arrays as lists); anything else as ``str``."""
    if hasattr(value, "detach"):  # a torch tensor, without importing torch
        value = value.detach().cpu().numpy()
    if isinstance(value, np.ndarray):
        return value.reshape(()).item() if value.size == 1 and value.ndim <= 1 else value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def flag(value) -> bool:
    """RoboMME's terminated/truncated: a bool, a one-element tensor, or an empty one (no steps ran)."""
    if hasattr(value, "detach"):
        value = value.detach().cpu().numpy()
    arr = np.asarray(value).reshape(-1)
    return bool(arr[-1]) if arr.size else False


def sim_elapsed_steps(env) -> int:
    """The simulator's elapsed control steps (``env.unwrapped.elapsed_steps``, a tensor per sub-env)."""
    steps = env.unwrapped.elapsed_steps
    if hasattr(steps, "detach"):
        steps = steps.detach().cpu().numpy()
    return int(np.asarray(steps).reshape(-1)[0])


def front_camera(obs, info):
    """(intrinsic, extrinsic, image shape) of the front camera at the current frame, for the oracle."""
    rgb = np.asarray(obs["front_rgb_list"][-1])
    extrinsic = np.asarray(plain(obs["front_camera_extrinsic_list"][-1]))
    intrinsic = np.asarray(plain(info["front_camera_intrinsic"]))
    return intrinsic, extrinsic, rgb.shape


def _frames(obs) -> int:
    if not isinstance(obs, dict):
        return 0
    rgb = obs.get("front_rgb_list")
    return len(rgb) if isinstance(rgb, (list, tuple)) else (0 if rgb is None else 1)


# ------------------------------------------------------------------------------ RoboMME itself
NOT_INSTALLED = (
    "RoboMME is not importable in this interpreter: run `simplearm eval --env robomme` with "
    "RoboMME's venv (.venv-robomme/bin/python -m simplearm_gym.eval --env robomme ...; "
    "bash scripts/setup_robomme.sh makes it)"
)


def robomme_available() -> bool:
    import importlib.util

    return importlib.util.find_spec("robomme") is not None


def make_env(task: str, split: str, episode: int):
    """RoboMME's environment for one episode, built as scripts/record_robomme.py builds it; returns
    ``(env, episode_seed, difficulty)``.  Patches stock mani-skill first (``robomme_compat.install``)."""
    if not robomme_available():
        raise ModuleNotFoundError(NOT_INSTALLED, name="robomme")
    from .. import robomme_compat

    robomme_compat.install()
    from robomme.env_record_wrapper import BenchmarkEnvBuilder

    builder = BenchmarkEnvBuilder(env_id=task, dataset=split, action_space="multi_choice", gui_render=False)
    env = builder.make_env_for_episode(
        episode,
        include_front_depth=True,
        include_wrist_depth=True,
        include_front_camera_extrinsic=True,
        include_wrist_camera_extrinsic=True,
        include_available_multi_choices=True,
        include_front_camera_intrinsic=True,
        include_wrist_camera_intrinsic=True,
    )
    seed, difficulty = builder.resolve_episode(episode)
    return env, seed, difficulty


class RoboMMEOracle:
    """RoboMME's own choice of the next multi_choice command, read from the task's subgoal state.

    The task's current subgoal (``current_choice_label`` of ``env.unwrapped``, set by RoboMME's
    sequential subgoal check) is mapped to its option label with RoboMME's
    ``map_action_text_to_option_label`` over ``get_vqa_options`` (what its RecordWrapper does to write
    the ``choice_action`` of its datasets); the point is the subgoal's object (``current_segment``)
    projected into the front image with ``project_world_to_pixel``, as ``[y, x]``.
    """

    def __init__(self, env, task: str):
        from robomme.env_record_wrapper.OraclePlannerDemonstrationWrapper import OraclePlannerDemonstrationWrapper
        from robomme.robomme_env.utils import choice_action_mapping as cam
        from robomme.robomme_env.utils.oracle_action_matcher import map_action_text_to_option_label
        from robomme.robomme_env.utils.vqa_options import get_vqa_options

        self.cam, self.label_of, self.options_of = cam, map_action_text_to_option_label, get_vqa_options
        self.task, self.base = task, env.unwrapped
        wrapper = env
        while not isinstance(wrapper, OraclePlannerDemonstrationWrapper):
            wrapper = wrapper.env
        self.wrapper = wrapper  # builds the options with its planner and its inner env, as RoboMME does

    def _options(self):
        target = {"obj": None, "name": None, "seg_id": None}
        return self.options_of(self.wrapper.env, self.wrapper.planner, target, self.task)

    def _pixel(self, actor, camera) -> list[int] | None:
        pos = self.cam.extract_actor_position_xyz(actor)
        if pos is None:
            return None
        xy = self.cam.project_world_to_pixel(pos, *camera)
        return None if xy is None else [int(xy[1]), int(xy[0])]  # RoboMME's points are [y, x]

    def decide(self, camera) -> tuple[dict | None, dict, dict]:
        """(command, how it was chosen, candidates); camera = (intrinsic, extrinsic, image shape)."""
        options = self._options()
        text = getattr(self.base, "current_choice_label", "")
        label = self.label_of(text, options)
        segment = getattr(self.base, "current_segment", None)
        objects: list = []
        self.cam._collect_candidates(segment, objects)
        point, position = [], None
        for obj in objects:  # the first object with a pose, as RoboMME's RecordWrapper takes it
            if self.cam.extract_actor_position_xyz(obj) is not None:
                position = plain(self.cam.extract_actor_position_xyz(obj))
                point = self._pixel(obj, camera) or []
                break
        how = {
            "choice_text": text,
            "task_index": plain(getattr(self.base, "current_task_index", None)),
            "subgoal": getattr(self.base, "current_task_name", None),
            "segment": getattr(objects[0], "name", None) if objects else None,
            "segment_position": position,
        }
        candidates, names = {}, {}
        for opt in options:
            if "available" in opt:
                objs = [
                    (self._pixel(obj, camera), getattr(obj, "name", None))
                    for obj in self.cam._unique_candidates(opt["available"])
                ]
                candidates[opt["label"]] = [p for p, _ in objs if p is not None]
                names[opt["label"]] = [n for p, n in objs if p is not None]
        how["candidate_names"] = names
        command = None if label is None else {"choice": label.upper(), "point": point}
        return command, how, candidates


def make_oracle(env, task: str) -> RoboMMEOracle:
    return RoboMMEOracle(env, task)


class EpisodeEnded(Exception):
    """RoboMME ended the episode without an observation: its FailAwareWrapper caught an error
    (``obs`` None, ``info["status"] == "error"``), or a call returned no frames."""

    def __init__(self, status: str, info: dict):
        super().__init__(status)
        self.status, self.info = status, info


class SimClock:
    """RoboMME's environment with the simulator's clock in every info (``info["elapsed_steps"]``), the
    episode's end made explicit, and the commands it was sent kept.  Plain ``reset``/``step``/``close``:
    MemoryWrapper wraps it as a foreign environment."""

    def __init__(self, env):
        self.env = env
        self.obs, self.info = None, {}
        self.terminated = self.truncated = False
        self.commands: list = []
        self.frames = 0

    @property
    def status(self) -> str:
        return str(self.info.get("status", "ongoing"))

    @property
    def done(self) -> bool:
        return self.terminated or self.truncated or self.status in FINAL_STATUSES

    def _clocked(self, obs, info) -> dict:
        info = dict(info) if isinstance(info, dict) else {}
        info["elapsed_steps"] = sim_elapsed_steps(self.env)
        self.obs, self.info = obs, info
        self.frames += _frames(obs)
        return info

    def reset(self, *, seed=None, options=None):
        kwargs = {k: v for k, v in (("seed", seed), ("options", options)) if v is not None}
        obs, info = self.env.reset(**kwargs)
        self.terminated = self.truncated = False
        self.commands, self.frames = [], 0
        return obs, self._clocked(obs, info)

    def step(self, command):
        self.commands.append(plain(command))
        obs, reward, terminated, truncated, info = self.env.step(command)
        info = self._clocked(obs, info)
        self.terminated, self.truncated = flag(terminated), flag(truncated)
        if obs is None or info.get("status") == "error":
            raise EpisodeEnded("error", info)
        if not _frames(obs):
            raise EpisodeEnded("no_frames", info)
        return obs, reward, self.terminated, self.truncated, info

    def close(self):
        close = getattr(self.env, "close", None)
        if callable(close):
            close()


# ------------------------------------------------------------------------------ the agents
class OracleAgent:
    def __init__(self, clock: SimClock, oracle):
        self.clock, self.oracle = clock, oracle

    def reset(self):
        self.clock.reset()

    def act(self):
        command, _, _ = self.oracle.decide(front_camera(self.clock.obs, self.clock.info))
        return command

    def step(self, command):
        self.clock.step(command)


class NoMemoryAgent:
    """The adapter converts, the composer proposes from the converted observation alone, the adapter
    turns the proposal into RoboMME's command.  No MemoryWrapper."""

    def __init__(self, clock: SimClock, composer):
        from ..wrappers.robomme import RoboMMEAdapter

        self.clock, self.composer, self.adapter = clock, composer, RoboMMEAdapter()
        self.obs = None

    def reset(self):
        obs, info = self.clock.reset()
        self.obs, _ = self.adapter.convert(obs, info, reset=True)

    def act(self):
        return self.adapter.to_command(self.composer(self.obs))

    def step(self, command):
        obs, _, _, _, info = self.clock.step(command)
        self.obs, _ = self.adapter.convert(obs, info, reset=False)

    @property
    def instruction(self) -> str:
        return self.adapter.instruction


class MemoryAgent:
    """``MemoryWrapper(robomme_env, adapter="robomme", composer=PixelComposer(seed))``, stepped with
    ``obs["subgoal"]``."""

    def __init__(self, clock: SimClock, composer, spec):
        from ..wrappers.memory import MemoryWrapper

        self.clock = clock
        self.env = MemoryWrapper(clock, adapter="robomme", composer=composer, disable=spec.disable, access=spec.access)
        self.obs = None

    def reset(self):
        self.obs, _ = self.env.reset()

    def act(self):
        return self.obs["subgoal"]

    def step(self, subgoal):
        self.obs, *_ = self.env.step(subgoal)

    @property
    def instruction(self) -> str:
        return self.env.adapter.instruction


def check_agent(name: str):
    """The agent's spec, or ValueError for one that cannot run on RoboMME."""
    spec = parse_agent(name)
    if spec.history not in ("none", "memory"):
        raise ValueError(
            f"agent {name!r} is not available on RoboMME; accepted: {', '.join(ROBOMME_AGENTS)}, {', '.join(ABLATIONS)}"
        )
    return spec


def make_agent(name: str, clock: SimClock, task: str, seed: int):
    from ..control.pixel_composer import PixelComposer

    spec = check_agent(name)
    if spec.composer == "oracle":
        return OracleAgent(clock, make_oracle(clock.env, task))
    if spec.history == "memory":
        return MemoryAgent(clock, PixelComposer(seed), spec)
    return NoMemoryAgent(clock, PixelComposer(seed))


# ------------------------------------------------------------------------------ jobs and episodes
@dataclass(frozen=True)
class RoboMMEJob(Job):
    """One RoboMME episode for one agent (the key is our own jobs' key, executor ``"robomme"``)."""

    max_decisions: int = DEFAULT_MAX_DECISIONS


def expand_tasks(names) -> list[str]:
    """RoboMME task names, with suite names (ours, the same sixteen tasks) and ``all`` expanded."""
    from ..envs import registration  # plain data, no simulator

    unknown = [n for n in names if n != "all" and n not in registration.SUITES and n not in ROBOMME_TASKS]
    if unknown:
        raise ValueError(
            f"task {unknown[0]!r} is not a RoboMME task or suite; accepted: 'all', "
            f"{', '.join(registration.SUITES)}, {', '.join(ROBOMME_TASKS)}"
        )
    return registration.expand_tasks(names)


@dataclass(frozen=True)
class RoboMMEProtocol:
    tasks: tuple
    agents: tuple = ROBOMME_AGENTS
    seeds: tuple = DEFAULT_SEEDS
    episodes: int = 10
    split: str = "test"
    first_episode: int = 0
    max_decisions: int = DEFAULT_MAX_DECISIONS

    def __post_init__(self):
        object.__setattr__(self, "tasks", tuple(expand_tasks(self.tasks)))
        for a in self.agents:
            check_agent(a)
        if self.split not in ROBOMME_SPLIT_SIZES:
            raise ValueError(f"split {self.split!r} not known; accepted: {', '.join(ROBOMME_SPLIT_SIZES)}")
        size = ROBOMME_SPLIT_SIZES[self.split]
        if self.episodes < 1 or self.first_episode < 0 or self.first_episode + self.episodes > size:
            raise ValueError(
                f"episodes {self.first_episode}..{self.first_episode + self.episodes - 1} do not fit "
                f"RoboMME's {self.split} split ({size} episodes, 0..{size - 1})"
            )
        if not self.seeds:
            raise ValueError("seeds: give at least one policy seed")
        if self.max_decisions < 1:
            raise ValueError("max_decisions must be at least 1")

    def jobs(self) -> list[RoboMMEJob]:
        """Episode-major: every task's episode k before any task's episode k + 1, so that a run cut
        short (RoboMME's episodes take minutes) holds as many episodes of every task and agent; the
        oracle, which has no policy seed, once per episode under the first seed."""
        eps = range(self.first_episode, self.first_episode + self.episodes)
        return [
            RoboMMEJob(t, a, s, k, self.split, EXECUTOR, "clean", self.max_decisions)
            for k in eps
            for s in self.seeds
            for t in self.tasks
            for a in self.agents
            if not (a == "oracle" and s != self.seeds[0])
        ]


def _play(job: RoboMMEJob, raw_env, row: dict, trace_dir, t0: float) -> None:
    clock = SimClock(raw_env)
    agent = make_agent(job.agent, clock, job.task, job.seed)
    row["_clock"] = clock
    agent.reset()
    row["reset_seconds"] = round(time.time() - t0, 3)  # building the scene, and its conditioning video
    status = clock.status
    decisions = 0
    try:
        while not clock.done:
            if decisions >= job.max_decisions:
                status = "max_decisions"
                break
            command = agent.act()
            if command is None:  # RoboMME's subgoal has no option: nothing the oracle can send
                status = "oracle_has_no_choice"
                break
            decisions += 1
            row["decisions"] = decisions
            agent.step(command)
        else:
            status = clock.status
    except EpisodeEnded as end:
        status = end.status
        if end.status == "error":
            row["error"] = str(end.info.get("error_message", "RoboMME reported an error"))
            row["error_source"] = "robomme"
    if status == "ongoing" and clock.done:  # terminated or truncated without a final status
        status = "truncated" if clock.truncated else "terminated"
    row.update(status=status, success=status == "success", decisions=decisions)
    instruction = getattr(agent, "instruction", None)
    if instruction is None:
        goal = clock.info.get("task_goal") or [""]
        instruction = str(goal[0] if isinstance(goal, (list, tuple)) else goal)
    row["instruction"] = instruction
    if isinstance(agent, MemoryAgent):
        env = agent.env
        records = env.records[:decisions]  # the records whose subgoal was sent
        row.update(
            rewritten=sum(bool(r.get("rewritten")) for r in records),
            read=sum(bool(r.get("read")) for r in records),
            abstained=sum(bool(r.get("abstained")) for r in records),
            rewrites=[[r["proposal"], r["subgoal"]] for r in records if r.get("rewritten")],
            mechanisms=list(env.memory.predicted_mechanisms()),
            spec=env.memory.spec.summary(),
        )
        trace_dir = trace_dir or _trace_dir()
        if trace_dir:
            path = Path(trace_dir) / "robomme" / job.task / f"{job.agent}_s{job.seed}_{job.split}{job.episode}.jsonl"
            row["trace"] = str(env.export_trace(path))


def _trace_dir():
    from . import runner

    return runner._TRACE_DIR


def run_robomme_episode(job: RoboMMEJob, trace_dir: str | None = None) -> dict:
    """Run one RoboMME episode and return its result row; an exception becomes a row with status
    ``error`` (what ran before it is kept: decisions, sim steps, commands)."""
    t0 = time.time()
    row = dict(
        env="robomme",
        task=job.task,
        suite=suite_of(job.task),
        agent=job.agent,
        seed=job.seed,
        split=job.split,
        executor=job.executor,
        episode=job.episode,
        noise=job.noise,
        action_space="multi_choice",
        max_decisions=job.max_decisions,
        episode_seed=None,
        difficulty=None,
        status="error",
        success=False,
        decisions=0,
        steps=None,
        frames=None,
        seconds=None,
        reset_seconds=None,
        rewritten=None,
        read=None,
    )
    env = None
    try:
        env, seed, difficulty = make_env(job.task, job.split, job.episode)
        row.update(episode_seed=plain(seed), difficulty=plain(difficulty))
        _play(job, env, row, trace_dir, t0)
    except Exception as e:  # noqa: BLE001 - one broken episode must not lose the others
        row.update(
            status="error",
            success=False,
            error=f"{type(e).__name__}: {e}",
            error_source="harness",
            traceback=traceback.format_exc(limit=8),
        )
    finally:
        clock = row.pop("_clock", None)
        if clock is not None:
            row.update(commands=clock.commands, frames=clock.frames)
            try:
                row["steps"] = sim_elapsed_steps(clock.env)
            except Exception:  # noqa: BLE001
                pass
        if env is not None:
            try:
                env.close()
            except Exception:  # noqa: BLE001
                pass
    row["seconds"] = round(time.time() - t0, 3)
    return row


# ------------------------------------------------------------------------------ the CLI
def expand_agents(names) -> list[str]:
    out: list[str] = []
    for n in names:
        group = ROBOMME_AGENTS if n == "main" else ABLATIONS if n == "ablations" else (n,)
        out += [a for a in group if a not in out]
    return out


def run_eval(args) -> int:
    """``simplearm eval --env robomme ...``: RoboMME's episodes into a resumable results file."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")  # two cores, shared: torch must not spin on both
    from .protocol import ResultsFile, row_key
    from .report import robomme_table, success_table
    from .runner import execute, unused_ablation_keys

    if not robomme_available():
        raise SystemExit(f"simplearm eval: {NOT_INSTALLED}")
    if any(n != "clean" for n in args.noise):
        raise SystemExit("simplearm eval: --noise is not available with --env robomme (RoboMME renders its own images)")
    try:
        protocol = RoboMMEProtocol(
            tasks=tuple(args.tasks),
            agents=tuple(expand_agents(args.agents)),
            seeds=tuple(args.seeds),
            episodes=args.episodes,
            split=args.split,
            first_episode=args.first_episode,
            max_decisions=args.max_decisions,
        )
    except ValueError as e:
        raise SystemExit(f"simplearm eval: {e}") from e
    missing = [p for p in args.skip_done if not os.path.isfile(p)]
    if missing:
        raise SystemExit(f"simplearm eval: --skip-done: no such results file: {', '.join(missing)}")
    jobs = protocol.jobs()
    n = len(jobs)
    print(
        f"RoboMME: {len(protocol.tasks)} tasks x {len(protocol.agents)} agents x {len(protocol.seeds)} seeds "
        f"(oracle: one) x {protocol.episodes} episodes ({protocol.split} split, multi_choice, at most "
        f"{protocol.max_decisions} decisions) = {n} episodes -> {args.out}"
    )
    if protocol.split == "test":
        print("the test split is for the final table; develop on train or val")
    t0 = time.time()
    rows = execute(
        protocol,
        args.out,
        workers=args.workers,
        ray_address=args.ray_address,
        trace_dir=args.traces,
        progress=not args.quiet,
        log=print,
        done_elsewhere=args.skip_done,
        run_unused_ablations=args.run_unused_ablations,
        episode_fn=run_robomme_episode,
    )
    left = [j for j in jobs if j.key not in {row_key(r) for r in rows}]
    other = [r for p in args.skip_done for r in ResultsFile(p).rows()]
    elsewhere = {row_key(r) for r in other} & {j.key for j in left}
    unused = (
        set()
        if args.run_unused_ablations
        else unused_ablation_keys([j for j in left if j.key not in elsewhere], rows + other)
    )
    print(
        f"{len(rows)}/{n} episodes recorded in {args.out}"
        + (f", {len(elsewhere)} in --skip-done files" if elsewhere else "")
        + (f", {len(unused)} unused-mechanism ablations not run" if unused else "")
        + f" ({time.time() - t0:.0f} s this run)"
    )
    if rows:
        print(robomme_table(rows))
        print(success_table(rows))
    return 0 if len(rows) + len(elsewhere) + len(unused) == n else 1
