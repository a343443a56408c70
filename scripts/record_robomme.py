"""Record real RoboMME episodes, driven by RoboMME's own oracle in its ``multi_choice`` action space.

    .venv-robomme/bin/python scripts/record_robomme.py --tasks all --split val --episodes 0 1 2

Runs in the RoboMME venv (``bash scripts/setup_robomme.sh ROBOMME_SRC``). Each episode goes to
``OUT/<split>/<Task>/ep<k>/``:

* ``frames.npz``: every frame RoboMME returned (reset's conditioning video included), stacked:
  ``front_rgb``, ``front_depth`` (int16, as RoboMME gives it), ``eef_state``, ``gripper_state``,
  ``joint_state``, ``front_camera_extrinsic``, the wrist camera, and ``step_of_frame``: which call
  returned the frame (0: reset, k: k-th step). The wrist camera at every frame (``--wrist full``:
  ``wrist_rgb``, ``wrist_depth``, ``wrist_camera_extrinsic``) nearly doubles the file (PickXtimes ep0:
  164 MB against 92 MB), so by default only each call's last frame is kept (``wrist_*_last``, one row
  per call).
* ``steps.jsonl``: one line per call (reset first): the command sent (null at reset), how many frames
  came back, RoboMME's info (every entry that JSON can hold; tensors and arrays as lists), the
  simulator's elapsed steps read from ``env.unwrapped.elapsed_steps`` after the call
  (``sim_elapsed_steps``), terminated/truncated, how the oracle chose the next command (``oracle``)
  and where each choice's candidate objects are in the front image (``candidates``, [y, x]).
* ``complete``: written last (JSON summary); an episode folder that has it is skipped on a rerun.
  While a process records an episode, ``ep<k>.lock`` names it, so that concurrent runs share the work.

The oracle is RoboMME's: after each call, the task's current subgoal (``current_choice_label`` of
``env.unwrapped``, set by RoboMME's sequential subgoal check) is mapped to its option label with RoboMME's
``map_action_text_to_option_label`` over ``get_vqa_options`` (what its RecordWrapper does to write the
``choice_action`` of its datasets), and the point is the subgoal's object (``current_segment``)
projected into the front image with RoboMME's ``project_world_to_pixel``, as [y, x].
``--max-steps`` caps the multi_choice steps (calls) of an episode. Never record ``test`` here.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # two cores, shared: torch must not spin on both

import numpy as np  # noqa: E402

from simplearm_gym.eval.robomme_live import ROBOMME_TASKS as TASKS  # noqa: E402
from simplearm_gym.eval.robomme_live import RoboMMEOracle, flag, front_camera, make_env, plain, sim_elapsed_steps  # noqa: E402

#: RoboMME observation list -> frames.npz array
OBS_KEYS = {
    "front_rgb_list": "front_rgb",
    "front_depth_list": "front_depth",
    "eef_state_list": "eef_state",
    "gripper_state_list": "gripper_state",
    "joint_state_list": "joint_state",
    "front_camera_extrinsic_list": "front_camera_extrinsic",
    "wrist_rgb_list": "wrist_rgb",
    "wrist_depth_list": "wrist_depth",
    "wrist_camera_extrinsic_list": "wrist_camera_extrinsic",
}
WRIST = ("wrist_rgb", "wrist_depth", "wrist_camera_extrinsic")
COMPLETE = "complete"


def log(msg: str) -> None:
    print(f"[record-robomme] {msg}", flush=True)


def plain_info(info: dict) -> tuple[dict, dict]:
    """The info entries JSON can hold (tensors and arrays as lists), and the type of each one left out."""
    out, skipped = {}, {}
    for key, value in (info or {}).items():
        if hasattr(value, "detach") or isinstance(
            value, (np.ndarray, np.generic, dict, list, tuple, bool, int, float, str, type(None))
        ):
            out[key] = plain(value)
        else:
            skipped[key] = type(value).__name__
    return out, skipped


def record_episode(task: str, split: str, episode: int, folder: Path, max_steps: int, wrist: str) -> dict:
    t0 = time.time()
    env, seed, difficulty = make_env(task, split, episode)
    frames = {name: [] for name in OBS_KEYS.values()}
    last = {name: [] for name in WRIST}
    step_of_frame: list[int] = []
    lines = []
    oracle = RoboMMEOracle(env, task)
    command, terminated, truncated, status = None, False, False, "ongoing"
    try:
        call, ret = 0, env.reset()
        while True:
            t_call = time.time()
            if call == 0:
                obs, info = ret
            else:
                obs, _reward, terminated, truncated, info = env.step(command)
                terminated, truncated = flag(terminated), flag(truncated)
            n = len(obs["front_rgb_list"]) if obs else 0
            for key, name in OBS_KEYS.items():
                values = (obs or {}).get(key, [])
                frames[name] += [np.asarray(v) for v in values]
                if name in last and (values or last[name]):  # a call without frames repeats the previous
                    last[name].append(np.asarray(values[-1]) if values else last[name][-1])
            step_of_frame += [call] * n
            status = str((info or {}).get("status", "unknown"))
            line = {"call": call, "command": command if call else None, "frames": n}
            line["info"], skipped = plain_info(info)
            if skipped:
                line["info_skipped"] = skipped
            line.update(
                sim_elapsed_steps=sim_elapsed_steps(env),
                sim_elapsed_steps_from="env.unwrapped.elapsed_steps",
                terminated=terminated,
                truncated=truncated,
                seconds=round(time.time() - t_call, 2),
            )
            done = terminated or truncated or status in ("success", "fail", "timeout", "error") or n == 0
            if not done and call >= max_steps:
                status, done = "max_steps", True
            command = None
            if not done:
                command, line["oracle"], line["candidates"] = oracle.decide(front_camera(obs, info))
                if command is None:  # RoboMME's subgoal has no option: nothing the oracle can send
                    status, done = "oracle_has_no_choice", True
            lines.append(line)
            if done:
                break
            call += 1
    finally:
        env.close()

    tmp = folder.with_name(f"{folder.name}.partial-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    arrays = {name: np.stack(v) for name, v in frames.items() if v and not (wrist == "last" and name in WRIST)}
    if wrist == "last":
        for name, rows in last.items():
            if rows:
                arrays[f"{name}_last"] = np.stack(rows)
    arrays["step_of_frame"] = np.asarray(step_of_frame, dtype=np.int32)
    np.savez_compressed(tmp / "frames.npz", **arrays)
    with open(tmp / "steps.jsonl", "w") as fh:
        for line in lines:
            fh.write(json.dumps(line) + "\n")
    seconds = time.time() - t0
    summary = {
        "task": task,
        "split": split,
        "episode": episode,
        "seed": seed,
        "difficulty": difficulty,
        "status": status,
        "calls": len(lines),
        "frames": len(step_of_frame),
        "wrist": wrist,
        "sim_elapsed_steps": lines[-1]["sim_elapsed_steps"] if lines else None,
        "seconds": round(seconds, 1),
        "mb": round(sum(p.stat().st_size for p in tmp.iterdir()) / 1e6, 2),
    }
    (tmp / COMPLETE).write_text(json.dumps(summary) + "\n")
    shutil.rmtree(folder, ignore_errors=True)
    os.replace(tmp, folder)
    return summary


def _lock(folder: Path) -> Path:
    return folder.with_name(f"{folder.name}.lock")


def claim(folder: Path) -> int:
    """Claim an episode for this process; return the pid of a live process that holds it already, or 0."""
    lock = _lock(folder)
    lock.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                owner = int(lock.read_text() or 0)
                os.kill(owner, 0)  # alive? (PermissionError: alive, someone else's)
                return owner
            except PermissionError:
                return owner
            except (ValueError, ProcessLookupError, FileNotFoundError):
                lock.unlink(missing_ok=True)  # left by a process that died: take it over
                continue
        with os.fdopen(fd, "w") as fh:
            fh.write(str(os.getpid()))
        return 0
    return -1


def release(folder: Path) -> None:
    lock = _lock(folder)
    try:
        if int(lock.read_text() or 0) == os.getpid():
            lock.unlink()
    except (ValueError, FileNotFoundError):
        pass


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=["all"], help="task names, or all (the sixteen)")
    ap.add_argument("--split", choices=("train", "val", "test"), default="val")
    ap.add_argument("--allow-test", action="store_true", help="needed to record the test split (never for development)")
    ap.add_argument("--episodes", nargs="+", type=int, default=[0])
    ap.add_argument("--out", default="data/robomme")
    ap.add_argument("--max-steps", type=int, default=60, help="most multi_choice steps (oracle commands) per episode")
    ap.add_argument(
        "--wrist",
        choices=("full", "last"),
        default="last",
        help="wrist camera at every frame, or only at each call's last frame",
    )
    a = ap.parse_args()
    if a.split == "test" and not a.allow_test:
        ap.error("refusing to record the test split (pass --allow-test if you really mean it)")
    tasks = list(TASKS) if a.tasks == ["all"] else a.tasks
    unknown = sorted(set(tasks) - set(TASKS))
    if unknown:
        ap.error(f"unknown tasks {unknown}; choose from {', '.join(TASKS)} or all")

    # our compatibility module, explicitly (the venv's .pth hook does the same when robomme is imported)
    from simplearm_gym import robomme_compat

    robomme_compat.install()
    # episode-major: one episode of every task before the next episode of any
    for episode in a.episodes:
        for task in tasks:
            folder = Path(a.out) / a.split / task / f"ep{episode}"
            if (folder / COMPLETE).exists():
                log(f"{task} ep{episode}: already recorded, skipped")
                continue
            owner = claim(folder)
            if owner:
                log(f"{task} ep{episode}: being recorded by process {owner}, skipped")
                continue
            t0 = time.time()
            try:
                s = record_episode(task, a.split, episode, folder, a.max_steps, a.wrist)
            except Exception as exc:  # noqa: BLE001 - one task's failure must not stop the others
                log(f"{task} ep{episode} crashed after {time.time() - t0:.0f}s: {type(exc).__name__}: {exc}")
                continue
            finally:
                release(folder)
            log(
                f"{task} ep{episode} {s['status']} frames={s['frames']} calls={s['calls']} "
                f"sim_steps={s['sim_elapsed_steps']} {s['seconds']:.0f}s {s['mb']:.1f}MB"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
