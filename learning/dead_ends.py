"""Dead ends: where a hand is put elsewhere because nothing it can do there leads anywhere.

A hand knows two kinds of dead end by its own senses and commands alone:

- **Nothing allowed**: it has tried every action since it last moved and each was refused (a
  crevice, a spike of a curved object).
- **Trapped**: only its joints can move. Since its palm last slid or turned, only shape moves
  (``haptics.interface.SHAPE_ACTIONS``: bending or unbending the palm or the finger) were
  allowed, and at every configuration those moves took it to, as it felt there (x(t)), it has
  tried every action at least once. A refused action is refused again where nothing slid, so
  the hand can only go round the same few configurations for ever: a hand hanging on by its
  finger on a curved object, its palm in the air, whose every slide and turn loses the surface
  and whose palm swings back and forth. On the boxes and polycubes this does not happen (none
  was found in 12 000 tries on each of six of them, on the live physics).

``DeadEnds`` holds what a batch of hands needs for both, as arrays, so that a run can be
checkpointed between any two of its steps.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from haptics.interface import SHAPE_ACTIONS

SLOTS = 4
"""Configurations remembered since a hand last slid or turned; a hand that felt more than this
many is not trapped (it is going somewhere), and starts remembering afresh."""


class DeadEnds:
    """Per hand of a batch: the actions tried since it last moved, and the configurations its
    joints alone have taken it to since its palm last slid or turned."""

    def __init__(self, action_names: Sequence[str], batch: int, input_size: int):
        self.shape = np.array([n in SHAPE_ACTIONS for n in action_names], bool)
        """Per action, whether it moves the hand's joints only."""
        n_actions = len(action_names)
        self.tried = np.zeros((batch, n_actions), bool)
        """``[B, A]`` the actions tried since the hand last moved."""
        self.felt = np.zeros((batch, SLOTS, input_size), bool)
        """``[B, SLOTS, m]`` the configurations felt since the palm last slid or turned."""
        self.tried_at = np.zeros((batch, SLOTS, n_actions), bool)
        """``[B, SLOTS, A]`` the actions tried at each of them."""
        self.count = np.zeros(batch, dtype=np.int64)
        """``[B]`` how many of the slots are in use."""
        self.at = np.full(batch, -1, dtype=np.int64)
        """``[B]`` the slot the hand is at (-1: it has not felt where it is since it was put down)."""
        self._trapped = np.zeros(batch, bool)
        """``[B]`` ``trapped``, kept up to date by ``record``."""

    def nothing_allowed(self) -> np.ndarray:
        """``[B]`` whether every action has been tried since the hand last moved."""
        return self.tried.all(axis=1)

    def trapped(self) -> np.ndarray:
        """``[B]`` whether the hand's joints alone have moved it since its palm last slid or
        turned, and every action was tried at every configuration that took it to."""
        return self._trapped.copy()

    def stuck(self) -> np.ndarray:
        """``[B]`` whether the hand is at a dead end of either kind."""
        return self.tried.all(axis=1) | self._trapped

    def placed(self, rows: np.ndarray) -> None:
        """The hands in ``rows`` were put down elsewhere: nothing is known of where they are."""
        rows = np.asarray(rows, bool)
        self.tried[rows] = False
        self.count[rows] = 0
        self.at[rows] = -1
        self._trapped[rows] = False

    def record(self, action: np.ndarray, allowed: np.ndarray, x: np.ndarray, active: np.ndarray) -> None:
        """The active hands tried ``action``; ``allowed`` ones now feel ``x``."""
        rows = np.flatnonzero(active)
        here = rows[self.at[rows] >= 0]
        self.tried_at[here, self.at[here], action[here]] = True
        self.tried[rows, action[rows]] = True
        moved = rows[allowed[rows]]
        if moved.size:
            self.tried[moved] = False
            felt = np.asarray(x)[moved] > 0.5
            joints = self.shape[action[moved]]
            if joints.any():
                self._bent(moved[joints], felt[joints])
            fresh = moved[~joints]  # the palm slid or turned: a new start
            self._fresh(fresh, felt[~joints])
        self._update(here[~allowed[here]])  # those that moved were brought up to date above

    def _bent(self, bs: np.ndarray, felt: np.ndarray) -> None:
        """Hands ``bs`` moved their joints only, and now feel ``felt``."""
        used = np.arange(SLOTS)[None, :] < self.count[bs, None]
        same = (self.felt[bs] == felt[:, None]).all(axis=2) & used
        known = same.any(axis=1)
        self.at[bs[known]] = same[known].argmax(axis=1)  # a configuration felt before: there again
        new = ~known & (self.count[bs] < SLOTS)  # one more configuration
        b = bs[new]
        self.at[b] = self.count[b]
        self.felt[b, self.at[b]] = felt[new]
        self.tried_at[b, self.at[b]] = False
        self.count[b] += 1
        over = ~known & ~new  # more configurations than a trap has: going somewhere
        self._fresh(bs[over], felt[over])
        self._update(bs)

    def _fresh(self, bs: np.ndarray, felt: np.ndarray) -> None:
        self.felt[bs, 0] = felt
        self.tried_at[bs, 0] = False
        self.count[bs], self.at[bs] = 1, 0
        self._trapped[bs] = False

    def _update(self, bs: np.ndarray) -> None:
        """Whether hands ``bs``, which remember a configuration or more, are trapped now."""
        if bs.size:
            used = np.arange(SLOTS)[None, :] < self.count[bs, None]
            self._trapped[bs] = (self.count[bs] > 0) & (self.tried_at[bs].all(axis=2) | ~used).all(axis=1)

    def arrays(self) -> dict[str, np.ndarray]:
        """The state as arrays (``load`` reads them back)."""
        return {"felt": self.felt, "tried_at": self.tried_at, "count": self.count, "at": self.at}

    def load(self, arrays: dict[str, np.ndarray]) -> None:
        for k, v in arrays.items():
            current = getattr(self, k)
            if np.shape(v) != current.shape:
                raise ValueError(f"dead ends: {k} of shape {np.shape(v)}, expected {current.shape}")
            current[...] = v
        self._update(np.arange(len(self.count)))
