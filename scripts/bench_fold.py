"""Benchmark: the folding learner's fit against the clone HMM's, on the same walk, one core.

The walk is uniformly random tries on the reference rules (the refused ones told to the folding
learner, as the exploration loop tells them), fed to both learners as x(t); each fits once at
the end. The baseline is the clone HMM's Baum-Welch fit with its default 40 sweeps and 400
clones, timed in the same process. Prints both times, their ratio and the folding learner's
states found. Usage:
    python scripts/bench_fold.py [--steps 10000] [--object cube] [--hand articulated] [--landmarks 4]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from haptics.objects import draw_landmarks, parse_object
from haptics.worlds import reference_world
from learning.learners.clone import CloneConfig, CloneHMM
from learning.learners.fold import FoldConfig, FoldLearner


def feed(obj: str, hand: str, landmarks: int, steps: int, seed: int = 0) -> tuple[CloneHMM, FoldLearner]:
    """Both learners, each having felt the same walk of ``steps`` steps (no fit yet)."""
    shape = parse_object(obj)
    rng = np.random.default_rng(seed)
    world = reference_world(shape, hand, [draw_landmarks(shape.n_locations, landmarks, rng)])
    world.reset("random", [rng])
    n_events = len(world.action_names)
    clone = CloneHMM(CloneConfig(first_fit=steps + 1), world.input_size, n_events, [rng])
    folding = FoldLearner(FoldConfig(first_fit=steps + 1), world.input_size, n_events, [rng])
    while len(folding.felt[0]) < steps:
        action = rng.integers(n_events, size=1)
        percept = world.step(action)
        if percept.allowed[0]:
            clone.step(percept.x)
            folding.step(percept.x)
        else:
            folding.refused(action, np.array([True]))
    return clone, folding


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--object", default="cube")
    parser.add_argument("--hand", default="articulated")
    parser.add_argument("--landmarks", type=int, default=4)
    args = parser.parse_args()
    clone, folding = feed(args.object, args.hand, args.landmarks, args.steps)
    times = {}
    for name, learner in (("clone", clone), ("fold", folding)):
        start = time.perf_counter()
        learner._refit(0)
        times[name] = time.perf_counter() - start
    states = len(folding.models[0].prior)
    print(f"fit of {args.steps} steps: {args.object} {args.hand} K={args.landmarks}, one core")
    print(f"  clone HMM, 400 clones, 40 EM sweeps (baseline): {times['clone']:7.2f} s")
    print(f"  folding learner ({states} states kept):{' ' * max(1, 11 - len(str(states)))}{times['fold']:7.2f} s")
    print(f"  ratio clone / fold: {times['clone'] / times['fold']:.2f}x")


if __name__ == "__main__":
    main()
