"""The memory on recorded episodes of every task, with no simulator (fixtures: ``tests/episodes.py``).

Each file is what the memory saw on the first val episode of one task; replaying it must give the
answers the memory gave live, decision by decision: the subgoal it emitted, whether it read and
rewrote, and its state.  A change to perception, events or modules that alters any of them shows
here, in the default tier, without rendering a frame.
"""

from __future__ import annotations

import json

import pytest

from tests.episodes import ANSWERS, FOLDER, answers

TABLE = json.loads(ANSWERS.read_text()) if ANSWERS.exists() else {}


def test_every_task_has_a_recorded_episode():
    from simplearm_gym.envs.registration import expand_tasks

    assert sorted(TABLE) == sorted(expand_tasks(["all", "extra"]))
    assert all((FOLDER / f"{task}.npz").exists() for task in TABLE)


@pytest.mark.parametrize("task", sorted(TABLE))
def test_replay_gives_the_live_answers(task):
    from simplearm_gym.memory.episode import replay_records

    memory, records = replay_records(FOLDER / f"{task}.npz")
    live = TABLE[task]["answers"]
    replayed = json.loads(json.dumps(answers(records)))
    assert len(replayed) == len(live)
    for i, (got, want) in enumerate(zip(replayed, live)):
        assert got == want, f"{task} decision {i}: replay {got} against live {want}"
    assert memory.modules, f"{task}: the instruction built no memory module"


def test_the_answers_include_rewrites_of_history_dependent_proposals():
    """The fixtures would test little if the memory never had to act on them."""
    rewritten = {task for task, t in TABLE.items() if any(a["rewritten"] for a in t["answers"])}
    assert len(rewritten) >= 12, sorted(set(TABLE) - rewritten)


@pytest.mark.parametrize("task", ["ButtonUnmaskSwap", "InsertPeg", "StopCube", "VideoPlaceOrder"])
def test_the_detector_gives_the_blobs_of_detect_on_every_frame(task):
    """Measurements carried from frame to frame (``Detector``) are those measured afresh, field for field."""
    import numpy as np

    from simplearm_gym.memory.episode import load_episode
    from simplearm_gym.memory.perception import Camera, Detector, _beside_fingers, detect

    steps = load_episode(FOLDER / f"{task}.npz")
    camera = Camera(steps[0]["obs"]["front_intrinsic"], steps[0]["obs"]["front_extrinsic"])
    kinds = ("block", "button", "container", "cube", "flash", "peg", "target")
    detector = Detector()
    for step in steps:
        for frame in [*step["frames"], step["obs"]]:
            hand = np.asarray(frame["ee_pose"], dtype=np.float64)[:3]
            fresh = detect(frame["front_rgb"], frame["front_depth"], camera, kinds, exclude=hand)
            carried = detector(frame["front_rgb"], frame["front_depth"], camera, kinds, exclude=hand)
            assert len(carried) == len(fresh)
            for a, b in zip(fresh, carried):
                assert (a.kind, a.color, a.centroid, a.bbox, a.area, a.top, a.extent, a.middle) == (
                    b.kind,
                    b.color,
                    b.centroid,
                    b.bbox,
                    b.area,
                    b.top,
                    b.extent,
                    b.middle,
                )
                assert np.array_equal(a.position, b.position) and np.array_equal(a.anchor, b.anchor)
                if _beside_fingers(a, hand):
                    assert a.occluded == b.occluded
    assert detector.reused > detector.measured, "nothing was carried over: the test shows nothing"


def test_the_episode_format_keeps_every_value_bit_for_bit(tmp_path):
    import numpy as np

    from simplearm_gym.memory.episode import load_episode, save_episode

    depth = np.full((2, 3, 1), 0.5, np.float32)
    depth[0, 0, 0] = -0.0
    frames = [
        {
            "front_depth": depth,
            "front_rgb": np.full((2, 3, 3), k, np.uint8),
            "elapsed_steps": k,
            "mixed": np.zeros(2) if k else 3.5,
        }
        for k in range(3)
    ]
    steps = [{"obs": {"instruction": "press the button"}, "frames": frames, "proposal": "wait", "executed": None}]
    back = load_episode(save_episode(tmp_path / "e.npz", steps))[0]["frames"]
    assert back[0]["front_depth"].view(np.uint32)[0, 0, 0] == np.float32(-0.0).view(np.uint32)
    assert all(np.array_equal(b["front_rgb"], f["front_rgb"]) for b, f in zip(back, frames))
    assert back[0]["mixed"] == 3.5 and isinstance(back[0]["mixed"], float) and back[1]["mixed"].shape == (2,)
    with pytest.raises(TypeError, match="'broken' holds"):
        save_episode(
            tmp_path / "x.npz", [{"obs": {"broken": [None, 1]}, "frames": [], "proposal": "wait", "executed": None}]
        )
