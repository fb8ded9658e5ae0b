"""Worlds that step on a transition table: the reference rules compiled, or a physics-checked table."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from haptics.interface import Automaton, Percept, Start
from haptics.objects.box import Box
from haptics.rules.hands import rules_for
from haptics.rules.table import REFUSED, TransitionTable, compile_rules
from haptics.worlds.base import BoxWorld


class TableWorld(BoxWorld):
    """A batch of hands stepping on one transition table, each with its own landmarks.

    Implements ``haptics.interface.World`` (and ``Snapshots``).
    """

    def __init__(self, obj: Box, table: TransitionTable, landmarks: Sequence[np.ndarray]):
        has_joint = table.bent is not None
        self._state_bits = np.concatenate(
            ([table.bent[:, None]] if has_joint else []) + [table.contacts], axis=1
        ).astype(np.float64)
        super().__init__(obj, landmarks, table, self._state_bits.shape[1])
        p = obj.n_locations
        # bit[b, location] = index of that location's landmark bit for hand b, or -1.
        self._bit = np.full((self.batch_size, p + 1), -1, dtype=np.int64)  # column p: "in the air"
        for b, lm in enumerate(self._landmarks):
            self._bit[b, lm] = np.arange(lm.size)
        self._touched = np.where(table.touched < 0, p, table.touched)
        self.state = np.full(self.batch_size, table.start, dtype=np.int64)

    def reset(
        self, start: Start, rngs: Sequence[np.random.Generator] | None = None, rows: np.ndarray | None = None
    ) -> None:
        which, ids = self._start_states(start, rngs, rows)
        self.state[which] = ids

    def snapshot(self) -> dict[str, np.ndarray]:
        """The world's whole mutable state (for checkpoints)."""
        return {"state": self.state.copy()}

    def restore(self, snapshot: dict[str, np.ndarray]) -> None:
        state = np.asarray(snapshot["state"], dtype=np.int64)
        if state.shape != self.state.shape or state.min() < 0 or state.max() >= self.table.n_states:
            raise ValueError(
                f"a snapshot of another world: state shape {state.shape}, ids {state.min()}..{state.max()}"
            )
        self.state = state.copy()

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> Percept:
        actions = self._checked(actions)
        active = np.ones(self.batch_size, bool) if active is None else np.asarray(active, bool)
        nxt = self.table.next[self.state, actions]
        allowed = active & (nxt != REFUSED)
        events = actions if self.table.slip is None else self.table.slip[self.state, actions]
        self.state = np.where(allowed, nxt, self.state)
        return Percept(allowed=allowed, x=self.inputs(events, allowed))

    def inputs(self, events: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """x(t) for the current states after actions felt as ``events``, zero except in ``rows``.

        An event of -1 (a motion that matched no action) leaves the one-hot part empty.
        """
        b = np.arange(self.batch_size)
        x = np.zeros((self.batch_size, self._input_size))
        felt = events >= 0
        x[b[felt], events[felt]] = 1.0
        a, s = self._n_actions, self._state_bits.shape[1]
        x[:, a : a + s] = self._state_bits[self.state]
        if self.n_landmarks:
            for segment in range(2):
                bit = self._bit[b, self._touched[self.state, segment]]
                hit = bit >= 0
                x[b[hit], a + s + bit[hit]] = 1.0
        x[~rows] = 0.0
        return x

    def locations(self) -> np.ndarray:
        return self.table.location[self.state].copy()

    def automaton(self) -> Automaton:
        """This world as arrays, for learners that step hands in a fused loop (see ``Automaton``)."""
        self.state = np.ascontiguousarray(self.state, dtype=np.int64)
        as_int = lambda a: None if a is None else np.ascontiguousarray(a, dtype=np.int64)  # noqa: E731
        return Automaton(
            next=as_int(self.table.next),
            slip=as_int(self.table.slip),
            state_bits=np.ascontiguousarray(self._state_bits, dtype=np.float64),
            touched=as_int(self._touched),
            location=as_int(self.table.location),
            bit=as_int(self._bit),
            start=int(self.table.start),
            state=self.state,
        )


def reference_world(obj: Box, hand: str, landmarks: Sequence[np.ndarray]) -> TableWorld:
    """The exact rules of docs/model.md, compiled, for a batch of hands."""
    return TableWorld(obj, compile_rules(rules_for(hand, obj)), landmarks)
