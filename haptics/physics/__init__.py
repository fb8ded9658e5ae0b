"""The physical hand in MuJoCo: the scene (``assets/mjcf/``), each action as a servo motion,
outcomes and slip events read from sensors, the object's pose, the palm/finger hand's controller
that steers by touch on any object, the labels of curved objects, the palm-only hand, and the
physics checked against the rules and compiled into tables (docs/model.md section 8)."""

from haptics.physics.check import check_pairs, check_physics, check_walk
from haptics.physics.compile import BadTable, compile_physics, load_table, physics_table, save_table
from haptics.physics.hands import HandTooLarge, Outcome, PhysicalHands, PhysicsConfig, PhysicsStats
from haptics.physics.kinds import physical_hands
from haptics.physics.motion import MotionConfig, Pose
from haptics.physics.palm import PalmHands
from haptics.physics.placement import Placement
from haptics.physics.scene import HAND_XML, BadScene, SceneConfig, build_model
from haptics.physics.slip import NONE, SlipConfig, classify
from haptics.physics.surface import SurfaceHands
from haptics.physics.touch import TouchHands

__all__ = [
    "HAND_XML",
    "NONE",
    "BadScene",
    "BadTable",
    "HandTooLarge",
    "MotionConfig",
    "Outcome",
    "PalmHands",
    "PhysicalHands",
    "PhysicsConfig",
    "PhysicsStats",
    "Placement",
    "Pose",
    "SceneConfig",
    "SlipConfig",
    "SurfaceHands",
    "TouchHands",
    "build_model",
    "check_pairs",
    "check_physics",
    "check_walk",
    "classify",
    "compile_physics",
    "load_table",
    "physical_hands",
    "physics_table",
    "save_table",
]
