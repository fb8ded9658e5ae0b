"""The ``World`` interface: the one door through which a learner reaches any world.

A world holds a batch of independent hands (one per seed), each on its own copy of the object
with its own landmarks. It turns a batch of actions into percepts: whether each action was
allowed and, where it was, the input vector x(t) (docs/model.md section 4). The ground-truth
location is read apart, by observers such as the metrics, never from a percept.

This module imports nothing of the project: ``learning`` imports it and nothing else of
``haptics``, so that the learner cannot tell one world from another.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Literal, Protocol

import numpy as np

Start = Literal["random", "rl"]
"""Where ``World.reset`` puts a hand: a uniformly drawn reachable state, or the RL start."""


SHAPE_ACTIONS = frozenset({"bend_finger", "unbend_finger", "unbend_palm", "bend_palm"})
"""The actions, by name, that move the hand's joints only: it changes its shape, its palm neither
slides nor turns (``haptics.rules.actions`` names them; a hand knows which of its own commands
these are)."""


class NoActionAllowed(RuntimeError):
    """A hand reached a state in which no action is allowed (the world is broken)."""


@dataclasses.dataclass(frozen=True)
class Percept:
    """What the hands feel after trying a batch of actions."""

    allowed: np.ndarray
    """``[B]`` bool: whether each hand's action was possible (refused ones changed nothing)."""
    x: np.ndarray
    """``[B, m]`` float 0/1 input vectors; rows of refused or inactive hands are all zero."""


@dataclasses.dataclass(frozen=True)
class Surface:
    """The object's locations as the metrics see them (never shown to the learner)."""

    names: tuple[str, ...]
    """Readable name of each location, e.g. ``"(+z, 0, 1)"``."""
    geodesic: np.ndarray
    """``[p, p]`` geodesic distances between locations, in squares."""
    orbits: Sequence[np.ndarray]
    """Per hand: the symmetry-orbit label of each location given that hand's landmarks."""

    @property
    def n_locations(self) -> int:
        return len(self.names)


@dataclasses.dataclass(frozen=True)
class Automaton:
    """A world whose hands step on one transition table, as plain arrays.

    Worlds that are tables (the reference rules, a physics-checked table) offer this through
    an optional ``automaton()`` method, so that a learner may step its hands in a fused loop
    of its own: an attempt of action ``a`` by a hand in state ``s`` goes to ``next[s, a]``
    (refused where that is -1) and is felt as event ``slip[s, a]`` (``a`` itself when ``slip``
    is None; -1: no event); the input x(t) after it is one-hot(event, A) ++
    ``state_bits[s']`` ++ the landmark bits ``bit[b, touched[s', 0 or 1]]`` (-1: none).
    """

    next: np.ndarray
    """``[S, A]`` int64 next state, -1 where refused."""
    slip: np.ndarray | None
    """``[S, A]`` int64 felt event, or None."""
    state_bits: np.ndarray
    """``[S, sb]`` float64 the state part of x(t)."""
    touched: np.ndarray
    """``[S, 2]`` int64 location under palm and finger; ``bit.shape[1] - 1`` in the air."""
    location: np.ndarray
    """``[S]`` int64 ground-truth location (for the reward)."""
    bit: np.ndarray
    """``[B, p + 1]`` int64 index of each location's landmark bit for each hand, -1 for none."""
    start: int
    """The RL start state."""
    state: np.ndarray
    """``[B]`` int64 the hands' current states: the world's own array, stepped in place."""


class World(Protocol):
    """A batch of hands on an object."""

    @property
    def action_names(self) -> tuple[str, ...]:
        """The hand's actions, in output-unit order."""
        ...

    @property
    def input_size(self) -> int:
        """Length m of x(t)."""
        ...

    @property
    def batch_size(self) -> int:
        """Number of independent hands B."""
        ...

    @property
    def surface(self) -> Surface: ...

    def reset(
        self, start: Start, rngs: Sequence[np.random.Generator] | None = None, rows: np.ndarray | None = None
    ) -> None:
        """Put hands at their start: all, or those where ``rows`` is true.

        ``"random"`` draws one state per reset hand from its generator in ``rngs`` (one per hand).
        """
        ...

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> Percept:
        """Try ``actions[b]`` for each active hand ``b`` (all when ``active`` is None)."""
        ...

    def locations(self) -> np.ndarray:
        """``[B]`` ground-truth location of each hand: for observers only."""
        ...

    def goal(self) -> int:
        """Location id of the RL goal."""
        ...


class Snapshots(Protocol):
    """What a world that can be checkpointed offers beside ``World``: its whole mutable state
    as plain arrays, and a way back to it (the same world, built from the same spec)."""

    def snapshot(self) -> dict[str, np.ndarray]: ...

    def restore(self, snapshot: dict[str, np.ndarray]) -> None: ...
