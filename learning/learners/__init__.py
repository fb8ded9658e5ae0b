"""The sequence learners: the paper's Merge SOM, a modern Hopfield sequence memory, a
clone-structured HMM and a learner that folds its walk into the world's automaton, behind one
interface (``base.SequenceLearner``), each with a typed configuration that knows its name, its
size and how to build itself (``base.LearnerConfig``)."""

from __future__ import annotations

import dataclasses

from learning.learners.base import LearnerConfig, SequenceLearner
from learning.learners.clone import CloneConfig, CloneHMM
from learning.learners.fold import FoldConfig, FoldLearner
from learning.learners.hopfield import HopfieldConfig, HopfieldSequence
from learning.learners.msom import FrozenMSOM, MergeSOM, MSOMConfig

CONFIGS: dict[str, type] = {c.name: c for c in (MSOMConfig, HopfieldConfig, CloneConfig, FoldConfig)}
"""Each learner's configuration class, by name."""
LEARNERS = tuple(CONFIGS)
"""Learner names accepted on the command line: ``msom`` (the paper's), ``hopfield``, ``clone``, ``fold``."""
DEFAULT_SIDE = {"msom": 10, "hopfield": 10, "clone": 20, "fold": 20}
"""Each learner's default size, as the side of a square map: the paper's 10 x 10 MSOM, a
Hopfield memory of as many units, 20 x 20 = 400 clones (about two per hand state on the cube),
and as many learned states for the folding learner."""


def learner_config(name: str, side: int | None = None, **overrides) -> LearnerConfig:
    """The configuration of learner ``name`` with ``side`` x ``side`` units (None: its default
    size); ``overrides`` set other fields (an MSOM's ``nu``, say)."""
    if name not in CONFIGS:
        raise ValueError(f"unknown learner {name!r}; learners are {', '.join(LEARNERS)}")
    side = DEFAULT_SIDE[name] if side is None else side
    if side < 1:
        raise ValueError(f"a map side must be at least 1, got {side}")
    size = {"side": side} if name == "msom" else {"units": side * side}
    return CONFIGS[name](**size, **overrides)


def as_dict(config: LearnerConfig) -> dict:
    """``{"name": ..., **fields}``: a learner configuration as results and checkpoints hold it."""
    return {"name": config.name, **dataclasses.asdict(config)}


def from_dict(data: dict) -> LearnerConfig:
    """The configuration ``as_dict`` wrote."""
    fields = dict(data)
    name = fields.pop("name", None)
    if name not in CONFIGS:
        raise ValueError(f"unknown learner {name!r}; learners are {', '.join(LEARNERS)}")
    return CONFIGS[name](**fields)


__all__ = [
    "CONFIGS",
    "DEFAULT_SIDE",
    "LEARNERS",
    "CloneConfig",
    "CloneHMM",
    "FoldConfig",
    "FoldLearner",
    "FrozenMSOM",
    "HopfieldConfig",
    "HopfieldSequence",
    "LearnerConfig",
    "MSOMConfig",
    "MergeSOM",
    "SequenceLearner",
    "as_dict",
    "from_dict",
    "learner_config",
]
