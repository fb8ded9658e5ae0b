"""One seed, independent random streams for every part of a run.

Each seed's streams depend on that seed alone, so a seed gives the same run whether it is
run alone or in a batch with others.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class Streams:
    """The random streams of one seed."""

    landmarks: np.random.Generator
    """Draws the landmark squares."""
    start: np.random.Generator
    """Draws the exploration start state."""
    actions: np.random.Generator
    """Samples actions during exploration."""
    msom: np.random.Generator
    """Initialises the MSOM weights."""
    generator_seed: int
    """Seeds the torch initialisation of the next-action generator."""
    heldout: np.random.Generator
    """Start and action sampling of the held-out evaluation."""
    rl: np.random.Generator
    """Action sampling during goal-oriented learning."""
    network_seed: int
    """Seeds the torch initialisation of actor and critic."""
    baseline: np.random.Generator
    """Draws the random walk with memory's actions."""


def streams(seed: int) -> Streams:
    if seed < 0:
        raise ValueError(f"seeds must be non-negative, got {seed}")
    seq = np.random.SeedSequence(seed)
    # spawn(n) gives the same first children for any n: adding a stream keeps the others.
    land, start, actions, msom, gen, held, rl, net, base = seq.spawn(9)
    return Streams(
        landmarks=np.random.default_rng(land),
        start=np.random.default_rng(start),
        actions=np.random.default_rng(actions),
        msom=np.random.default_rng(msom),
        generator_seed=int(gen.generate_state(1)[0]),
        heldout=np.random.default_rng(held),
        rl=np.random.default_rng(rl),
        network_seed=int(net.generate_state(1)[0]),
        baseline=np.random.default_rng(base),
    )
