"""The instruction reader (no simulator): typing slips, lemmas, counts, ordinals, buttons, and that
every composer takes its slots from it rather than parsing the instruction itself."""

import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from simplearm_gym.memory.language import correct, read_instruction


@pytest.mark.parametrize(
    "slip,word",
    [
        ("buton", "button"),
        ("teh", "the"),
        ("frist", "first"),
        ("vidoe", "video"),
        ("contianer", "container"),
        ("hidng", "hiding"),
        ("rigth", "right"),
        # slot words win over other words one edit away, and short ones may lose or double a letter
        ("secnd", "second"),
        ("fouth", "fourth"),
        ("thrd", "third"),
        ("gren", "green"),
        ("blu", "blue"),
        ("afer", "after"),
    ],
)
def test_typing_slips_are_read_as_the_word_meant(slip, word):
    assert correct(slip) == word


@pytest.mark.parametrize("word", ["forth", "button", "the", "video", "placed", "xylophone", "3rd", "on", "for", "rod"])
def test_known_and_unrelated_words_are_left_alone(word):
    assert correct(word) == word


@pytest.mark.parametrize(
    "text,n",
    [
        ("pick it up three times", 3),
        ("pick it up 4 times", 4),
        ("do it twice", 2),
        ("place it once", 1),
        ("complete three right-to-left swings", 3),
        ("until there have been five placements in total", 5),
        ("a single time", 1),
        ("pick up the cube", None),
        ("once the cube is on the target, press the button", None),  # "once" as a conjunction counts nothing
        # a count that defines the unit is no count of it
        ("swing it right, then left; that is one cycle. do 3 cycles", 3),
        ("right then left, that's one round: four rounds in all", 4),
    ],
)
def test_repetition_counts(text, n):
    assert read_instruction(text).repetitions == n


def test_a_lone_r_or_l_before_a_target_names_the_side():
    reading = read_instruction("blue cube over the R target, then the L target")
    assert reading.has("right") and reading.has("left")
    assert not read_instruction("r u ready? put the cube on the target").has("right")


@pytest.mark.parametrize(
    "text,k",
    [
        ("for the third time", 3),
        ("on its 2nd visit", 2),
        ("at visit number 4", 4),
        ("the fifth target", 5),
        ("on the 3rd of those targets", 3),
        ("first press the button", None),
        ("press the button first,", None),
    ],
)
def test_ordinals(text, k):
    assert read_instruction(text).ordinal == k


def test_counts_per_colour_in_words_digits_and_short_lists():
    assert read_instruction("put two red cubes and one blue cube in the bin").color_counts == {"red": 2, "blue": 1}
    assert read_instruction("2 red, 1 green in the bin").color_counts == {"red": 2, "green": 1}


@pytest.mark.parametrize(
    "text,n",
    [
        ("press the button", 1),
        ("press both buttons", 2),
        ("hit the two buttons", 2),
        ("press each of the two buttons", 2),
        ("pick up the cup", 0),
    ],
)
def test_button_counts(text, n):
    assert read_instruction(text).button_count == n


def test_colours_come_in_the_order_named_and_lemmas_cover_inflections():
    r = read_instruction("Lift the cups that are hiding the green cube, then the RED one")
    assert r.colors == ("green", "red")
    assert {"lift", "cup", "hide"} <= r.lemmas


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.text(), st.none(), st.integers()))
def test_reading_never_raises(text):
    read_instruction(text)


def test_no_composer_parses_the_instruction_itself():
    """Every task composer takes colours and counts from read_instruction, so a rewording the
    compiler understands is understood by the composer too."""
    envs = Path(__file__).resolve().parents[1] / "simplearm_gym" / "envs"
    for path in envs.glob("*/*.py"):
        source = path.read_text()
        assert not re.search(r"re\.\w+\([^\n]*instruction", source), path.name


@pytest.mark.parametrize(
    "slip,word",
    [
        ("contaner", "container"),  # a dropped letter over a replaced one ("contains")
        ("hidding", "hiding"),  # the first letter is rarely the slip ("lidding")
        ("bluee", "blue"),
        ("hilighted", "highlighted"),  # two slips in a long word, one lemma that near
        ("pickd", "picked"),
    ],
)
def test_the_likelier_slip_wins(slip, word):
    assert correct(slip) == word


def test_a_numbered_list_labels_its_steps_and_a_reference_to_them_is_no_count():
    r = read_instruction(
        "1) take the blue cube 2) carry it above the right target 3) carry it above the left target "
        "4) do steps 2 and 3 five times 5) push the button to stop"
    )
    assert r.repetitions == 5


def test_a_count_turned_away_is_no_count():
    assert read_instruction("not only one of the buttons but both of them must be pushed first").button_count == 2
    assert read_instruction("once the button's been pushed, lift the cup").button_count == 1
