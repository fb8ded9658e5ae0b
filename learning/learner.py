"""The sequence-learner interface: what the generator, the actor-critic, the metrics and the
recordings need of the model that turns the sequence of x(t) into an activity pattern.

Three learners implement it: the paper's Merge SOM (``learning.msom.MergeSOM``), a modern
Hopfield sequence memory (``learning.hopfield.HopfieldSequence``) and a clone-structured HMM
(``learning.clone.CloneHMM``). All are batched over
hands, give a pattern of a fixed size that sums to one, and a winner (its largest unit), and
stop changing when ``learning`` is false.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from learning.clone import CloneConfig, CloneHMM
from learning.hopfield import HopfieldConfig, HopfieldSequence
from learning.msom import MergeSOM, MSOMConfig

LEARNERS = ("msom", "hopfield", "clone")
"""Learner names accepted on the command line."""


class SequenceLearner(Protocol):
    """A batch of sequence learners, one per hand."""

    learning: bool
    """While true, each step also trains; false freezes the learner."""

    @property
    def batch_size(self) -> int: ...

    @property
    def pattern_size(self) -> int:
        """Length n of the activity pattern."""
        ...

    def initial_pattern(self) -> np.ndarray:
        """``[B, n]`` the pattern before any input."""
        ...

    def reset_context(self, rows: np.ndarray | None = None) -> None:
        """Forget the sequence so far (all hands, or the rows given)."""
        ...

    def step(self, x: np.ndarray, active: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Present x(t) ``[B, m]`` to the active hands; returns (pattern ``[B, n]``, winner ``[B]``)."""
        ...

    def arrays(self) -> dict[str, np.ndarray]:
        """The learner's changing state, for checkpoints."""
        ...

    def load(self, arrays: dict[str, np.ndarray]) -> None: ...


def make_learner(
    name: str,
    msom: MSOMConfig,
    hopfield: HopfieldConfig,
    input_size: int,
    n_events: int,
    rngs: Sequence[np.random.Generator],
    clone: CloneConfig | None = None,
) -> SequenceLearner:
    """The learner called ``name``; x(t) starts with ``n_events`` event entries."""
    if name == "msom":
        return MergeSOM(msom, input_size, rngs)
    if name == "hopfield":
        return HopfieldSequence(hopfield, input_size, n_events, rngs)
    if name == "clone":
        return CloneHMM(clone or CloneConfig(), input_size, n_events, rngs)
    raise ValueError(f"unknown learner {name!r}; learners are {', '.join(LEARNERS)}")
