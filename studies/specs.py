"""Typed run specifications: what a run is, built once by the command line, the reproduction,
the studies and the environments alike, and kept in checkpoints so that a run resumes as it began."""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial.transform import Rotation

from haptics.physics.placement import Placement
from haptics.worlds import WorldFactory, WorldSpec, needs_physics
from learning.explore import BadConfig, ExploreConfig
from learning.reach import ReachConfig


class BadSpec(ValueError):
    """A run specification that cannot be run (no seeds, a pose on a world without physics...)."""


@dataclasses.dataclass(frozen=True, eq=False)
class ExploreSpec:
    """An exploration run: the world, the seeds (one hand each), the run's configuration."""

    world: WorldSpec
    seeds: tuple[int, ...]
    """Seeds, one hand each; a seed gives the same figures alone or batched with others."""
    config: ExploreConfig = dataclasses.field(default_factory=ExploreConfig)
    heldout_placement: Placement | None = None
    """Where the object stands for the held-out phase (None: where it stood while learning)."""

    def __post_init__(self) -> None:
        _check_seeds(self.seeds)
        if self.heldout_placement is not None:
            needs_physics(self.world.world, "a held-out pose")


@dataclasses.dataclass(frozen=True, eq=False)
class ReachSpec:
    """A goal-oriented run (Algorithm 1): the world, the seeds, the run's configuration."""

    world: WorldSpec
    seeds: tuple[int, ...]
    config: ReachConfig = dataclasses.field(default_factory=ReachConfig)

    def __post_init__(self) -> None:
        _check_seeds(self.seeds)


def _check_seeds(seeds: tuple[int, ...]) -> None:
    if not seeds:
        raise BadSpec("a run needs at least one seed")
    if any(int(s) < 0 for s in seeds):
        raise BadSpec(f"seeds must be non-negative, got {list(seeds)}")
    if len(set(seeds)) != len(seeds):
        raise BadSpec(f"seeds must be distinct, got {list(seeds)}")


def seed_range(first: int, count: int) -> tuple[int, ...]:
    """Seeds ``first .. first + count - 1``."""
    return tuple(range(first, first + count))


def pose_text(p: Placement | None) -> str | None:
    """A pose as ``X,Y,Z,RX,RY,RZ`` (metres, extrinsic x-y-z degrees), as ``--object-pose`` takes it."""
    if p is None:
        return None
    angles = Rotation.from_matrix(p.rot).as_euler("xyz", degrees=True)
    return ",".join(f"{v:.4f}" for v in (*p.pos, *angles))


def read_pose(text: str | None, seed: int, draw: int) -> Placement | None:
    """``--object-pose`` and ``--heldout-pose``: None (``same``, or not given), ``random`` (drawn
    from ``[seed, draw]``) or ``X,Y,Z,RX,RY,RZ``."""
    if text is None or text == "same":
        return None
    if text == "random":
        return Placement.random(np.random.default_rng([seed, draw]))
    try:
        return Placement.parse(text)
    except ValueError as e:
        raise BadSpec(str(e)) from e


# -- what a result records of its run -----------------------------------------------------------


def explore_context(spec: ExploreSpec, factory: WorldFactory) -> dict:
    """The facts of an exploration run that its result's ``config`` records beside the configuration."""
    return {
        "object": factory.obj.name,
        "locations": factory.obj.n_locations,
        "hand": spec.world.hand,
        "landmarks": factory.landmarks,
        "world": spec.world.world,
        "frame": spec.world.frame,
        "object_pose": pose_text(spec.world.placement),
        "heldout_pose": pose_text(spec.heldout_placement),
    }


def reach_context(spec: ReachSpec, factory: WorldFactory) -> dict:
    """The facts of a goal-oriented run that its result's ``config`` records."""
    return {
        "object": factory.obj.name,
        "object_spec": spec.world.object,
        "object_scale": spec.world.scale,
        "object_units": spec.world.units,
        "object_repair": spec.world.repair,
        "object_piece": spec.world.piece,
        "locations": factory.obj.n_locations,
        "hand": spec.world.hand,
        "world": spec.world.world,
        "landmarks": factory.landmarks,
        "mode": spec.config.mode,
        "learner": spec.config.learner.name,
        "epochs": spec.config.epochs,
        "representation_epochs": spec.config.representation_epochs,
        "seeds": list(spec.seeds),
    }


# -- specs in checkpoints -------------------------------------------------------------------------


def world_as_dict(spec: WorldSpec) -> dict:
    out = dataclasses.asdict(dataclasses.replace(spec, placement=None))
    if spec.placement is not None:
        out["placement"] = {"pos": spec.placement.pos.tolist(), "rot": spec.placement.rot.tolist()}
    return out


def world_from_dict(data: dict) -> WorldSpec:
    fields = dict(data)
    p = fields.pop("placement", None)
    placement = None if p is None else Placement(np.array(p["pos"], dtype=np.float64), np.array(p["rot"]))
    return WorldSpec(**fields, placement=placement)


def explore_as_dict(spec: ExploreSpec) -> dict:
    h = spec.heldout_placement
    return {
        "world": world_as_dict(spec.world),
        "seeds": list(spec.seeds),
        "config": spec.config.as_dict(),
        "heldout_placement": None if h is None else {"pos": h.pos.tolist(), "rot": h.rot.tolist()},
    }


def explore_from_dict(data: dict) -> ExploreSpec:
    h = data.get("heldout_placement")
    try:
        return ExploreSpec(
            world=world_from_dict(data["world"]),
            seeds=tuple(int(s) for s in data["seeds"]),
            config=ExploreConfig.from_dict(data["config"]),
            heldout_placement=None if h is None else Placement(np.array(h["pos"]), np.array(h["rot"])),
        )
    except (KeyError, TypeError, BadConfig) as e:
        raise BadSpec(f"not an exploration run's specification ({type(e).__name__}: {e})") from e


def reach_as_dict(spec: ReachSpec) -> dict:
    return {"world": world_as_dict(spec.world), "seeds": list(spec.seeds), "config": spec.config.as_dict()}


def reach_from_dict(data: dict) -> ReachSpec:
    try:
        return ReachSpec(
            world=world_from_dict(data["world"]),
            seeds=tuple(int(s) for s in data["seeds"]),
            config=ReachConfig.from_dict(data["config"]),
        )
    except (KeyError, TypeError, ValueError) as e:
        raise BadSpec(f"not a goal-oriented run's specification ({type(e).__name__}: {e})") from e
