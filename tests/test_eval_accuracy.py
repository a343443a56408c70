"""Scoring the memory against the oracle at decisive reads (evaluation code: it may read the oracle)."""

import numpy as np
import pytest

from simplearm_gym.eval.accuracy import AccuracyMeter, score_read
from simplearm_gym.wrappers.noise import ImageNoise, parse_noise

BUS_ORACLE = {
    "buttons_pressed": ["a", "b"],
    "bindings": {"red": "container_0", "blue": "container_1"},
    "container_positions": {"container_0": [0.10, -0.02], "container_1": [0.13, 0.15], "container_2": [0.04, 0.10]},
}


def bus_read(binding, tracks, picks_done=0, pressed=2):
    return {
        "read": True,
        "subgoal": "pick up the container at <1, 2> that hides the red cube",
        "state": {"buttons_pressed": pressed, "binding": binding, "tracks": tracks, "picks_done": picks_done},
    }


def test_binding_is_scored_for_the_colour_due_now():
    good = bus_read({"red": 0, "blue": 1}, {"0": [0.11, -0.02], "1": [0.13, 0.14]})
    assert score_read("ButtonUnmaskSwap", good, BUS_ORACLE) is True
    swapped = bus_read({"red": 1, "blue": 0}, {"0": [0.11, -0.02], "1": [0.13, 0.14]})
    assert score_read("ButtonUnmaskSwap", swapped, BUS_ORACLE) is False
    # after the red pick, only blue's cover matters; red's lifted container may have moved anywhere
    later = bus_read({"red": 0, "blue": 1}, {"0": [0.30, 0.30], "1": [0.13, 0.14]}, picks_done=1)
    assert score_read("ButtonUnmaskSwap", later, BUS_ORACLE) is True
    assert (
        score_read("ButtonUnmaskSwap", bus_read({"red": 0, "blue": 1}, {"0": [0.11, -0.02]}, pressed=1), BUS_ORACLE)
        is False
    )  # the press count is part of the decision
    not_decisive = {**good, "subgoal": "press the first button at <3, 4>"}
    assert score_read("ButtonUnmaskSwap", not_decisive, BUS_ORACLE) is None


def test_counting_comparators_score_tally_cycles_and_timing():
    cycles = {
        "read": True,
        "subgoal": "pick up the red cube at <1, 2> for the third time",
        "state": {"placements": 2, "target": 4},
    }
    assert score_read("PickXtimes", cycles, {"subgoal_verb": "pick", "placements_done": 2}) is True
    assert score_read("PickXtimes", cycles, {"subgoal_verb": "press", "placements_done": 3}) is False
    assert score_read("PickXtimes", cycles, {"subgoal_verb": "place", "placements_done": 2}) is None
    tally = {
        "read": True,
        "subgoal": "pick up the second red cube at <1, 2>",
        "state": {"tally": {"red": 1, "blue": 0}, "quota": {"red": 2, "blue": 1}},
    }
    bin_oracle = {"subgoal_verb": "pick", "tally": {"red": 1, "blue": 0, "green": 0}, "quota": {"red": 2, "blue": 1}}
    assert score_read("BinFill", tally, bin_oracle) is True
    assert score_read("BinFill", tally, {**bin_oracle, "tally": {"red": 1, "blue": 1, "green": 0}}) is False
    timed = {
        "read": True,
        "subgoal": "press the button at <60, 90> to stop the cube on the target at step 180",
        "state": {"visits": 1, "target": 2, "next_visit_step": 180.4},
    }
    stop = {"visits_done": 1, "press_window": [172.0, 188.0]}
    assert score_read("StopCube", timed, stop) is True
    assert score_read("StopCube", {**timed, "subgoal": timed["subgoal"].replace("180", "190")}, stop) is False
    assert score_read("StopCube", timed, {**stop, "visits_done": 2}) is False
    assert score_read("StopCube", {**timed, "subgoal": "remain static"}, stop) is None


