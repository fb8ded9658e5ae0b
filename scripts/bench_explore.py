"""Benchmark: exploration steps per second, one seed alone and 30 seeds as one batch.

The baseline is the single-seed run in the same process; the ratio says how much batching the
seeds buys. Usage: python scripts/bench_explore.py [--steps N] [--object cube] [--landmarks K]
"""

from __future__ import annotations

import argparse
import time

import torch

from haptics.objects import draw_landmarks, parse_object
from haptics.worlds import reference_world
from learning.explore import ExploreConfig, explore


def rate(obj, hand: str, landmarks: int, seeds: list[int], steps: int) -> float:
    """Seed-steps per second of online exploration (no held-out phase)."""

    def make(rngs):
        return reference_world(obj, hand, [draw_landmarks(obj.n_locations, landmarks, r) for r in rngs])

    config = ExploreConfig(steps=steps, window=min(1000, steps), heldout_steps=0)
    start = time.perf_counter()
    explore(make, seeds, config)
    return len(seeds) * steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--object", default="cube")
    parser.add_argument("--hand", default="articulated")
    parser.add_argument("--landmarks", type=int, default=4)
    parser.add_argument("--batch", type=int, default=30)
    args = parser.parse_args()
    torch.set_num_threads(1)
    obj = parse_object(args.object)
    one = rate(obj, args.hand, args.landmarks, [0], args.steps)
    many = rate(obj, args.hand, args.landmarks, list(range(args.batch)), args.steps)
    print(f"explore {obj.name} {args.hand} K={args.landmarks}, {args.steps} steps, 1 thread")
    print(f"  1 seed:          {one:10.0f} steps/s")
    print(f"  {args.batch} seeds batched: {many:10.0f} seed-steps/s ({many / args.batch:.0f} batched steps/s)")
    print(f"  ratio batched / single: {many / one:.1f}x")


if __name__ == "__main__":
    main()
