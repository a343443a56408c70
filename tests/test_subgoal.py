import numpy as np
import pytest

from simplearm_gym.subgoal import VERBS, Subgoal, coerce_subgoal, from_verb_point, infer_verb, parse_subgoal

TEXTS = [
    ("pick up the container at <143, 97> that hides the red cube", "pick"),
    ("press the button at <40, 121>", "press"),
    ("press the first button at <64, 145>", "press"),
    ("put down the container", "put_down"),
    ("put the red cube on the table", "put_down"),
    ("move to the top of the right-side target at <76, 80> for the first time", "move_to"),
    ("move forward-left", "move_forward_left"),
    ("move backward", "move_backward"),
    ("move to the nearest left target by circling around the stick counterclockwise", "route_left_counterclockwise"),
    ("Hook the cube at <10, 20> to the target at <30, 40> with the peg", "hook"),
    ("Close the gripper and push the cube at <1, 2> to the target at <3, 4>", "push"),
    ("put it into the bin at <50, 60>", "place"),
    ("place the cube onto the correct target at <70, 80>", "place"),
    ("remain static", "wait"),
    ("Insert the peg from the left side at <100, 100>", "insert_left"),
    ("Pick up the peg by grasping the near end at <12, 13>", "pick"),
]


@pytest.mark.parametrize("text,verb", TEXTS)
def test_parse_round_trips_and_infers_verb(text, verb):
    sg = parse_subgoal(text)
    assert sg.verb == verb
    assert sg.text() == text
    assert parse_subgoal(sg.text()) == sg


def test_points_and_slots():
    sg = parse_subgoal("pick up the container at <143, 97> that hides the red cube")
    assert sg.point == (143, 97)
    assert sg.phrase == "pick up the container at <> that hides the red cube"
    moved = sg.with_point((10, 20))
    assert moved.text() == "pick up the container at <10, 20> that hides the red cube"
    assert Subgoal("press", "press the button at <>").text() == "press the button"


def test_every_verb_has_a_default_phrase_that_parses_back():
    for i, verb in enumerate(VERBS):
        sg = from_verb_point(i, (5, 6))
        assert sg.verb == verb
        assert parse_subgoal(sg.text()).verb == verb


def test_unknown_verb_text_is_rejected_with_the_accepted_values():
    with pytest.raises(ValueError, match="accepted verbs"):
        infer_verb("dance around the table")


@pytest.mark.parametrize(
    "action,field",
    [
        ({"verb": 99, "point": (1, 2)}, "action\\['verb'\\]"),
        ({"verb": "juggle", "point": (1, 2)}, "action\\['verb'\\]"),
        ({"verb": 5, "point": (300, 2)}, "action\\['point'\\].*outside"),
        ({"verb": 5, "point": (-1, 2)}, "action\\['point'\\].*outside"),
        ({"verb": 5, "point": (1, 2, 3)}, "action\\['point'\\]"),
        ({"verb": 5}, "action\\['point'\\]: verb 'press' needs"),
        ({"point": (1, 2)}, "'verb' is missing"),
        ({"verb": 5, "point": (1, 2), "colour": 3}, "unknown keys"),
        (3.5, "not accepted; accepted: a Subgoal"),
        ("press the button at <999, 1>", "outside"),
    ],
)
def test_malformed_actions_name_the_field(action, field):
    with pytest.raises(ValueError, match=field):
        coerce_subgoal(action, (256, 256))


def test_dict_action_with_numpy_values():
    sg = coerce_subgoal({"verb": np.int64(5), "point": np.array([40, 121])}, (256, 256))
    assert sg.verb == "press" and sg.point == (40, 121)
