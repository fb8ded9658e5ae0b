"""Benchmark: stage-2 seed-steps per second of the batched fast path against the plain loop.

Both start from the same frozen state (stage 1 run once, for every seed) on the cube; the
plain loop (``learning.reach.run_naive``: one seed at a time, torch modules and autograd) is
the reference the tests hold the fast path to. Usage:
    python scripts/bench_reach.py [--seeds 30] [--epochs 60] [--naive-seeds 2]
"""

from __future__ import annotations

import argparse
import copy
import time

import numpy as np
import torch

from haptics.box import draw_landmarks, parse_object
from haptics.reference import reference_world
from learning.reach import ReachConfig, freeze, new_state, run, run_naive, stage1_step
from learning.seeding import streams


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument("--epochs", type=int, default=60, help="stage-2 epochs per seed")
    parser.add_argument("--naive-seeds", type=int, default=2, help="seeds the slow plain loop runs")
    parser.add_argument("--mode", default="paper")
    args = parser.parse_args()
    torch.set_num_threads(1)
    box = parse_object("cube")
    seeds = list(range(args.seeds))
    landmarks = [draw_landmarks(24, 0, streams(s).landmarks) for s in seeds]
    world = reference_world(box, "articulated", landmarks)
    world.reset("rl")
    config = ReachConfig(epochs=50 + args.epochs, representation_epochs=50, mode=args.mode)
    state = new_state(world, seeds, config)
    while (state.epoch < config.representation_epochs).any():
        stage1_step(state, world, world.goal())
    freeze(state)
    twin = copy.deepcopy(state)

    start = time.perf_counter()
    fast = run(state, world)
    fast_rate = fast.attempts[:, 50:].sum() / (time.perf_counter() - start)

    k = args.naive_seeds
    twin.seeds, twin.epoch = twin.seeds[:k], twin.epoch[:k]
    start = time.perf_counter()
    naive = run_naive(twin, [reference_world(box, "articulated", [landmarks[b]]) for b in range(k)])
    naive_rate = naive.attempts[:k, 50:].sum() / (time.perf_counter() - start)
    same = np.array_equal(fast.attempts[:k], naive.attempts[:k])
    print(f"reach stage 2 on the cube, {args.mode} mode, {args.epochs} epochs per seed, 1 thread")
    print(f"  fast path, {args.seeds} seeds batched: {fast_rate:10.0f} seed-steps/s")
    print(f"  plain autograd loop, {k} seeds:      {naive_rate:10.0f} seed-steps/s")
    print(f"  ratio fast / plain: {fast_rate / naive_rate:.1f}x   (same trajectories: {same})")


if __name__ == "__main__":
    main()
