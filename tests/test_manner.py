"""The manner of a demonstration read from proprioception and detections, on synthetic frames."""

from __future__ import annotations

import numpy as np

from simplearm_gym.memory.agent import Context
from simplearm_gym.memory.manner import MannerModule
from simplearm_gym.memory.perception import Blob
from simplearm_gym.memory.stores import EntityStore, ProgressStore, Trace, TrajectoryStore

CUBE = np.array([0.06, -0.07])


def _module():
    trace = Trace()
    ctx = Context(None, trace, EntityStore(trace), ProgressStore(trace), TrajectoryStore(trace), frozenset())
    return MannerModule(ctx)


def _frame(hand, opening, demonstration=True):
    return {"demonstration": demonstration, "ee_pose": np.r_[hand, 1, 0, 0, 0], "gripper": np.array([opening])}


def _cube(xy):
    return [Blob("cube", "red", (100, 100), (0, 0, 1, 1), 150, np.r_[xy, 0.02])]


def _push(module, end, cube_seen_at_end):
    """The hand comes down by the cube with its fingers shut and sweeps it to ``end``; the cube is seen
    while the hand is high, and at the end only if ``cube_seen_at_end``."""
    for z in np.linspace(0.4, 0.06, 12):
        module.frame(_frame(np.r_[CUBE + (0.02, 0.0), z], 0.08), _cube(CUBE))
    for t in np.linspace(0.0, 1.0, 20):
        hand = CUBE + (0.02, 0.0) + t * (end - CUBE)
        module.frame(_frame(np.r_[hand, 0.015], 0.0), [])  # the hand over the cube hides it
    last = _cube(end) if cube_seen_at_end else []
    for _ in range(5):
        module.frame(_frame(np.r_[end + (0.02, 0.0), 0.015], 0.08), last)
    module.frame(_frame(np.r_[end, 0.015], 0.08, demonstration=False), last)


def test_a_push_is_read_from_where_the_cube_ended():
    module = _module()
    _push(module, np.array([-0.05, -0.09]), cube_seen_at_end=True)
    assert module.manner == "gripper_push"


def test_a_push_is_read_from_the_shut_hand_sweeping_on_when_it_hides_the_cube_at_the_end():
    module = _module()
    _push(module, np.array([-0.05, -0.09]), cube_seen_at_end=False)
    assert module.manner == "gripper_push"
    assert "swept" in module.evidence[0]


def test_fingers_shut_in_place_by_the_cube_are_no_push():
    module = _module()
    _push(module, CUBE + (0.005, 0.0), cube_seen_at_end=False)  # a sweep of 5 mm: nothing moved
    assert module.manner is None
