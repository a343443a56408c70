"""The instruction compiler: every task's instruction templates, rewordings, and never raising."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from simplearm_gym.memory.spec import EMPTY_SPEC, FAMILIES, compile_instruction

W = "watch the video carefully, then "
CASES = [
    # (instruction, family, check)
    (
        "put two red cubes and one green cube into the bin, then press the button to stop",
        "bin_fill",
        lambda s: dict(s.counters[0].per_color) == {"red": 2, "green": 1},
    ),
    (
        "put one blue cube, two red cubes and 3 green cubes into the bin and press the button to stop",
        "bin_fill",
        lambda s: dict(s.counters[0].per_color) == {"blue": 1, "red": 2, "green": 3},
    ),
    (
        "pick up the red cube and place it on the target, repeating this action three times, then press the button "
        "to stop",
        "pick_times",
        lambda s: s.counters[0].target == 3,
    ),
    (
        "pick up the blue cube and place it on the target, repeating this pick-and-place action four times, then "
        "press the button to stop",
        "pick_times",
        lambda s: s.counters[0].target == 4,
    ),
    (
        "pick up the green cube and place it on the target, then press the button to stop",
        "pick_times",
        lambda s: s.counters[0].target == 1,
    ),
    (
        "pick up the red cube, move it to the top of the right-side target, then move it to the top of the left-side "
        "target, repeating this back-and-forth motion two times, finally press the button to stop",
        "swing",
        lambda s: s.counters[0].target == 2,
    ),
    (
        "pick up the red cube, move it to the right-side target and then to the left-side target, repeating this "
        "right-to-left swing motion three times, then put down the cube and press the button to stop",
        "swing",
        lambda s: s.counters[0].target == 3,
    ),
    (
        "pick up the blue cube, move it to the top of the right-side target, then put it down on the left-side "
        "target, finally press the button to stop",
        "swing",
        lambda s: s.counters[0].target == 1,
    ),
    (
        "pick up the green cube, move it to the right-side target and then put it down on the left-side target, then "
        "press the button to stop",
        "swing",
        lambda s: s.counters[0].target == 1,
    ),
    (
        "press the button to stop the cube just as it reaches the target for the third time",
        "stop_cube",
        lambda s: s.counters[0].target == 3,
    ),
    (
        "press the button to stop the cube exactly at the target on its fifth visit",
        "stop_cube",
        lambda s: s.counters[0].target == 5,
    ),
    (
        W + "pick up the container hiding the red cube",
        "unmask",
        lambda s: s.relations[0].colors == ("red",) and s.relations[0].source == "demonstration",
    ),
    (
        W + "pick up the container hiding the green cube, finally pick up another container hiding the blue cube",
        "unmask",
        lambda s: s.relations[0].colors == ("green", "blue"),
    ),
    (
        "first press the button, then pick up the container hiding the blue cube",
        "unmask",
        lambda s: s.relations[0].source == "live" and s.counters[0].target == 1,
    ),
    (
        "first press both buttons on the table, then pick up the container hiding the red cube, finally pick up "
        "another container hiding the green cube",
        "unmask",
        lambda s: (
            s.counters[0].target == 2 and s.relations[0].colors == ("red", "green") and s.relations[0].track_motion
        ),
    ),
    (
        "first press the button, then pick up all cubes that have been highlighteted with white areas on the table",
        "highlight",
        lambda s: s.relations[0].relation == "highlighted",
    ),
    (
        "first press the button, then pick up all highlighted cubes, finally press the button again to stop",
        "highlight",
        lambda s: s.counters[-1].then == "press_button",
    ),
    (
        W + "repeatedly pick up and put down the same block that was previously picked up for three times, finally "
        "put it down and press the button to stop",
        "repick",
        lambda s: s.counters[0].target == 3,
    ),
    (
        W + "pick up the same cube that was previously picked up twice, and finally press the button to stop",
        "repick",
        lambda s: s.counters[0].target == 2,
    ),
    (
        "watch the video carefully, identify the cube that was picked up, then pick up and place down the same cube "
        "three times, finally press the button to stop",
        "repick",
        lambda s: s.counters[0].target == 3,
    ),
    (
        W + "pick up the same block that was previously picked up again, finally put it down and press the button to "
        "stop",
        "repick",
        lambda s: s.counters[0].target == 1,
    ),
    (
        W + "pick up the same cube that was previously picked up again, finally press the button to stop",
        "repick",
        lambda s: s.counters[0].target == 1,
    ),
    (
        W + "place the red cube on the target right before the button was pressed",
        "placement_button",
        lambda s: s.procedures[0].relative == "before",
    ),
    (
        "watch the video carefully, and place the blue cube on the target where it was placed immediately after the "
        "button was pressed",
        "placement_button",
        lambda s: s.procedures[0].relative == "after",
    ),
    (
        W + "place the green cube on the target where it was previously placed before the button was pressed",
        "placement_button",
        lambda s: s.procedures[0].relative == "before",
    ),
    (
        W + "place the red cube on the target where it was last placed before the button was pressed",
        "placement_button",
        lambda s: s.procedures[0].relative == "before",
    ),
    (
        W + "place the red cube on the target where it was first placed after the button was pressed",
        "placement_button",
        lambda s: s.procedures[0].relative == "after",
    ),
    (
        W + "place the blue cube on the third target it was previously placed on",
        "placement_sequence",
        lambda s: s.procedures[0].ordinal == 3,
    ),
    (
        "watch the video carefully and place the red cube on the second target where it was placed",
        "placement_sequence",
        lambda s: s.procedures[0].ordinal == 2,
    ),
    (W + "move the cube to the target in the same manner as before", "manner", lambda s: True),
    (W + "move the cube to the target in the same manner shown in the video", "manner", lambda s: True),
    (
        W + "grasp the same end of the same peg you've picked before and insert it into the same side of the box",
        "insertion",
        lambda s: True,
    ),
    (
        W + "grasp the same peg at the same end and insert it into the same side of the box as in the video",
        "insertion",
        lambda s: True,
    ),
    (W + "use the stick attached to the robot to retrace the same pattern", "grid_route", lambda s: True),
    (
        W + "use the stick attached to the robot to retrace the same pattern shown in the video",
        "grid_route",
        lambda s: True,
    ),
    (
        W + "use the stick attached to the robot to navigate around the sticks on the table, following the same path",
        "stick_route",
        lambda s: True,
    ),
    (
        W + "use the stick attached to the robot to navigate around the sticks on the table, following the same path "
        "shown in the video",
        "stick_route",
        lambda s: True,
    ),
]


@pytest.mark.parametrize("text,family,check", CASES, ids=[c[1] + str(i) for i, c in enumerate(CASES)])
def test_every_template_compiles_to_its_state(text, family, check):
    spec = compile_instruction(text)
    assert spec.family == family, spec
    assert spec.understood, spec.problem()
    assert check(spec), spec


@pytest.mark.parametrize(
    "text,family",
    [
        ("Lift the cup that conceals the blue cube after pressing both buttons first", "unmask"),
        ("press the two buttons, then pick up the bin covering the green cube", "unmask"),
        (
            "swing the red cube from the right-side target to the left side target 2 times then put it down and press "
            "the button",
            "swing",
        ),
        ("Put 2 blue cubes into the bin and then press the button to stop", "bin_fill"),
        ("stop the cube by pressing the button on its 4th visit to the target", "stop_cube"),
        ("Retrace the pattern from the video with the stick", "grid_route"),
    ],
)
def test_rewordings_compile_to_the_same_family(text, family):
    assert compile_instruction(text).family == family


def test_counts_as_digits_or_words_agree():
    a = compile_instruction(
        "pick up the red cube and place it on the target, repeating this action 3 times, then press the button to stop"
    )
    b = compile_instruction(
        "pick up the red cube and place it on the target, repeating this action three times, "
        "then press the button to stop"
    )
    assert a == b


@pytest.mark.parametrize("text", ["", "   ", "hello world", "make me a sandwich", 42, None, "🤖 <> ,,,"])
def test_unknown_text_gives_the_empty_spec(text):
    assert compile_instruction(text) == EMPTY_SPEC


@settings(max_examples=300, deadline=None)
@given(st.text())
def test_compiler_never_raises(text):
    spec = compile_instruction(text)
    assert spec.empty or spec.family in FAMILIES


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.sampled_from(
            "pick up the red green blue container hiding cube press both buttons times "
            "twice target left right side video pattern stick peg manner bin first "
            "second before after highlighted same".split()
        ),
        max_size=25,
    )
)
def test_compiler_never_raises_on_word_salad(words):
    compile_instruction(" ".join(words))


@pytest.mark.parametrize(
    "text,relative",
    [
        # "that press" names the press of the video, not one asked for
        (
            "The button was pressed in the video. Place the red cube on the target where it was right after that "
            "press.",
            "after",
        ),
        # the placement that is not wanted names the other one
        (
            "Watch the video, then put the red cube on the target it was placed on, not the one before the button "
            "press.",
            "after",
        ),
        (
            "watch the video, then put the red cube where it was placed right before the button press, not after it",
            "before",
        ),
        # comparatives with "than"
        (
            "in the video the green cube went onto one target earlier than the button was pushed; put it back on "
            "that target",
            "before",
        ),
        ("watch the video and set the red cube on the target it was on later than the button press", "after"),
        # a bare pronoun names the press told before it; chat shorthand for "before"
        (
            "Video: the button got pushed halfway through; note the target the cube landed on just after it. "
            "Then the blue cube onto that target.",
            "after",
        ),
        ("watch the vid, blue cube back on the target it sat on b4 the button was pushed", "before"),
        # "afterwards" closing a told act: that act came second
        (
            "In the video the cube went onto a target and the button was pushed right afterwards; put the red "
            "cube on that target.",
            "before",
        ),
        (
            "In the video the button was pressed, and the cube was set on a target right afterwards; put the "
            "green cube there.",
            "after",
        ),
        # "that moment" points back at the press told in an earlier sentence
        (
            "In the video the button is pushed once. Put the blue cube on the target it had been set on just "
            "after that point.",
            "after",
        ),
        # a target turned away by "skip" or by "not on ..." names the other one; a "not" before a verb does not
        (
            "Skip the target the cube sat on after the button press in the video; the red cube goes where it was "
            "placed right before the press.",
            "before",
        ),
        (
            "Watch the video. The green cube goes not onto the target from after the button press but onto the "
            "one right before it.",
            "before",
        ),
        (
            "watch the video; do not place the red cube anywhere but on the target right after the button was pressed",
            "after",
        ),
    ],
)
def test_the_press_anchor_of_a_placement_survives_that_and_not(text, relative):
    spec = compile_instruction(text)
    assert spec.family == "placement_button"
    assert [(p.anchor, p.relative) for p in spec.procedures] == [("button_press", relative)]


def test_grammar_rules_register_with_unique_priorities():
    from simplearm_gym.memory.spec import GRAMMAR, grammar_rule

    priorities = [GRAMMAR[f].priority for f in FAMILIES]
    assert priorities == sorted(priorities, reverse=True) and len(set(priorities)) == len(priorities)
    with pytest.raises(ValueError, match="priority 10 is taken by 'pick_times'"):
        grammar_rule("knock", priority=10, evidence=lambda r, c: 0.0)(lambda r: EMPTY_SPEC)
    assert "knock" not in GRAMMAR


@pytest.mark.parametrize(
    "text,family,target",
    [
        (
            "pick up the red cube and place it on the target as many times as there were red discs on the table at "
            "the start, then press the button to stop",
            "tally",
            None,
        ),
        (
            "put the blue cube on the goal once for every red dot shown at the beginning, then push the button",
            "tally",
            None,
        ),
        # an equation, and generic plurals after a colour
        (
            "blue cube -> target, N times where N = red discs on the table at the start, then press button",
            "tally",
            None,
        ),
        (
            "see the red things on the table at the start? put the green cube on the target once for each of those, "
            "then press the button to stop",
            "tally",
            None,
        ),
        (
            "blue cube to the target, repeated (no. of red discs on the table at the start) times, then the button",
            "tally",
            None,
        ),
        (
            "1) count the red dots on the table at the beginning (= N). 2) put the red cube on the target N times. "
            "3) press the button",
            "tally",
            None,
        ),
        (
            "there are some red discs at the start, count them; place the green cube on the target this many times, "
            "then press the button",
            "tally",
            None,
        ),
        (
            "how many times? the same as the red discs on the table at the start. pick the blue cube, put it on the "
            "target, then press the button",
            "tally",
            None,
        ),
        # "after which" orders our own steps where no video is named
        ("the red cube is to be placed on the target, after which the button is to be pressed", "pick_times", 1),
        # the move said by its goal alone
        ("green cube onto the target, then press the button.", "pick_times", 1),
        # counts of something else, or told, are no tally
        (
            "pick up the red cube and place it on the target 3 times. Match the cube to the target spot each time, "
            "then press the button",
            "pick_times",
            3,
        ),
        (
            "for every placement on the marker, lift the red cube first; do it three times, then press the button "
            "to stop",
            "pick_times",
            3,
        ),
        (
            "in one go, pick up the red cube and place it on the target three times, then press the button",
            "pick_times",
            3,
        ),
        ("first press the button, then pick up each cube marked with a white spot, one at a time", "highlight", 1),
    ],
)
def test_a_tally_is_a_count_of_marks_on_show(text, family, target):
    spec = compile_instruction(text)
    assert spec.family == family, spec
    assert spec.counters[0].target == target
    assert (spec.counters[-1].target_source == "scene") == (family == "tally")


@pytest.mark.parametrize(
    "text,ordinal",
    [
        ("Step 1: watch the video. Step 2: blue cube -> third target it was placed on.", 3),
        ("watch the clip, then the red cube onto the 2nd previously visited target", 2),
        ("1) watch the video 2) put the green cube on the fourth target it went to", 4),
        ("Step 1 watch the demo. Step 2 move the red cube to the target it was set on third", 3),
    ],
)
def test_list_labels_are_no_ordinals(text, ordinal):
    spec = compile_instruction(text)
    assert spec.family == "placement_sequence", spec
    assert spec.procedures[0].ordinal == ordinal


@pytest.mark.parametrize(
    "text,family,count",
    [
        # the video's cube, picked again
        (
            "after the video, pick up the cube the robot was grabbing and put it down 3 times, then press the button",
            "repick",
            3,
        ),
        (
            "once the video ends, do one extra pick-up and put-down of the cube picked before, then hit the button",
            "repick",
            1,
        ),
        # pseudo-code and lists
        ("repeat(4): pick the blue cube, place it on the target; then press the button", "pick_times", 4),
        (
            "- cube: red\n- goal: the target\n- number of pick-and-place cycles: 2\n- then: press the button",
            "pick_times",
            2,
        ),
        (
            "watch(video); for k in 1..2: pick up and put down the cube picked up in the video; press the button",
            "repick",
            2,
        ),
        (
            "k = count(red_discs at the start); repeat(k): pick the green cube, put it on the target; press button",
            "tally",
            None,
        ),
    ],
)
def test_counts_read_however_written(text, family, count):
    spec = compile_instruction(text)
    assert spec.family == family, spec
    assert spec.counters[0].target == count


@pytest.mark.parametrize(
    "text,ordinal",
    [
        ("after the video, set the blue cube on the target it hit third", 3),
        ("watch the clip, then set the red block on the target that was the second to receive it", 2),
        ("watch the video and put the blue cube on the target that got the cube second", 2),
        ("watch the video, then lay the green cube on the 3rd purple target it was set on", 3),
        ("after the video, take the third and put the blue cube on it, of the targets the cube was put on", 3),
        ("after the video, put the red cube on the target that it occupied second there", 2),
        ("the video places the cube on several targets in turn; put the red cube on the third such target", 3),
        ("watch the clip: on which target was the cube set down first? put the blue cube on it", 1),
        ("watch the video, then, green cube, go back to the target the video set you on fourth", 4),
        # an enumeration is no ordinal of the placement asked for
        (
            "the video puts the cube on targets, which one first, which second and so on; put the red cube on "
            "the target of placement 3",
            3,
        ),
        # a cardinal naming one of the drops; German word order; a spoken filler
        ("watch the video and count its drops; the blue cube belongs on the target of drop three.", 3),
        ("Put you the green cube on the target, on which it in the video as fourth was set.", 4),
        ("watch the video, list the targets the cube went on in order, and put the green cube on item 2 of it", 2),
        ("so, um, after the video put the red cube on the target it got placed on, uh, second", 2),
        # a numbering explained first, then used in the sentence that asks
        (
            "Number the targets as the video visited them: the first visited is number 1, the one after it "
            "number 2, and so on. Then put the red cube on target number 3.",
            3,
        ),
        # the place named by the act alone, with no noun for the target
        ("the blue cube should be set down where the video set it second", 2),
        ("The video shows several placements in a row; redo placement number 4 with the green cube.", 4),
    ],
)
def test_the_placement_asked_for_is_read_however_ordered(text, ordinal):
    spec = compile_instruction(text)
    assert spec.family == "placement_sequence" and spec.procedures[0].ordinal == ordinal, spec


def test_a_repick_asked_without_a_count_is_one_pick_and_a_vague_count_is_not_understood():
    spec = compile_instruction("watch the recording, then lift the cube the robot lifted there, and press the button")
    assert spec.family == "repick" and spec.counters[0].target == 1, spec
    vague = compile_instruction("watch the recording, then pick up the cube picked in it several times, then press it")
    assert not vague.understood


def test_pseudo_code_indices_and_calls():
    spec = compile_instruction("watch_video(); place(cube=blue, on=targets_it_was_placed_on[3])")
    assert spec.family == "placement_sequence" and spec.procedures[0].ordinal == 3, spec
    spec = compile_instruction("watch_video()\nplace(cube=red, on=target_placed_right_before(button_press))")
    assert spec.family == "placement_button" and spec.procedures[0].relative == "before", spec