def test_count_and_route_comparators():
    swing = {"read": True, "subgoal": "x", "state": {"swings": 2, "sides_reached": ["right", "left"] * 2}}
    oracle = {"subgoal_verb": "move_to", "swings_done": 2, "zone_entries": 4}
    assert score_read("SwingXtimes", swing, oracle) is True
    assert score_read("SwingXtimes", swing, {**oracle, "swings_done": 1}) is False
    assert score_read("SwingXtimes", swing, {**oracle, "subgoal_verb": "press"}) is None
    route = {"read": True, "subgoal": "move left", "state": {"route": ["left", "forward"], "route_index": 1}}
    pl = {"moves": ["left", "forward"], "route_index": 1}
    assert score_read("PatternLock", route, pl) is True
    assert score_read("PatternLock", route, {**pl, "moves": ["left", "right"]}) is False
    assert score_read("PatternLock", route, {**pl, "route_index": 2}) is None  # route finished
    assert score_read("NoSuchTask", route, pl) is None
    legs = ["route_left_clockwise", "route_right_counterclockwise"]
    stick = {
        "read": True,
        "proposal": "move to the nearest right target by circling around the stick clockwise",
        "subgoal": "move to the nearest right target by circling around the stick counterclockwise",
        "state": {"route": legs, "route_index": 1},
    }
    rs = {"legs": legs, "route_index": 1}
    assert score_read("RouteStick", stick, rs) is True
    assert score_read("RouteStick", stick, {**rs, "legs": legs[:1] + ["route_right_clockwise"]}) is False
    assert score_read("RouteStick", stick, {**rs, "route_index": 0}) is False
    assert score_read("RouteStick", {**stick, "proposal": "remain static"}, rs) is None


def test_insertion_comparator_scores_the_end_and_the_side():
    ends = {"peg_0_head": [0.0, 0.0], "peg_0_tail": [-0.05, 0.0], "peg_1_head": [0.1, 0.2], "peg_1_tail": [0.05, 0.2]}
    oracle = {"grasp_link": "peg_0_tail", "side": "left", "end_positions": ends}
    read = {
        "read": True,
        "proposal": "Pick up the peg by grasping the far end at <80, 58>",
        "subgoal": "Pick up the peg by grasping the near end at <119, 71>",
        "state": {"grasped_end_xy": [-0.04, 0.01], "insertion_side": "left"},
    }
    assert score_read("InsertPeg", read, oracle) is True
    assert score_read("InsertPeg", read, {**oracle, "grasp_link": "peg_0_head"}) is False  # the other end
    assert score_read("InsertPeg", read, {**oracle, "side": "right"}) is False
    insert = {**read, "proposal": "Insert the peg from the right side at <119, 150>"}
    assert score_read("InsertPeg", insert, oracle) is True
    assert score_read("InsertPeg", {**read, "proposal": "remain static"}, oracle) is None


def test_meter_summarises_an_episode():
    meter = AccuracyMeter("PatternLock")
    route = {"read": True, "subgoal": "move left", "state": {"route": ["left"], "route_index": 0}}
    meter.update({"memory": route, "oracle": {"moves": ["left"], "route_index": 0}})
    meter.update({"memory": {**route, "read": False}, "oracle": {"moves": ["left"], "route_index": 0}})
    meter.update({"oracle": {}})  # no memory in this info
    assert meter.summary() == {"decisive_reads": 1, "correct_reads": 1, "memory_accurate": True}
    assert AccuracyMeter("PatternLock").summary()["memory_accurate"] is None


def test_image_noise_settings_parse_and_bad_ones_say_what_is_accepted():
    assert parse_noise("gauss5") == {"sigma": 5.0, "brightness": 1.0}
    assert parse_noise("bright-20") == {"sigma": 0.0, "brightness": 0.8}
    assert parse_noise("gauss10,bright+20") == {"sigma": 10.0, "brightness": 1.2}
    with pytest.raises(ValueError, match="accepted"):
        parse_noise("blur3")


def test_image_noise_perturbs_images_only():
    env = ImageNoise.__new__(ImageNoise)
    env.sigma, env.brightness, env._rng = 0.0, 1.2, np.random.default_rng(0)
    obs = {"front_rgb": np.full((2, 2, 3), 100, np.uint8), "front_depth": np.ones((2, 2, 1), np.float32)}
    info = {"frames": [dict(obs)]}
    out, out_info = env._apply(obs, info)
    assert (out["front_rgb"] == 120).all() and (out["front_depth"] == 1).all()
    assert (out_info["frames"][0]["front_rgb"] == 120).all() and (obs["front_rgb"] == 100).all()
    with pytest.raises(ValueError, match="sigma"):
        ImageNoise(None, sigma=-1)
