"""Naming worlds: the factory every command (and every sweep run) builds its world with."""

from __future__ import annotations

import sys

import numpy as np

from haptics.box import Box, draw_landmarks
from haptics.patches import PatchedMesh
from haptics.reference import reference_world

WORLDS = ("reference", "table", "mujoco")
"""World names accepted on the command line."""
PHYSICAL_HANDS = ("articulated",)
"""Hands the physical worlds (``table``, ``mujoco``) have."""


def world_factory(box: Box | PatchedMesh, hand: str, world: str, k: int):
    """``make_world(landmark rngs)`` for the named world (landmarks drawn per hand)."""

    def make_world(rngs: list[np.random.Generator]):
        landmarks = [draw_landmarks(box.n_locations, k, r) for r in rngs]
        if isinstance(box, PatchedMesh):
            if world != "mujoco":
                raise ValueError(f"the {box.name} object is curved: it has the mujoco world only, not {world!r}")
            from haptics.curved import CurvedWorld

            return CurvedWorld(box, landmarks)
        if world == "mujoco":
            from haptics.mujoco_world import MuJoCoWorld

            return MuJoCoWorld(box, landmarks)
        if world == "table":
            from haptics.compile import physics_table
            from haptics.reference import TableWorld

            table, _ = physics_table(box, log=lambda msg: print(f"haptics: {msg}", file=sys.stderr))
            return TableWorld(box, table, landmarks)
        return reference_world(box, hand, landmarks)

    return make_world
