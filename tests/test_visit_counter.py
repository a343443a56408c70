"""StopCube's visit counter on synthetic frames: the timed press, and the wait that readies the hand."""

from __future__ import annotations

import numpy as np

from simplearm_gym.memory.agent import Context
from simplearm_gym.memory.modules import VisitModule
from simplearm_gym.memory.perception import Blob
from simplearm_gym.memory.spec import ProgressCounter
from simplearm_gym.memory.stores import EntityStore, ProgressStore, Trace, TrajectoryStore
from simplearm_gym.subgoal import Subgoal

BUTTON = np.array([0.25, 0.15])
PERIOD = 80  # steps from one end of the path to the other: visits at 40, 120, 200, ...


def _blob(kind, xy, pixel):
    return Blob(kind, None, pixel, (0, 0, 1, 1), 60, np.r_[xy, 0.01])


def _mover(t):
    """Back and forth along y through the target at the origin, 30 cm either side."""
    phase = (t % (2 * PERIOD)) / PERIOD
    y = -0.3 + 0.6 * (phase if phase <= 1 else 2 - phase)
    return np.array([0.0, y])


def _view(t):
    return [
        _blob("target", (0.0, 0.0), (100, 100)),
        _blob("block", BUTTON, (40, 200)),
        _blob("block", _mover(t), (150, 100)),
    ]


def _counter(target=3):
    trace = Trace()
    ctx = Context(None, trace, EntityStore(trace), ProgressStore(trace), TrajectoryStore(trace), frozenset())
    return VisitModule(ctx, ProgressCounter("visit", target=target))


def _feed(module, until, hand, start=0):
    for t in range(start, until + 1, 2):
        module.frame({"elapsed_steps": t, "ee_pose": np.r_[hand, 0.15, 1, 0, 0, 0]}, _view(t))


def test_a_wait_with_the_hand_away_becomes_the_move_over_the_button():
    module = _counter()
    _feed(module, 100, hand=(0.4, -0.2))
    assert [round(c) for c in module.crossings] == [40]
    out = module.read(Subgoal("wait", "remain static"), _view(100))
    assert out.verb == "move_to" and out.point == (40, 200), out


def test_with_the_hand_over_the_button_it_waits_then_presses_in_time():
    module = _counter()
    _feed(module, 100, hand=BUTTON)
    assert module.read(Subgoal("wait", "remain static"), _view(100)).verb == "wait"
    _feed(module, 170, hand=BUTTON, start=102)
    out = module.read(Subgoal("wait", "remain static"), _view(170))
    assert out.verb == "press" and "at step 200" in out.text(), out.text()


def test_before_the_button_is_known_a_pointless_press_becomes_a_pointless_move_over_it():
    module = _counter()
    module.frame({"elapsed_steps": 0, "ee_pose": np.r_[0.4, -0.2, 0.15, 1, 0, 0, 0]}, _view(0))
    rewritten = module.read(Subgoal("press", "press button to stop the cube"), _view(0))
    assert rewritten.verb == "move_to" and not rewritten.points  # RoboMME's commands take no point
    grounded = module.read(Subgoal("press", "press the button at <> to stop the cube", ((40, 200),)), _view(0))
    assert grounded.verb == "wait"  # commands that take points: the button must be located first


REST = 16  # steps a resting mover stays at each end


def _resting_mover(t):
    """Like ``_mover``, but it rests ``REST`` steps at each end: visits at 40, 136, 232, ..."""
    cycle = 2 * (PERIOD + REST)
    u = t % cycle
    if u < PERIOD:
        phase = u / PERIOD
    elif u < PERIOD + REST:
        phase = 1.0
    elif u < 2 * PERIOD + REST:
        phase = 1 - (u - PERIOD - REST) / PERIOD
    else:
        phase = 0.0
    return np.array([0.0, -0.3 + 0.6 * phase])


def test_a_mover_that_rests_at_the_far_end_is_timed_from_the_middle_of_its_rest():
    module = _counter(target=2)
    for t in range(0, 111, 2):
        view = [_blob("target", (0.0, 0.0), (100, 100)), _blob("block", BUTTON, (40, 200))]
        view.append(_blob("block", _resting_mover(t), (150, 100)))
        module.frame({"elapsed_steps": t, "ee_pose": np.r_[BUTTON, 0.15, 1, 0, 0, 0]}, view)
    assert [round(c) for c in module.crossings] == [40]
    assert [round(t) for t in module.turns] == [88]  # the rest from 80 to 96
    assert abs(module.predict() - 136) <= 1.5
    out = module.read(Subgoal("wait", "remain static"), view)
    assert out.verb == "press" and "at step 13" in out.text(), out.text()


def test_before_the_button_is_known_a_wait_becomes_the_move_over_it_where_a_pointless_move_is_offered():
    module = _counter()
    offered = (
        {"label": "a", "action": "move to the top of the button to prepare", "need_parameter": False},
        {"label": "b", "action": "remain static", "need_parameter": False},
    )
    module.ctx.current = {"available_choices": offered}
    module.frame({"elapsed_steps": 0, "ee_pose": np.r_[0.4, -0.2, 0.15, 1, 0, 0, 0]}, _view(0))
    out = module.read(Subgoal("wait", "remain static"), _view(0))
    assert out.verb == "move_to" and not out.points
    module.ctx.current = {}  # nothing on offer says so: wait for the button to be located
    assert module.read(Subgoal("wait", "remain static"), _view(0)).verb == "wait"
