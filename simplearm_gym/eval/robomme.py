"""The oracle's side of a RoboMME info dict, for evaluation only (the memory never reads it)."""

from __future__ import annotations

#: RoboMME info keys that carry the oracle's knowledge (the right container, repetition, move).
ROBOMME_ORACLE_KEYS = ("simple_subgoal_online", "grounded_subgoal_online", "available_multi_choices")


def robomme_oracle(info: dict) -> dict:
    """RoboMME's oracle subgoal texts in the shape of our ``info["oracle"]`` (``subgoal``,
    ``simple_subgoal``), with the raw entries kept under their own names."""
    out = {k: info[k] for k in ROBOMME_ORACLE_KEYS if k in info}
    if "grounded_subgoal_online" in info:
        out["subgoal"] = info["grounded_subgoal_online"]
    if "simple_subgoal_online" in info:
        out["simple_subgoal"] = info["simple_subgoal_online"]
    return out
