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
from haptics.physics import Outcome, PhysicalHands, PhysicsConfig, PhysicsStats, Placement
from haptics.reference import BoxWorld
from haptics.rules import ArticulatedRules
from haptics.table import compile_rules
from haptics.world import Percept, Start

FRAMES = ("object", "world")
"""What x(t) is made of: what the hand feels (``object``: the model), or that plus the palm's
world-frame position (``world``: a control that is not object-centred)."""
WORLD_CELLS = 20
"""The world-frame position code: per axis, which of 20 cells (of 5 cm, centred on the
origin: +-0.5 m) the palm's centre is in, one-hot (60 bits)."""


def world_frame_bits(frame: str) -> int:
    """Entries x(t) gains in ``frame`` (one of ``FRAMES``)."""
    if frame not in FRAMES:
        raise ValueError(f"unknown frame {frame!r}; frames are {', '.join(FRAMES)}")
    return 3 * WORLD_CELLS if frame == "world" else 0


class MuJoCoWorld(BoxWorld):
    """A batch of physical palm/finger hands; implements ``haptics.world.World``."""

    def __init__(
        self,
        box: Box,
        landmarks: Sequence[np.ndarray],
        config: PhysicsConfig | None = None,
        placement: Placement | None = None,
        frame: str = "object",
    ):
        frame_bits = world_frame_bits(frame)
        super().__init__(box, landmarks, compile_rules(ArticulatedRules(box)), state_bits=3)
        self.frame = frame
        self._input_size += frame_bits
        self.hands = PhysicalHands(box, [lm.tolist() for lm in self._landmarks], config, placement)
        self._location = np.zeros(self.batch_size, dtype=np.int64)

    def set_placement(self, placement: Placement) -> None:
        """Stand the object elsewhere (reset the hands afterwards)."""
        self.hands.set_placement(placement)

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
        return percept(outcomes, self._n_actions, self._input_size, self._location, self.hands.cell, self.frame)

    def locations(self) -> np.ndarray:
        return self._location.copy()


def percept(
    outcomes: Sequence[Outcome | None],
    n_actions: int,
    input_size: int,
    location: np.ndarray,
    cell: float = 0.05,
    frame: str = "object",
) -> Percept:
    """x(t) from what each physical hand felt; ``location`` is updated in place (ground truth).

    With ``frame="world"`` the last ``3 * WORLD_CELLS`` entries code the palm's world position."""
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
        if frame == "world":
            cells = np.clip(np.floor(out.palm_position / cell).astype(int) + WORLD_CELLS // 2, 0, WORLD_CELLS - 1)
            x[b, input_size - 3 * WORLD_CELLS + np.arange(3) * WORLD_CELLS + cells] = 1.0
        if out.location is not None:
            location[b] = out.location
    return Percept(allowed=allowed, x=x)
