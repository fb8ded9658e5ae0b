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


def world_factory(box: Box | PatchedMesh, hand: str, world: str, k: int, placement=None, frame: str = "object"):
    """``make_world(landmark rngs)`` for the named world (landmarks drawn per hand).

    ``placement`` (a ``haptics.physics.Placement``) stands the object somewhere in the world
    and ``frame`` chooses x(t)'s make-up (``haptics.mujoco_world.FRAMES``): physics worlds only."""
    if world != "mujoco" and (placement is not None or frame != "object"):
        raise ValueError("an object pose and the world frame exist on the mujoco world only")

    def make_world(rngs: list[np.random.Generator]):
        landmarks = [draw_landmarks(box.n_locations, k, r) for r in rngs]
        if isinstance(box, PatchedMesh):
            if world != "mujoco":
                raise ValueError(f"the {box.name} object is curved: it has the mujoco world only, not {world!r}")
            from haptics.curved import CurvedWorld

            return CurvedWorld(box, landmarks, placement=placement, frame=frame)
        if world == "mujoco":
            from haptics.mujoco_world import MuJoCoWorld

            return MuJoCoWorld(box, landmarks, placement=placement, frame=frame)
        if world == "table":
            from haptics.compile import physics_table
            from haptics.reference import TableWorld

            table, _ = physics_table(box, log=lambda msg: print(f"haptics: {msg}", file=sys.stderr))
            return TableWorld(box, table, landmarks)
        return reference_world(box, hand, landmarks)

    return make_world
