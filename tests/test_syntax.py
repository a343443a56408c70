"""The parse behind the instruction reader (spaCy's small English pipeline, no simulator): one arc per
reader word, a negated verb turning its target away, the lexical fallback when no pipeline loads, and
that both readers compile every canonical instruction and every RoboMME phrasing the same way."""

import importlib
import sys
from pathlib import Path

import pytest

from simplearm_gym.memory import language, spec, syntax
from simplearm_gym.memory.language import lexical_reading, read_instruction
from simplearm_gym.memory.spec import compile_instruction

needs_parser = pytest.mark.skipif(syntax.pipeline() is None, reason="spaCy's English pipeline is not installed")
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def lexical_reader():
    """Read without the parse, as where spaCy is absent."""
    with lexical_reading():
        yield


@needs_parser
def test_every_reader_word_gets_one_arc_even_when_spacy_splits_it():
    reading = read_instruction("Don't press the button; it's pressed once.")
    assert reading.parser == "syntax"
    words = [t.form for t in reading.tokens]
    assert all(0 <= t.head < len(words) for t in reading.tokens)
    dont = words.index("don't")
    assert reading.tokens[dont].dep == "neg" and words[reading.tokens[dont].head] == "press"


@needs_parser
def test_the_parse_lemmatises_inflections_the_lexicon_does_not_list():
    # "spun" is no regular ending of "spin"; the parse's lemmatiser knows it
    reading = read_instruction("the arm spun the cube")
    assert "spun" not in language._tables()[0]
    assert [t.lemma for t in reading.tokens][2] == "spin"


W = "Watch the video. "


@needs_parser
@pytest.mark.parametrize(
    "text,relative",
    [
        (W + "Do not put the green cube on the target after the button press; put it on the one before.", "before"),
        (
            W + "Don't place the blue cube on the target right after the button was pressed, place it on the one "
            "before.",
            "before",
        ),
        (W + "The red cube should not go to the target after the button press but to the one before it.", "before"),
        (W + "Never pick the target from before the button press for the green cube; use the one after it.", "after"),
        # an exclusive negation keeps the target it names
        (W + "Do not place the red cube anywhere but on the target right after the button was pressed.", "after"),
        (W + "Put the green cube on the target right before the button was pressed.", "before"),
    ],
)
def test_a_negated_verb_turns_its_target_away(text, relative):
    compiled = compile_instruction(text)
    assert compiled.family == "placement_button"
    assert [(p.anchor, p.relative) for p in compiled.procedures] == [("button_press", relative)]


def test_the_lexical_reader_answers_no_negated_verb(lexical_reader):
    reading = read_instruction("Do not put the green cube on the target after the button press.")
    assert reading.parser == "lexical" and all(t.head == -1 and t.dep == "" for t in reading.tokens)
    assert not spec._negated_verb(reading.tokens, [t.form for t in reading.tokens].index("after"))


def test_no_pipeline_falls_back_to_the_lexicon_with_one_warning(monkeypatch):
    real_import = importlib.import_module

    def refuse(name, *args, **kwargs):
        if name in syntax.PIPELINES:
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(importlib, "import_module", refuse)
    monkeypatch.delenv(syntax.READER_ENV, raising=False)
    syntax.pipeline.cache_clear()
    syntax.parse.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="lexicon alone: no English pipeline loads"):
            assert syntax.pipeline() is None
        assert syntax.parse(("press", "the", "button")) is None
        assert syntax.reader_name() == "lexical"
    finally:
        syntax.pipeline.cache_clear()
        syntax.parse.cache_clear()


def test_the_environment_variable_chooses_the_lexical_reader_silently(monkeypatch, recwarn):
    monkeypatch.setenv(syntax.READER_ENV, "lexical")
    syntax.pipeline.cache_clear()
    try:
        assert syntax.pipeline() is None
        assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]
    finally:
        monkeypatch.delenv(syntax.READER_ENV)
        syntax.pipeline.cache_clear()


def _canonical_instructions():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import rewording_accuracy as ra

    fmt = ra.SlotFormatter()
    return sorted(
        {
            fmt.format(template, **values)
            for conds in ra.CANONICAL.values()
            for template in conds.values()
            for values in ra.VALUE_SETS
        }
    )


@needs_parser
def test_both_readers_compile_every_canonical_instruction_alike():
    texts = _canonical_instructions()
    parsed = [compile_instruction(t).to_dict() for t in texts]
    with lexical_reading():
        assert read_instruction(texts[0]).parser == "lexical"
        lexical = [compile_instruction(t).to_dict() for t in texts]
    assert read_instruction(texts[0]).parser == "syntax"
    assert len(texts) > 50
    assert [t for t, a, b in zip(texts, parsed, lexical) if a != b] == []


@needs_parser
def test_instead_of_a_target_names_the_other_one():
    compiled = compile_instruction(
        "Watch the video; rather than the target it went to after the button press, put the blue cube on the "
        "target it sat on right before the button was pressed."
    )
    assert [(p.anchor, p.relative) for p in compiled.procedures] == [("button_press", "before")]


@needs_parser
def test_a_real_word_the_lexicon_lacks_is_no_typing_slip():
    from simplearm_gym.memory.language import correct

    assert syntax.english_lemma("shook") == "shake" and correct("shook") == "shook"  # not "hook"
    assert syntax.english_lemma("pickes") is None  # the suffix rules alone would take it for "pick"
