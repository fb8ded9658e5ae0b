"""Naming worlds: a world specification, and the one factory that checks it and builds worlds.

Every command, sweep run and environment builds its world here, so that every compatibility
rule lives in one place: which worlds there are, which hands each has, which objects each
takes (a curved object has the physical world only), how many landmarks an object can carry,
and that an object pose or the world-frame control exist on the MuJoCo world only.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable, Sequence

import numpy as np

from haptics.interface import World
from haptics.objects.box import Box
from haptics.objects.landmarks import draw_landmarks
from haptics.objects.parse import parse_object
from haptics.objects.patches import PatchedMesh
from haptics.objects.repair import DEFAULT_LEVEL
from haptics.physics.compile import physics_table
from haptics.physics.hands import PhysicsConfig
from haptics.physics.kinds import PHYSICAL_HANDS as physical_hands_of
from haptics.physics.noise import SensorNoise
from haptics.physics.placement import Placement
from haptics.rules.hands import HANDS
from haptics.worlds.physical import FRAMES, CurvedWorld, MuJoCoWorld
from haptics.worlds.table import TableWorld, reference_world

WORLDS = ("reference", "table", "mujoco")
"""World names: the exact rules, a physics-checked table, live MuJoCo physics."""
PHYSICAL_HANDS = tuple(physical_hands_of)
"""Hands the physical worlds (``table``, ``mujoco``) have on boxes and polycubes (a curved object
has the palm/finger hand only: ``CURVED_HANDS``)."""
CURVED_HANDS = ("articulated",)
"""Hands that follow a curved surface (``haptics.physics.surface``)."""


class BadWorld(ValueError):
    """A world that cannot be made: an unknown name, a hand or an object it does not have, more
    landmarks than locations, a pose on a world without physics."""


@dataclasses.dataclass(frozen=True, eq=False)
class WorldSpec:
    """A world as a user names it; ``WorldFactory`` checks it and builds it."""

    object: str = "cube"
    """``cube``, ``cuboid``, ``XxYxZ`` (unit cells) or a mesh file."""
    hand: str = "articulated"
    """One of ``haptics.rules.hands.HANDS``."""
    world: str = "reference"
    """One of ``WORLDS``."""
    landmarks: int | str = 0
    """Tactile landmarks per hand: a count, or ``"all"`` (every location)."""
    scale: float | None = None
    """Mesh objects: cells per file unit (None: the mesh's own grid, or metres)."""
    units: str | None = None
    """Mesh objects: the file's units, ``m``, ``cm`` or ``mm``."""
    repair: str = DEFAULT_LEVEL
    """Mesh objects: how far a file may be repaired (``haptics.objects.repair.LEVELS``)."""
    piece: int | None = None
    """Mesh objects of several separate pieces: which one (1 = the largest)."""
    placement: Placement | None = None
    """Where the object stands in the world (None: at the origin); MuJoCo world only."""
    frame: str = "object"
    """What x(t) is made of (``haptics.worlds.physical.FRAMES``); ``world`` on MuJoCo only."""
    noise: float = 0.0
    """Noise on what the hand senses, as a level of ``haptics.physics.noise.UNIT`` (MuJoCo only)."""
    noise_seed: int = 0
    """Seed of the sensor noise (hand ``b`` draws from ``[noise_seed, b]``)."""


def needs_physics(world: str, what: str) -> None:
    """Refuse ``what`` (an object pose, the world frame) on a world without physics."""
    if world != "mujoco":
        raise BadWorld(f"{what} needs the mujoco world (--world mujoco), not {world!r}")


def needs_rules(obj: Box | PatchedMesh, what: str) -> Box:
    """``obj`` for ``what`` (a command) that needs the reference rules, which curved objects lack."""
    if isinstance(obj, PatchedMesh):
        raise BadWorld(
            f"the {obj.name} object is curved: it has no reference rules, so {what} does not apply to it; "
            "explore it with --world mujoco"
        )
    return obj


def needs_physical_hand(hand: str, what: str) -> None:
    if hand not in PHYSICAL_HANDS:
        raise BadWorld(f"{what} has the {' and '.join(PHYSICAL_HANDS)} hand only, not {hand!r}")


class WorldFactory:
    """A checked ``WorldSpec``: the object read once, the landmark count resolved; calling it
    with one landmark generator per hand builds the world (the landmarks drawn per hand)."""

    def __init__(self, spec: WorldSpec, obj: Box | PatchedMesh | None = None, log: Callable[[str], None] | None = None):
        if spec.world not in WORLDS:
            raise BadWorld(f"unknown world {spec.world!r}; worlds are {', '.join(WORLDS)}")
        if spec.hand not in HANDS:
            raise BadWorld(f"unknown hand {spec.hand!r}; hands are {', '.join(HANDS)}")
        if spec.world != "reference":
            needs_physical_hand(spec.hand, f"the {spec.world} world")
        if spec.frame not in FRAMES:
            raise BadWorld(f"unknown frame {spec.frame!r}; frames are {', '.join(FRAMES)}")
        if spec.placement is not None:
            needs_physics(spec.world, "an object pose")
        if spec.frame != "object":
            needs_physics(spec.world, "the world frame")
        if not (np.isfinite(spec.noise) and spec.noise >= 0):
            raise BadWorld(f"sensor noise must be a level of 0 or more, got {spec.noise}")
        if spec.noise:
            needs_physics(spec.world, "sensor noise")
        self.spec = spec
        self.obj = parse_object(spec.object, spec.scale, spec.units, spec.repair, spec.piece) if obj is None else obj
        if isinstance(self.obj, PatchedMesh) and spec.world != "mujoco":
            raise BadWorld(
                f"the {self.obj.name} object is curved: there are no reference rules or tables for it, "
                f"so it has the mujoco world only, not {spec.world!r} (give --world mujoco)"
            )
        if isinstance(self.obj, PatchedMesh) and spec.hand not in CURVED_HANDS:
            raise BadWorld(
                f"the {self.obj.name} object is curved: only the {' and '.join(CURVED_HANDS)} hand follows a curved "
                f"surface, not the {spec.hand} one"
            )
        p = self.obj.n_locations
        if spec.landmarks == "all":
            self.landmarks = p
        elif isinstance(spec.landmarks, int) and not isinstance(spec.landmarks, bool) and 0 <= spec.landmarks <= p:
            self.landmarks = spec.landmarks
        elif isinstance(spec.landmarks, int) and spec.landmarks > p:
            raise BadWorld(f"{spec.landmarks} landmarks are more than the {p} locations of the {self.obj.name} object")
        else:
            raise BadWorld(f"landmarks must be a count from 0 to {p} or 'all', got {spec.landmarks!r}")
        self.log = log or (lambda msg: print(f"haptics: {msg}", file=sys.stderr))
        """Where a long first step (compiling a physics table) is announced."""

    def prepare(self) -> WorldFactory:
        """Do now the long work the first world would do (compiling a physics table, cached),
        so that it is done before a run's steps begin, where Ctrl-C and SIGTERM stop it at once
        rather than at the run's next step."""
        if self.spec.world == "table" and not isinstance(self.obj, PatchedMesh):
            physics_table(self.obj, log=self.log, hand=self.spec.hand)
        return self

    def __call__(self, rngs: Sequence[np.random.Generator]) -> World:
        landmarks = [draw_landmarks(self.obj.n_locations, self.landmarks, r) for r in rngs]
        return self.build(landmarks)

    def build(self, landmarks: Sequence[np.ndarray]) -> World:
        """The world with these landmark sets (one per hand)."""
        spec, obj = self.spec, self.obj
        config = PhysicsConfig(noise=SensorNoise(spec.noise, spec.noise_seed)) if spec.noise else None
        if isinstance(obj, PatchedMesh):
            return CurvedWorld(obj, landmarks, config, placement=spec.placement, frame=spec.frame)
        if spec.world == "mujoco":
            return MuJoCoWorld(obj, landmarks, config, placement=spec.placement, frame=spec.frame, hand=spec.hand)
        if spec.world == "table":
            table, _ = physics_table(obj, log=self.log, hand=spec.hand)
            return TableWorld(obj, table, landmarks)
        return reference_world(obj, spec.hand, landmarks)

    def with_placement(self, placement: Placement | None) -> WorldFactory:
        """The same object (not read again) stood at ``placement`` (MuJoCo world only)."""
        return WorldFactory(dataclasses.replace(self.spec, placement=placement), self.obj, self.log)

    def with_world(self, world: str, landmarks: int | str | None = None) -> WorldFactory:
        """The same object (not read again) on another world, or with another landmark count."""
        spec = dataclasses.replace(self.spec, world=world, landmarks=self.landmarks if landmarks is None else landmarks)
        if world != "mujoco":
            spec = dataclasses.replace(spec, placement=None, frame="object")
        return WorldFactory(spec, self.obj, self.log)
