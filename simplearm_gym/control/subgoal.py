"""Re-export of :mod:`simplearm_gym.subgoal` (the subgoal format is part of the observation
contract, shared by the executors here and by the simulator-free memory layer)."""
from ..subgoal import (DEFAULT_PHRASES, POINT_VERBS, SLOT, VERB_IDS, VERBS, Subgoal, coerce_subgoal,
                       from_verb_point, infer_verb, parse_subgoal)

__all__ = ["DEFAULT_PHRASES", "POINT_VERBS", "SLOT", "VERB_IDS", "VERBS", "Subgoal", "coerce_subgoal",
           "from_verb_point", "infer_verb", "parse_subgoal"]
