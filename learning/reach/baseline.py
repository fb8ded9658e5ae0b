"""The baseline of section 5.3: a random walk with memory of its shortest walk so far."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from haptics.interface import World
from learning.seeding import streams


def random_walk_with_memory(
    make_world: Callable[[int], World], seeds: Sequence[int], epochs: int, max_attempts: int, chunk: int = 500
) -> tuple[np.ndarray, np.ndarray]:
    """The baseline of section 5.3: attempts and reward per epoch, ``[B, epochs]`` each.

    Each epoch is a walk of uniformly random actions (every attempt counts, allowed or not)
    from the RL start until the goal or ``max_attempts``. The agent remembers its shortest
    walk so far and follows it whenever the new walk is longer, so its steps never increase.
    ``make_world(n)`` gives ``n`` hands; ``chunk`` epochs of every seed are walked at once.
    """
    rngs = [streams(int(s)).baseline for s in seeds]
    batch = len(seeds)
    walked = np.full((batch, epochs), max_attempts, dtype=np.int64)
    reached = np.zeros((batch, epochs), bool)
    for first in range(0, epochs, chunk):
        n = min(chunk, epochs - first)
        world = make_world(batch * n)
        world.reset("rl")
        goal = world.goal()
        n_actions = len(world.action_names)
        acts = np.stack([rng.integers(n_actions, size=(n, max_attempts)) for rng in rngs]).reshape(
            batch * n, max_attempts
        )
        steps = np.full(batch * n, max_attempts, dtype=np.int64)
        done = np.zeros(batch * n, bool)
        for t in range(max_attempts):
            world.step(acts[:, t], active=~done)
            hit = ~done & (world.locations() == goal)
            steps[hit] = t + 1
            done |= hit
            if done.all():
                break
        walked[:, first : first + n] = steps.reshape(batch, n)
        reached[:, first : first + n] = done.reshape(batch, n)
    best = np.minimum.accumulate(np.where(reached, walked, max_attempts + 1), axis=1)
    ever = np.logical_or.accumulate(reached, axis=1)
    attempts = np.where(ever, best, max_attempts)
    reward = np.where(ever, 2 - attempts, -max_attempts)  # +1 at the goal, -1 for each other attempt
    return attempts.astype(np.int32), reward.astype(np.int32)
