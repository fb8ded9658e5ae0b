"""The physical world: ``haptics.world.World`` on MuJoCo hands.

x(t) is built from what the hand feels: the slip event (not the commanded action), the
hinge sensor's bent bit, the touch bits and the landmark patches in contact. The reference
rules are used for one thing only: to list the states a hand may be placed in at reset (and
the RL goal); they never decide an outcome.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from haptics.box import Box
from haptics.physics import Outcome, PhysicalHands, PhysicsConfig, PhysicsStats
from haptics.reference import BoxWorld
from haptics.rules import ArticulatedRules
from haptics.table import compile_rules
from haptics.world import Percept, Start


class MuJoCoWorld(BoxWorld):
    """A batch of physical palm/finger hands; implements ``haptics.world.World``."""

    def __init__(self, box: Box, landmarks: Sequence[np.ndarray], config: PhysicsConfig | None = None):
        super().__init__(box, landmarks, compile_rules(ArticulatedRules(box)), state_bits=3)
        self.hands = PhysicalHands(box, [lm.tolist() for lm in self._landmarks], config)
        self._location = np.zeros(self.batch_size, dtype=np.int64)

    @property
    def stats(self) -> PhysicsStats:
        return self.hands.stats

    def reset(
        self, start: Start, rngs: Sequence[np.random.Generator] | None = None, rows: np.ndarray | None = None
    ) -> None:
        which, ids = self._start_states(start, rngs, rows)
        placed = self.hands.place([self.table.states[i] for i in ids], rows=which.tolist())
        for b, i, obs in zip(which, ids, placed, strict=True):
            self._location[b] = obs.location if obs.location is not None else self.table.location[i]

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> Percept:
        outcomes = self.hands.act(self._checked(actions), active)
        return percept(outcomes, self._n_actions, self._input_size, self._location)

    def locations(self) -> np.ndarray:
        return self._location.copy()


def percept(outcomes: Sequence[Outcome | None], n_actions: int, input_size: int, location: np.ndarray) -> Percept:
    """x(t) from what each physical hand felt; ``location`` is updated in place (ground truth)."""
    allowed = np.zeros(len(outcomes), bool)
    x = np.zeros((len(outcomes), input_size))
    a = n_actions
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
            location[b] = out.location
    return Percept(allowed=allowed, x=x)
