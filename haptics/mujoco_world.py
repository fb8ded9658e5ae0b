"""The physical world: ``haptics.world.World`` on MuJoCo hands.

x(t) is built from what the hand feels: the slip event (not the commanded action), the
hinge sensor's bent bit, the touch bits and the landmark patches in contact. The reference
rules are used for one thing only: to list the states a hand may be placed in at reset.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from haptics.box import Box
from haptics.physics import PhysicalHands, PhysicsConfig, PhysicsStats
from haptics.reference import box_surface, check_landmarks
from haptics.rules import ArticulatedRules
from haptics.table import compile_rules
from haptics.world import Percept, Start, Surface


class MuJoCoWorld:
    """A batch of physical palm/finger hands; implements ``haptics.world.World``."""

    def __init__(self, box: Box, landmarks: Sequence[np.ndarray], config: PhysicsConfig | None = None):
        self.box = box
        self._landmarks = check_landmarks(box, landmarks)
        self.n_landmarks = len(self._landmarks[0])
        self.hands = PhysicalHands(box, [lm.tolist() for lm in self._landmarks], config)
        self._starts = compile_rules(ArticulatedRules(box))
        self._surface = box_surface(box, self._landmarks)
        self._n_actions = len(self._starts.actions)
        self._input_size = self._n_actions + 3 + self.n_landmarks
        self._location = np.zeros(self.batch_size, dtype=np.int64)

    @property
    def action_names(self) -> tuple[str, ...]:
        return self._starts.actions.names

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

    @property
    def stats(self) -> PhysicsStats:
        return self.hands.stats

    def reset(
        self, start: Start, rngs: Sequence[np.random.Generator] | None = None, rows: np.ndarray | None = None
    ) -> None:
        table = self._starts
        which = [int(b) for b in (range(self.batch_size) if rows is None else np.flatnonzero(rows))]
        if start == "rl":
            ids = [table.start] * len(which)
        elif start == "random":
            if rngs is None or len(rngs) != self.batch_size:
                raise ValueError(f"a random start needs one generator per hand ({self.batch_size})")
            ids = [int(rngs[b].integers(table.n_states)) for b in which]
        else:
            raise ValueError(f"unknown start {start!r}; use 'random' or 'rl'")
        placed = self.hands.place([table.states[i] for i in ids], rows=which)
        for b, i, obs in zip(which, ids, placed, strict=True):
            self._location[b] = obs.location if obs.location is not None else table.location[i]

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> Percept:
        actions = np.asarray(actions, dtype=np.int64)
        if actions.shape != (self.batch_size,):
            raise ValueError(f"expected {self.batch_size} actions, got shape {actions.shape}")
        if actions.min() < 0 or actions.max() >= self._n_actions:
            raise ValueError(f"action indices must lie in 0..{self._n_actions - 1}")
        outcomes = self.hands.act(actions, active)
        allowed = np.zeros(self.batch_size, bool)
        x = np.zeros((self.batch_size, self._input_size))
        a = self._n_actions
        for b, out in enumerate(outcomes):
            if out is None or not out.allowed:
                continue
            allowed[b] = True
            if out.slip >= 0:
                x[b, out.slip] = 1.0
            x[b, a] = out.bent
            x[b, a + 1 : a + 3] = out.contacts
            x[b, [a + 3 + j for j in out.landmarks]] = 1.0
            if out.location is not None:
                self._location[b] = out.location
        return Percept(allowed=allowed, x=x)

    def locations(self) -> np.ndarray:
        return self._location.copy()

    def goal(self) -> int:
        return self._starts.goal
