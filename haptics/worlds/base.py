"""What every world shares: the hands' landmarks, the metrics' surface, the layout of x(t) and
the checks of what a world is given; and, for worlds on boxes, the states of a transition table."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from haptics.interface import Start, Surface
from haptics.objects.box import Box
from haptics.objects.landmarks import check_landmarks, object_surface
from haptics.objects.patches import PatchedMesh
from haptics.rules.table import TransitionTable


class HandsWorld:
    """What every world shares: each hand's landmarks, the metrics' surface, the layout of x(t)
    (one-hot event ++ state bits ++ landmark bits), and the checks of its inputs."""

    def __init__(
        self, obj: Box | PatchedMesh, landmarks: Sequence[np.ndarray], actions: tuple[str, ...], state_bits: int
    ):
        self.obj = obj
        self._landmarks = check_landmarks(obj, landmarks)
        self.n_landmarks = len(self._landmarks[0])
        self._actions = tuple(actions)
        self._n_actions = len(actions)
        self._input_size = self._n_actions + state_bits + self.n_landmarks
        self._surface = object_surface(obj, self._landmarks)

    @property
    def action_names(self) -> tuple[str, ...]:
        return self._actions

    @property
    def input_size(self) -> int:
        return self._input_size

    @property
    def batch_size(self) -> int:
        return len(self._landmarks)

    @property
    def surface(self) -> Surface:
        return self._surface

    @property
    def landmarks(self) -> list[np.ndarray]:
        return list(self._landmarks)

    def _checked(self, actions: np.ndarray) -> np.ndarray:
        actions = np.asarray(actions, dtype=np.int64)
        if actions.shape != (self.batch_size,):
            raise ValueError(f"expected {self.batch_size} actions, got shape {actions.shape}")
        if actions.min() < 0 or actions.max() >= self._n_actions:
            raise ValueError(f"action indices must lie in 0..{self._n_actions - 1}")
        return actions


class BoxWorld(HandsWorld):
    """A world on a box or polycube whose hands' states are those of a transition table (its
    reference rules', or a physics-checked one)."""

    def __init__(self, obj: Box, landmarks: Sequence[np.ndarray], table: TransitionTable, state_bits: int):
        super().__init__(obj, landmarks, table.actions.names, state_bits)
        self.table = table

    def goal(self) -> int:
        return self.table.goal

    def _start_states(
        self, start: Start, rngs: Sequence[np.random.Generator] | None, rows: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The hands to reset and the table state each starts in."""
        which = np.arange(self.batch_size) if rows is None else np.flatnonzero(rows)
        if start == "rl":
            return which, np.full(len(which), self.table.start, dtype=np.int64)
        if start == "random":
            if rngs is None or len(rngs) != self.batch_size:
                raise ValueError(f"a random start needs one generator per hand ({self.batch_size})")
            return which, np.array([rngs[b].integers(self.table.n_states) for b in which], dtype=np.int64)
        raise ValueError(f"unknown start {start!r}; use 'random' or 'rl'")
