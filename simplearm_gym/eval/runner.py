"""Running a protocol's episodes: in this process, in local worker processes, or as Ray tasks.

Each episode is independent and fully determined by its job (task, agent, policy seed, episode of
the split, executor), so every backend gives the same per-episode outcome; only the order in which
results arrive differs.  Results are appended to the results file as they arrive.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections import deque
import time
from pathlib import Path
from typing import Callable, Iterable, Iterator

from .agents import parse_agent
from .protocol import Job, Protocol, ResultsFile, pending, row_key, suite_of

#: Task environments a worker keeps open, shared by the agents that need the same one (the
#: wrappers that hold an agent's state are made fresh for every episode).  Jobs come task-major,
#: so another task's environments are closed when a job of a new task arrives.
_ENVS: dict = {}
_TRACE_DIR: str | None = None


def _env_for(job: Job):
    from .agents import base_env_key, make_base_env, wrap_agent

    spec = parse_agent(job.agent)
    key = base_env_key(job.task, spec, executor=job.executor, split=job.split)
    base = _ENVS.get(key)
    if base is None:
        for old in [k for k in _ENVS if k[0] != job.task]:
            _ENVS.pop(old).close()
        base = _ENVS[key] = make_base_env(job.task, spec, executor=job.executor, split=job.split)
    base.unwrapped.composer_seed = job.seed
    return wrap_agent(base, spec, noise=job.noise)


def run_episode(job: Job, trace_dir: str | None = None) -> dict:
    """Run one episode and return its result row (this is evaluation code: it reads the oracle's
    entry of the info for the failure reason and the memory's accuracy; the agents do not).

    An exception inside the episode does not stop the run: the row records status ``error`` and
    the exception (it counts as a failure), and the environment is rebuilt for the next job."""
    t0 = time.time()
    try:
        return _run_episode(job, trace_dir)
    except Exception as e:  # noqa: BLE001 - one broken episode must not lose the others
        import traceback

        for key in [k for k in _ENVS if k[0] == job.task]:  # its state is unknown now: rebuild
            try:
                _ENVS.pop(key).close()
            except Exception:  # noqa: BLE001
                pass
        return dict(
            task=job.task,
            suite=suite_of(job.task),
            agent=job.agent,
            seed=job.seed,
            split=job.split,
            executor=job.executor,
            episode=job.episode,
            noise=job.noise,
            status="error",
            success=False,
            error=f"{type(e).__name__}: {e}",
            traceback=traceback.format_exc(limit=6),
            seconds=round(time.time() - t0, 3),
            decisions=None,
            steps=None,
        )


def _run_episode(job: Job, trace_dir: str | None) -> dict:
    from ..memory.spec import compile_instruction
    from .accuracy import AccuracyMeter

    spec = parse_agent(job.agent)
    env = _env_for(job)
    t0 = time.time()
    obs, info = env.reset(options={"episode": job.episode})
    meter = AccuracyMeter(job.task)
    meter.update(info)
    done = False
    errors = 0
    while not done:
        obs, _, terminated, truncated, info = env.step(obs["subgoal"])
        meter.update(info)
        errors += bool(info.get("execution_error"))
        done = terminated or truncated
    trace = None
    trace_dir = trace_dir or _TRACE_DIR
    if spec.uses_memory and trace_dir:
        path = Path(trace_dir) / job.task / f"{job.agent}_s{job.seed}_{job.split}{job.episode}.jsonl"
        trace = str(env.export_trace(path))
    spec_summary = compile_instruction(str(obs["instruction"])).summary()
    row = dict(
        task=job.task,
        suite=suite_of(job.task),
        agent=job.agent,
        seed=job.seed,
        split=job.split,
        executor=job.executor,
        episode=job.episode,
        noise=job.noise,
        episode_seed=info["episode_seed"],
        difficulty=info["difficulty"],
        status=info["status"],
        success=info["status"] == "success",
        decisions=info["decisions"],
        steps=info["elapsed_steps"],
        seconds=round(time.time() - t0, 3),
        execution_errors=errors,
        fail_reason=info["oracle"]["fail_reason"],
        required_state=env.unwrapped.task_cls.memory,
        spec=spec_summary,
        trace=trace,
        render_device=_render_device(env),
    )
    if spec.uses_memory:
        row.update(meter.summary())
        row["mechanisms"] = list(env.memory.predicted_mechanisms())
    else:
        row.update(decisive_reads=None, correct_reads=None, memory_accurate=None)
    return row


def _render_device(env) -> str:
    """Where the frames were rendered ("cpu" or "cuda"): the memoryless composer's draw is seeded
    by the image's bytes, so guesses, and so outcomes, may differ between the two renderers."""
    try:
        return str(env.unwrapped.task.backend.render_device.name)
    except AttributeError:
        return "unknown"


def _worker_init(trace_dir):
    global _TRACE_DIR
    _TRACE_DIR = trace_dir
    try:  # one simulation per core: torch's own threads only contend with the other workers
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass


def _local(jobs: list[Job], workers: int, trace_dir, fn: Callable[[Job], dict] = run_episode) -> Iterator[dict]:
    if workers <= 1:
        _worker_init(trace_dir)
        for job in jobs:
            yield fn(job)
        return
    with mp.get_context("spawn").Pool(workers, initializer=_worker_init, initargs=(trace_dir,)) as pool:
        yield from pool.imap_unordered(fn, jobs)


def _ray(
    jobs: list[Job], address: str, workers: int, trace_dir, fn: Callable[[Job], dict] = run_episode
) -> Iterator[dict]:
    try:
        import ray
    except ImportError as e:
        raise RuntimeError("the Ray backend needs ray: pip install 'simplearm-gym[ray]'") from e
    started = not ray.is_initialized()
    if started:
        kwargs = {"address": None if address == "local" else address, "log_to_driver": False}
        if address == "local":
            kwargs["num_cpus"] = workers
        ray.init(**kwargs)
    remote = ray.remote(num_cpus=1)(_ray_episode)
    in_flight, queue = [], deque(jobs)
    limit = max(1, int(ray.cluster_resources().get("CPU", workers))) * 2
    try:
        while queue or in_flight:
            while queue and len(in_flight) < limit:
                in_flight.append(remote.remote(queue.popleft(), trace_dir, fn))
            ready, in_flight = ray.wait(in_flight, num_returns=1)
            for ref in ready:
                yield ray.get(ref)
    finally:
        if started:
            ray.shutdown()


def _ray_episode(job: Job, trace_dir, fn: Callable[[Job], dict] = run_episode):
    _worker_init(trace_dir)
    return fn(job)


def unused_ablation_keys(jobs: list[Job], rows: list[dict]) -> set:
    """Keys of the ablation jobs (``memory-no-<m>``) whose episode the memory has run without
    using mechanism ``m`` (its row's ``mechanisms``): running them would repeat the memory's run."""
    memory = {
        row_key(r)[:1] + row_key(r)[2:]: r
        for r in rows
        if r.get("agent") == "memory" and r.get("status") != "error" and r.get("mechanisms") is not None
    }
    out = set()
    for j in jobs:
        if not j.agent.startswith("memory-no-"):
            continue
        r = memory.get(j.key[:1] + j.key[2:])
        if r is not None and j.agent[len("memory-no-") :] not in r["mechanisms"]:
            out.add(j.key)
    return out


def execute(
    protocol: Protocol,
    out: str | os.PathLike,
    *,
    workers: int = 1,
    ray_address: str | None = None,
    trace_dir: str | None = None,
    progress: bool = True,
    on_result: Callable[[dict], None] | None = None,
    log: Callable[[str], None] | None = None,
    done_elsewhere: Iterable[str | os.PathLike] = (),
    run_unused_ablations: bool = False,
    episode_fn: Callable[[Job], dict] = run_episode,
) -> list[dict]:
    """Run the protocol's missing episodes, appending each result to ``out`` as it finishes; returns
    the rows of the protocol's episodes (those already in ``out`` included).

    ``done_elsewhere``: other results files (another machine's, say) whose episodes count as done
    and are not run again; their rows are not copied into ``out``.

    An ablation that switches off a mechanism the episode's specification does not use is the
    memory itself, computation for computation (tested), so it is not run where the memory's row
    for that episode says so, unless ``run_unused_ablations``.

    ``episode_fn``: what runs one job (a module-level function, for the worker processes):
    :func:`run_episode` for our tasks, :func:`~simplearm_gym.eval.robomme_live.run_robomme_episode`
    for RoboMME's (``protocol`` is then a :class:`~simplearm_gym.eval.robomme_live.RoboMMEProtocol`)."""
    results = ResultsFile(out)
    all_jobs = protocol.jobs()
    todo = pending(all_jobs, results)
    elsewhere = set().union(*(ResultsFile(p).done_keys() for p in done_elsewhere)) if done_elsewhere else set()
    if elsewhere:
        before = len(todo)
        todo = [j for j in todo if j.key not in elsewhere]
        if log:
            log(f"{before - len(todo)} episodes are already in {', '.join(map(str, done_elsewhere))}")
    if not run_unused_ablations:
        known = results.rows() + [r for p in done_elsewhere for r in ResultsFile(p).rows()]
        unused = unused_ablation_keys(todo, known)
        if unused:
            todo = [j for j in todo if j.key not in unused]
            if log:
                log(
                    f"{len(unused)} ablation episodes not run: the mechanism they switch off is unused there "
                    "(the memory's own rows; --run-unused-ablations runs them)"
                )
    wanted = {j.key for j in all_jobs}
    rows = [r for r in results.rows() if row_key(r) in wanted]
    if log and rows:
        log(f"resuming {out}: {len(rows)} of {len(all_jobs)} episodes already done, {len(todo)} to run")
    stream: Iterable[dict]
    if not todo:
        stream = []
    elif ray_address:
        stream = _ray(todo, ray_address, workers, trace_dir, episode_fn)
    else:
        stream = _local(todo, workers, trace_dir, episode_fn)
    bar = None
    if progress and todo:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(todo), unit="episode", dynamic_ncols=True)
    ok = 0
    with results.open() as sink:
        for row in stream:
            sink.append(row)
            rows.append(row)
            ok += row["success"]
            if on_result:
                on_result(row)
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(f"successes {ok}/{bar.n}")
    if bar is not None:
        bar.close()
    return rows
