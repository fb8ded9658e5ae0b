"""Benchmark: the clone HMM's Baum-Welch fit, blocked expected counts against stepwise sums.

Both fit the same sequence (a random walk of the palm/finger hand on the cube with landmarks)
from the same random start. The baseline is the textbook E step, one outer product per step
(``fit(..., stepwise=True)``); the blocked fit sums each (event, symbol, symbol) block's
counts in one matrix product. Prints both times, their ratio and the largest difference in
the fitted transitions. Usage:
    python scripts/bench_clone.py [--steps 5000] [--units 400] [--iterations 5] [--landmarks 4]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from haptics.objects import draw_landmarks, parse_object
from haptics.worlds import reference_world
from learning.learners.clone import CloneConfig, CloneHMM, fit


def walk(obj: str, hand: str, landmarks: int, steps: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, int, int]:
    """(events, symbols, number of symbols, number of events) felt on a random walk."""
    shape = parse_object(obj)
    rng = np.random.default_rng(seed)
    world = reference_world(shape, hand, [draw_landmarks(shape.n_locations, landmarks, rng)])
    world.reset("random", [rng])
    n_events = len(world.action_names)
    first = world.step(np.array([0]))
    learner = CloneHMM(CloneConfig(first_fit=steps + 1), first.x.shape[1], n_events, [rng])
    while len(learner.felt[0]) < steps:
        percept = world.step(rng.integers(n_events, size=1))
        if percept.allowed[0]:
            learner.step(percept.x)
    return np.array(learner.events[0]), np.array(learner.felt[0]), len(learner.symbols[0]), n_events


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--units", type=int, default=400)
    parser.add_argument("--iterations", type=int, default=5)
    parser.add_argument("--object", default="cube")
    parser.add_argument("--hand", default="articulated")
    parser.add_argument("--landmarks", type=int, default=4)
    args = parser.parse_args()
    a, s, n_symbols, n_events = walk(args.object, args.hand, args.landmarks, args.steps)
    config = CloneConfig(units=args.units, iterations=args.iterations)
    times, models = {}, {}
    for stepwise in (True, False):
        start = time.perf_counter()
        models[stepwise] = fit(a, s, n_symbols, n_events, config, np.random.default_rng(1), stepwise=stepwise)
        times[stepwise] = time.perf_counter() - start
    gap = np.abs(models[True].T - models[False].T).max()
    print(f"clone HMM fit: {args.object} {args.hand} K={args.landmarks}, {args.steps} steps, "
          f"{n_symbols} feelings, {args.units} clones, {args.iterations} EM sweeps")  # fmt: skip
    print(f"  stepwise sums (baseline): {times[True]:8.2f} s")
    print(f"  blocked sums:             {times[False]:8.2f} s")
    print(f"  ratio stepwise / blocked: {times[True] / times[False]:.1f}x   (largest |dT| {gap:.1e})")


if __name__ == "__main__":
    main()
