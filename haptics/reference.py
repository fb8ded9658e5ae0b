"""Worlds that step on a transition table: the reference rules compiled, or a checked table."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from haptics.box import Box
from haptics.rules import rules_for
from haptics.table import REFUSED, TransitionTable, compile_rules
from haptics.world import Automaton, Percept, Start, Surface


def box_surface(box, landmarks: Sequence[np.ndarray]) -> Surface:
    """The metrics' view of an object (a box, a polycube, a curved ``PatchedMesh``): location
    names, geodesic distances, each hand's symmetry orbits."""
    orbits: dict[tuple[int, ...], np.ndarray] = {}
    for lm in landmarks:
        key = tuple(int(x) for x in lm)
        if key not in orbits:
            orbits[key] = box.symmetry_orbits(key)
    return Surface(
        names=box.names,
        geodesic=box.geodesic(),
        orbits=[orbits[tuple(int(x) for x in lm)] for lm in landmarks],
    )


def check_landmarks(box: Box, landmarks: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Validated landmark sets: one per hand, each of distinct ids, all of one size."""
    if len(landmarks) < 1:
        raise ValueError("a world needs at least one hand (one landmark set per hand)")
    out = [np.asarray(lm, dtype=np.int64) for lm in landmarks]
    sizes = {len(lm) for lm in out}
    if len(sizes) != 1:
        raise ValueError(f"every hand needs the same number of landmarks, got {sorted(sizes)}")
    p = box.n_locations
    for lm in out:
        if lm.size and (lm.min() < 0 or lm.max() >= p or len(set(lm.tolist())) != lm.size):
            raise ValueError(f"landmarks must be distinct location ids in 0..{p - 1}, got {lm}")
    return out


class HandsWorld:
    """What every world shares: each hand's landmarks, the metrics' surface, the layout of x(t)
    (one-hot event ++ state bits ++ landmark bits), and the checks of its inputs."""

    def __init__(self, box, landmarks: Sequence[np.ndarray], actions: tuple[str, ...], state_bits: int, surface):
        """``surface(landmarks)`` gives the metrics' ``Surface`` for the checked landmark sets."""
        self.box = box
        self._landmarks = check_landmarks(box, landmarks)
        self.n_landmarks = len(self._landmarks[0])
        self._actions = tuple(actions)
        self._n_actions = len(actions)
        self._input_size = self._n_actions + state_bits + self.n_landmarks
        self._surface = surface(self._landmarks)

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
    """A world on a box (or polycube) whose hands' states are those of a transition table."""

    def __init__(self, box: Box, landmarks: Sequence[np.ndarray], table: TransitionTable, state_bits: int):
        super().__init__(box, landmarks, table.actions.names, state_bits, lambda lm: box_surface(box, lm))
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


class TableWorld(BoxWorld):
    """A batch of hands stepping on one transition table, each with its own landmarks.

    Implements ``haptics.world.World``.
    """

    def __init__(self, box: Box, table: TransitionTable, landmarks: Sequence[np.ndarray]):
        has_joint = table.bent is not None
        self._state_bits = np.concatenate(
            ([table.bent[:, None]] if has_joint else []) + [table.contacts], axis=1
        ).astype(np.float64)
        super().__init__(box, landmarks, table, self._state_bits.shape[1])
        p = box.n_locations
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


def reference_world(box: Box, hand: str, landmarks: Sequence[np.ndarray]) -> TableWorld:
    """The exact rules of MODEL.md, compiled, for a batch of hands."""
    return TableWorld(box, compile_rules(rules_for(hand, box)), landmarks)
