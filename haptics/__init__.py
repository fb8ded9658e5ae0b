"""The haptic world: objects, hands, their rules, and the worlds a learner explores."""

from haptics.actions import ARTICULATED, UNARTICULATED, ActionSet
from haptics.box import BadObject, Box, Location, draw_landmarks, parse_object
from haptics.reference import TableWorld, reference_world
from haptics.rules import ArticulatedRules, HandState, Observation, UnarticulatedRules, rules_for
from haptics.table import TransitionTable, compile_rules
from haptics.world import NoActionAllowed, Percept, Surface, World

__all__ = [
    "ARTICULATED",
    "UNARTICULATED",
    "ActionSet",
    "ArticulatedRules",
    "BadObject",
    "Box",
    "HandState",
    "Location",
    "NoActionAllowed",
    "Observation",
    "Percept",
    "Surface",
    "TableWorld",
    "TransitionTable",
    "UnarticulatedRules",
    "World",
    "compile_rules",
    "draw_landmarks",
    "parse_object",
    "reference_world",
    "rules_for",
]
