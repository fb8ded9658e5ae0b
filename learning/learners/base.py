"""The sequence-learner interface: what the generator, the actor-critic, the metrics and the
recordings need of the model that turns the sequence of x(t) into an activity pattern; and
what a learner's configuration must offer.

Four learners implement it: the paper's Merge SOM (``learning.learners.msom``), a modern
Hopfield sequence memory (``learning.learners.hopfield``), a clone-structured HMM
(``learning.learners.clone``) and the folding learner (``learning.learners.fold``). All are
batched over hands, give a pattern of a fixed size that sums to one, and a winner (its largest
unit), and stop changing when ``learning`` is false (docs/model.md sections 5 and 9).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar, Protocol

import numpy as np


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

    def refused(self, action: np.ndarray, rows: np.ndarray) -> None:
        """The hands in ``rows`` tried ``action[b]`` where they are and nothing moved (what a hand
        knows of its own commands). Only the folding learner uses it; the others ignore it."""
        ...

    def arrays(self) -> dict[str, np.ndarray]:
        """The learner's changing state, for checkpoints."""
        ...

    def load(self, arrays: dict[str, np.ndarray]) -> None: ...


class LearnerConfig(Protocol):
    """A learner's configuration (a frozen dataclass): it knows its learner's name, its size
    and how to build a batch of its learners."""

    name: ClassVar[str]
    """The learner's name on the command line and in results (``msom``, ``hopfield``, ``clone``)."""

    @property
    def units(self) -> int:
        """The pattern size."""
        ...

    def build(self, input_size: int, n_events: int, rngs: Sequence[np.random.Generator]) -> SequenceLearner:
        """One learner per hand; x(t) has ``input_size`` entries, the first ``n_events`` the event."""
        ...


def check_ranges(config, checks: dict[str, bool], error: type[Exception] = ValueError, hint: str = "") -> None:
    """Raise ``error`` naming every field of ``config`` whose check failed, with its value (and
    ``hint`` after them)."""
    bad = [name for name, ok in checks.items() if not ok]
    if bad:
        values = ", ".join(f"{b}={getattr(config, b)!r}" for b in bad)
        raise error(f"{type(config).__name__}: out of range: {values}{hint}")
