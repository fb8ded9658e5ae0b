"""The world's true structure, for observers (issue 19): how many states a learner of the object
would have to find, and how long a past it would need to know where it is.

A table world (the reference rules or a physics-checked table) is a deterministic automaton
with observations: an action from a hand state is refused or leads to one next state, felt as
one event, and what the hand feels there (the state part of x(t): bent bit, contacts, landmark
bits) is a function of the state. Its **minimal quotient** merges the states that no sequence
of actions can tell apart (Moore's partition refinement on the partial automaton: the same
feeling, and for every action the same event and equivalent next states, or refused alike).
A learner that recovers the world's structure exactly recovers this quotient; the symmetry
ceiling of ``learning.metrics`` assumes that it is the object's symmetry orbits, and on boxes
it is (tested). **Localisation by the past**: along a random walk, how often the last ``k``
steps felt (events and feelings, and that the actions taken were allowed) leave the hand in
one class of the quotient, whatever state it started from: the history a filter with the true
model needs. The quotient tells states apart by the actions refused there too, which a learner
is not shown (x(t) follows allowed actions only): where only walls tell squares apart (the palm
alone on a bare polycube), the quotient has many classes and the past fixes none. None of this is
given to a learner; it reads the hidden state.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from haptics.interface import Automaton


@dataclasses.dataclass(frozen=True)
class Structure:
    """One hand's world as a labelled automaton: ``next[q, a]`` (-1: refused), the event felt
    ``event[q, a]`` (-1: none), and the feeling's id ``symbol[q]`` of each state."""

    next: np.ndarray
    event: np.ndarray
    symbol: np.ndarray
    location: np.ndarray
    start: int

    @property
    def n_states(self) -> int:
        return len(self.symbol)


def structure_of(automaton: Automaton, hand: int = 0) -> Structure:
    """Hand ``hand``'s world (its landmarks) from a table world's ``automaton()``."""
    n_states, n_actions = automaton.next.shape
    event = np.tile(np.arange(n_actions), (n_states, 1)) if automaton.slip is None else automaton.slip
    bit = automaton.bit[hand]
    n_bits = int(bit.max()) + 1
    feel = np.zeros((n_states, automaton.state_bits.shape[1] + n_bits), dtype=np.int64)
    feel[:, : automaton.state_bits.shape[1]] = automaton.state_bits > 0.5
    for pad in range(automaton.touched.shape[1]):
        b = bit[automaton.touched[:, pad]]
        hit = b >= 0
        feel[np.flatnonzero(hit), automaton.state_bits.shape[1] + b[hit]] = 1
    _, symbol = np.unique(feel, axis=0, return_inverse=True)
    return Structure(
        next=automaton.next.copy(), event=np.where(automaton.next >= 0, event, -1), symbol=symbol.ravel(),
        location=automaton.location.copy(), start=int(automaton.start),
    )  # fmt: skip


class NotesHiddenStates:
    """A learner mixin for observers (put it first among the bases): the world's hidden state at
    every step the learner learns from, per hand in ``true``. The learner itself never reads it."""

    def __init__(self, world, *args):
        super().__init__(*args)
        self.world = world
        self.true: list[list[int]] = [[] for _ in range(self.batch_size)]

    def step(self, x, active=None):
        if self.learning:
            rows = np.ones(self.batch_size, bool) if active is None else np.asarray(active, bool)
            for b in np.flatnonzero(rows):
                self.true[b].append(int(self.world.state[b]))
        return super().step(x, active)


def minimal_quotient(world: Structure) -> np.ndarray:
    """The class of each state in the coarsest partition that keeps what the hand can feel:
    states of one class feel the same, and every action from them is refused alike or felt as
    the same event and leads to one class."""
    classes = world.symbol.copy()
    while True:
        nxt = np.where(world.next >= 0, classes[np.maximum(world.next, 0)], -1)
        signature = np.concatenate([classes[:, None], world.event, nxt], axis=1)
        _, refined = np.unique(signature, axis=0, return_inverse=True)
        refined = refined.ravel()
        if refined.max() == classes.max():  # as many classes as before (both labelled 0..n-1): stable
            return refined
        classes = refined


def localisation(
    world: Structure, classes: np.ndarray, ks: Sequence[int], steps: int, rng: np.random.Generator, every: int = 7
) -> dict[int, float]:
    """For each ``k`` in ``ks``: over a walk of ``steps`` uniformly random allowed actions from
    the RL start, the share of the times (one in ``every``) whose last ``k`` steps felt leave
    exactly one class of ``classes`` possible, from any state that felt the same ``k`` steps
    before."""
    state, path = world.start, []
    for _ in range(steps):
        allowed = np.flatnonzero(world.next[state] >= 0)
        a = int(rng.choice(allowed))
        path.append((a, int(world.event[state, a]), state := int(world.next[state, a])))
    out = {}
    for k in ks:
        fixed = n = 0
        for end in range(max(ks), steps, every):
            start = path[end - k][2]
            maybe = np.flatnonzero(world.symbol == world.symbol[start])
            for a, e, q in path[end - k + 1 : end + 1]:
                to = world.next[maybe, a]
                keep = (to >= 0) & (world.event[maybe, a] == e)
                maybe = to[keep]
                maybe = np.unique(maybe[world.symbol[maybe] == world.symbol[q]])
            fixed += len(np.unique(classes[maybe])) == 1
            n += 1
        out[k] = fixed / max(1, n)
    return out
