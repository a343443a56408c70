"""The offline RoboMME replay: recordings load back into RoboMME's format, decisions are scored
against the oracle's commands, and the wrong alternatives differ only where history decides."""

import json

import numpy as np
import pytest

from simplearm_gym.eval import robomme_replay as rr

K = np.array([[100.0, 0, 16], [0, 100.0, 16], [0, 0, 1]])
E = np.hstack([np.eye(3), [[0.0], [0.0], [1.0]]])
SWAP = [
    {"label": "a", "action": "press the first button", "need_parameter": False},
    {"label": "b", "action": "press the second button", "need_parameter": False},
    {"label": "c", "action": "pick up the container", "need_parameter": True},
    {"label": "d", "action": "put down the container", "need_parameter": False},
]


def write_recording(
    root, task="ButtonUnmaskSwap", commands=({"choice": "A", "point": []}, {"choice": "C", "point": [10, 20]})
):
    folder = root / "val" / task / "ep0"
    folder.mkdir(parents=True)
    n_calls = len(commands) + 1
    frames = [1] + [2] * len(commands)
    total = sum(frames)
    np.savez_compressed(
        folder / "frames.npz",
        front_rgb=np.zeros((total, 32, 32, 3), np.uint8),
        front_depth=np.full((total, 32, 32, 1), 1000, np.int16),
        eef_state=np.zeros((total, 6)),
        gripper_state=np.full((total, 2), 0.04, np.float32),
        front_camera_extrinsic=np.repeat(E[None], total, 0).astype(np.float32),
        step_of_frame=np.repeat(np.arange(n_calls), frames).astype(np.int32),
    )
    lines = []
    for k in range(n_calls):
        lines.append(
            {
                "call": k,
                "command": commands[k - 1] if k else None,
                "frames": frames[k],
                "info": {
                    "task_goal": [
                        "press the first button, then the second, then pick up the container that hides the red cube"
                    ],
                    "available_multi_choices": SWAP,
                    "front_camera_intrinsic": K.tolist(),
                    "status": "ongoing" if k < n_calls - 1 else "success",
                    "grounded_subgoal_online": "the oracle's text",
                },
                "sim_elapsed_steps": 10 * k,
                "candidates": {"c": [[10, 20], [10, 5]]},
                "oracle": {"candidate_names": {"c": ["container_0", "container_1"]}},
                "terminated": k == n_calls - 1,
            }
        )
    (folder / "steps.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))
    (folder / rr.COMPLETE).write_text("{}\n")
    return folder


def test_a_recording_loads_back_as_robomme_calls(tmp_path):
    folder = write_recording(tmp_path)
    assert rr.recording_folders(tmp_path) == [folder]
    rec = rr.load_recording(folder)
    assert (rec.task, rec.episode, rec.decisions, rec.status) == ("ButtonUnmaskSwap", 0, 2, "success")
    assert [len(c.obs["front_rgb_list"]) for c in rec.calls] == [1, 2, 2]
    assert [c.info["elapsed_steps"] for c in rec.calls] == [0, 10, 20]
    # the oracle's subgoal texts never reach the replayed info
    assert all("grounded_subgoal_online" not in c.info for c in rec.calls)
    assert rec.calls[1].candidates == {"c": [(10, 20), (10, 5)]}


def test_commands_are_the_same_when_they_pick_the_same_candidate(tmp_path):
    call = rr.load_recording(write_recording(tmp_path)).calls[1]
    assert rr.same_command({"choice": "C", "point": [11, 18]}, {"choice": "c", "point": [10, 20]}, call)
    assert not rr.same_command({"choice": "C", "point": [10, 6]}, {"choice": "C", "point": [10, 20]}, call)
    assert rr.same_command({"choice": "A"}, {"choice": "A", "point": []}, call)
    assert not rr.same_command({"choice": "B"}, {"choice": "A"}, call)
    assert not rr.same_command(None, {"choice": "A"}, call)


def test_wrong_alternatives_change_only_what_history_decides(tmp_path):
    call = rr.load_recording(write_recording(tmp_path)).calls[1]
    rng = np.random.default_rng(0)
    assert rr.wrong_alternative("ButtonUnmaskSwap", call, {"choice": "A"}, rng) == {"choice": "B"}
    assert rr.wrong_alternative("ButtonUnmaskSwap", call, {"choice": "C", "point": [10, 20]}, rng) == {
        "choice": "C",
        "point": [10, 5],
    }
    assert rr.wrong_alternative("ButtonUnmaskSwap", call, {"choice": "D"}, rng) is None


def test_replay_scores_the_memory_against_the_oracle(tmp_path):
    rec = rr.load_recording(write_recording(tmp_path))
    for proposer in ("oracle", "blind"):
        decisions = rr.replay(rec, proposer)
        assert [d.oracle["choice"] for d in decisions] == ["A", "C"]
        assert all(d.history for d in decisions)
        assert all(d.proposal_right == (proposer == "oracle") for d in decisions)
        row = rr.summarize(decisions)["ButtonUnmaskSwap"]
        assert row["decisions"] == 2 and row["to_set_right"] == (2 if proposer == "blind" else 0)
        assert row["set_right"] + row["overturned"] <= 2
    with pytest.raises(ValueError, match="accepted: 'blind', 'oracle'"):
        rr.replay(rec, "random")


def test_an_object_of_an_order_free_set_is_no_wrong_alternative(tmp_path):
    """PickHighlight asks for every highlighted cube, in any order: another highlighted cube is as
    right as the oracle's, so it is neither a wrong alternative nor a miss when the memory picks it."""
    call = rr.load_recording(write_recording(tmp_path)).calls[1]
    assert rr.object_of({"choice": "C", "point": [10, 6]}, call) == "container_1"
    assert rr.object_of({"choice": "A", "point": []}, call) is None
    assert rr.action_of({"choice": "C"}, call) == "pick up the container"
    oracle = {"choice": "C", "point": [10, 20]}
    rng = np.random.default_rng(0)
    assert rr.wrong_alternative("ButtonUnmask", call, oracle, rng) == {"choice": "C", "point": [10, 5]}
    both_right = lambda c: rr.object_of(c, call) in ("container_0", "container_1")  # noqa: E731
    assert rr.wrong_alternative("ButtonUnmask", call, oracle, rng, also_right=both_right) is None


def test_an_order_free_pick_is_right_while_the_oracle_still_takes_that_object(tmp_path):
    first, second = {"choice": "C", "point": [10, 20]}, {"choice": "C", "point": [10, 5]}
    calls = rr.load_recording(write_recording(tmp_path, commands=(first, second))).calls
    free = rr.HistoryRule(order_free=("pick up the container",))
    later = rr.taken_later(calls, free)
    assert later[0] == {("pick up the container", "container_0"), ("pick up the container", "container_1")}
    assert later[1] == {("pick up the container", "container_1")} and later[2] == set()
    # at the first pick the other container is as right as the oracle's; not once the oracle took it
    assert rr.is_right(second, first, calls[0], free, later[0])
    assert not rr.is_right(second, first, calls[0], rr.HistoryRule(), rr.taken_later(calls, rr.HistoryRule())[0])
    assert not rr.is_right(first, second, calls[1], free, later[1])
    assert rr.is_right(second, second, calls[1], free, later[1])
