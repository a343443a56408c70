"""The language-model compiler of the paper: three readings of one prompt, a specification adopted
only when at least two agree.  Any text generator plugs in (``generate(prompt) -> str``); an adapter
for a local Hugging Face text-generation model is loaded only when a user asks for it.
"""

from __future__ import annotations

import json
import re
from collections import Counter
from typing import Callable, Sequence

from .spec import EMPTY_SPEC, EntityRelation, Procedure, ProgressCounter, StateSpec

PROMPT = """You compile a robot instruction into a memory specification. Answer with one JSON object:
{{"relations": [{{"relation": "hidden_under|highlighted|handled_in_demo|placed_on", "colors": [...],
   "source": "live|demonstration", "track_motion": true|false}}],
 "counters": [{{"event": "button_press|swing|pick_place|deposit|visit|repick|pick_marked",
   "target": <int or null>, "then": "press_button|put_down_then_press|"}}],
 "procedures": [{{"kind": "grid_route|stick_route|placement_sequence|manner|insertion",
   "ordinal": <int or null>, "anchor": "", "relative": ""}}]}}
Name what must be remembered; never its value (not which container, not which move).
Instruction: {instruction}
JSON:"""


def parse_reading(text: str) -> StateSpec | None:
    """A specification from one model reading, or None when the reading is not valid JSON of the form."""
    m = re.search(r"\{.*\}", text or "", re.S)
    if not m:
        return None
    try:
        d = json.loads(m.group(0))
        rel = tuple(
            EntityRelation(
                r["relation"], tuple(r.get("colors", ())), r.get("source", "live"), bool(r.get("track_motion", False))
            )
            for r in d.get("relations", ())
        )
        cnt = tuple(ProgressCounter(c["event"], c.get("target"), (), c.get("then", "")) for c in d.get("counters", ()))
        pro = tuple(
            Procedure(p["kind"], p.get("ordinal"), p.get("anchor", ""), p.get("relative", ""))
            for p in d.get("procedures", ())
        )
    except (ValueError, KeyError, TypeError, AttributeError):
        return None
    fam = pro[0].kind if pro else cnt[0].event if cnt else rel[0].relation if rel else ""
    return StateSpec(f"llm:{fam}", rel, cnt, pro, any(r.source == "demonstration" for r in rel))


def vote(readings: Sequence[StateSpec | None]) -> StateSpec:
    """The specification at least two readings agree on (ignoring the family label), else empty."""
    keyed = [(r.relations, r.counters, r.procedures) for r in readings if r is not None and not r.empty]
    if not keyed:
        return EMPTY_SPEC
    key, n = Counter(keyed).most_common(1)[0]
    if n < 2:
        return EMPTY_SPEC
    return next(r for r in readings if r is not None and (r.relations, r.counters, r.procedures) == key)


class LanguageModelCompiler:
    """Compile with a text generator: ``readings`` samples of the prompt, majority of two."""

    def __init__(self, generate: Callable[[str], str], readings: int = 3):
        self.generate = generate
        self.readings = readings

    def __call__(self, instruction: str) -> StateSpec:
        prompt = PROMPT.format(instruction=instruction)
        outs = []
        for _ in range(self.readings):
            try:
                outs.append(parse_reading(self.generate(prompt)))
            except Exception:  # a failing generator is a missing reading, not a crash
                outs.append(None)
        return vote(outs)


def huggingface_generator(model: str, *, max_new_tokens: int = 256, temperature: float = 0.7, **pipeline_kwargs):
    """A ``generate(prompt) -> str`` over a local Hugging Face text-generation model.

    ``transformers`` is imported here, on first use only; the model must be on local disk.
    """
    from transformers import pipeline  # noqa: PLC0415

    pipe = pipeline("text-generation", model=model, **pipeline_kwargs)

    def generate(prompt: str) -> str:
        out = pipe(
            prompt, max_new_tokens=max_new_tokens, do_sample=True, temperature=temperature, return_full_text=False
        )
        return out[0]["generated_text"]

    return generate
