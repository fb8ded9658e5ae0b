"""The worlds a learner explores, all behind ``haptics.interface.World``: the exact rules
(``reference``), a physics-checked table (``table``) and live MuJoCo physics (``mujoco``), and
the one factory that checks a world's specification and builds it."""

from haptics.worlds.base import BoxWorld, HandsWorld
from haptics.worlds.factory import (
    PHYSICAL_HANDS,
    WORLDS,
    BadWorld,
    WorldFactory,
    WorldSpec,
    needs_physical_hand,
    needs_physics,
    needs_rules,
)
from haptics.worlds.physical import FRAMES, WORLD_CELLS, CurvedWorld, MuJoCoWorld, percept
from haptics.worlds.table import TableWorld, reference_world

__all__ = [
    "FRAMES",
    "PHYSICAL_HANDS",
    "WORLDS",
    "WORLD_CELLS",
    "BadWorld",
    "BoxWorld",
    "CurvedWorld",
    "HandsWorld",
    "MuJoCoWorld",
    "TableWorld",
    "WorldFactory",
    "WorldSpec",
    "needs_physical_hand",
    "needs_physics",
    "needs_rules",
    "percept",
    "reference_world",
]
