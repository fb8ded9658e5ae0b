"""The hands' actions and their exact discrete rules, and the transition tables they compile to
(docs/model.md sections 2 and 3): the reference world, and the oracle the physics is checked against."""

from haptics.rules.actions import ARTICULATED, UNARTICULATED, ActionSet
from haptics.rules.hands import (
    HANDS,
    KINDS,
    ArticulatedRules,
    HandState,
    Observation,
    Rules,
    UnarticulatedRules,
    goal_location,
    rules_for,
)
from haptics.rules.table import REFUSED, TransitionTable, compile_rules

__all__ = [
    "ARTICULATED",
    "HANDS",
    "KINDS",
    "REFUSED",
    "UNARTICULATED",
    "ActionSet",
    "ArticulatedRules",
    "HandState",
    "Observation",
    "Rules",
    "TransitionTable",
    "UnarticulatedRules",
    "compile_rules",
    "goal_location",
    "rules_for",
]
