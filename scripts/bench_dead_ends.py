"""Benchmark: what the trap rule (``learning.dead_ends``) costs an exploration.

The baseline, in the same process, is the same exploration with the old rule alone (a hand is at
a dead end only when every action was refused since it last moved): ``DeadEnds`` reduced to its
``tried`` mask. On the boxes the two runs are the same run (no box is a trap), so the ratio is
the rule's bookkeeping alone. Usage: python scripts/bench_dead_ends.py [--steps N] [--seeds K] [--repeats R]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from haptics.objects import draw_landmarks, parse_object
from haptics.worlds import reference_world
from learning import dead_ends
from learning.explore import ExploreConfig, explore


class OldRule(dead_ends.DeadEnds):
    """The dead end of every action refused, and nothing else."""

    def trapped(self) -> np.ndarray:
        return np.zeros(len(self.tried), bool)

    def record(self, action, allowed, x, active) -> None:
        rows = np.flatnonzero(active)
        self.tried[rows, action[rows]] = True
        self.tried[rows[allowed[rows]]] = False


def rate(seeds: list[int], steps: int) -> tuple[float, np.ndarray]:
    obj = parse_object("cube")

    def make(rngs):
        return reference_world(obj, "articulated", [draw_landmarks(obj.n_locations, 4, r) for r in rngs])

    start = time.perf_counter()
    result = explore(make, seeds, ExploreConfig(steps=steps, window=min(1000, steps), heldout_steps=0))
    return len(seeds) * steps / (time.perf_counter() - start), result.online_trace.location


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    seeds = list(range(args.seeds))
    new_rule = dead_ends.DeadEnds
    import learning.explore as explore_module

    old = new = 0.0
    for _ in range(args.repeats):  # alternated, the best of each: warming up favours neither
        explore_module.DeadEnds = OldRule
        r, old_walk = rate(seeds, args.steps)
        old = max(old, r)
        explore_module.DeadEnds = new_rule
        r, new_walk = rate(seeds, args.steps)
        new = max(new, r)
    print(f"cube, {args.seeds} seeds x {args.steps} steps, MSOM: old rule {old:.0f} seed-steps/s")
    same = np.array_equal(old_walk, new_walk)
    print(f"with the trap rule {new:.0f} seed-steps/s: ratio {new / old:.2f} (the same walks: {same})")


if __name__ == "__main__":
    main()
