"""Benchmark: stage-2 seed-steps per second of the fast paths against the plain loop.

All start from the same frozen state (stage 1 run once, for every seed) on the cube: the
compiled loop (``learning.reach.compiled``, one C loop per hand, hands on all cores), the batched torch
step (``learning.reach.stage2.stage2_step``, one thread) and the plain loop (``learning.reach.naive.run_naive``:
one seed at a time, torch modules and autograd), the reference the tests hold both to. Usage:
    python scripts/bench_reach.py [--seeds 30] [--epochs 300] [--torch-epochs 60] [--naive-seeds 2]
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import time

import numpy as np
import torch

from haptics.objects import draw_landmarks, parse_object
from haptics.worlds import reference_world
from learning.reach import ReachConfig, freeze, new_state, run, run_naive, stage1_step
from learning.reach import compiled as fused
from learning.seeding import streams


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument("--epochs", type=int, default=300, help="stage-2 epochs per seed, compiled loop")
    parser.add_argument("--torch-epochs", type=int, default=60, help="stage-2 epochs per seed, torch step")
    parser.add_argument("--naive-seeds", type=int, default=2, help="seeds the slow plain loop runs")
    parser.add_argument("--mode", default="paper")
    args = parser.parse_args()
    torch.set_num_threads(1)
    obj = parse_object("cube")
    seeds = list(range(args.seeds))
    landmarks = [draw_landmarks(24, 0, streams(s).landmarks) for s in seeds]
    world = reference_world(obj, "articulated", landmarks)
    world.reset("rl")
    config = ReachConfig(epochs=50 + args.epochs, representation_epochs=50, mode=args.mode)
    state = new_state(world, seeds, config)
    while (state.epoch < config.representation_epochs).any():
        stage1_step(state, world, world.goal())
    freeze(state)
    fused.library()  # compile (or load) the kernel before the clock starts
    frozen, frozen_world = copy.deepcopy(state), copy.deepcopy(world)

    def rate(result, started, epochs=None):
        done = result.attempts[:, 50 : None if epochs is None else 50 + epochs]
        return done.sum() / (time.perf_counter() - started)

    start = time.perf_counter()
    compiled = run(state, world, compiled=True)
    compiled_rate = rate(compiled, start)

    short = dataclasses.replace(config, epochs=50 + args.torch_epochs)
    batched = copy.deepcopy(frozen)
    batched.config = short
    start = time.perf_counter()
    torch_result = run(batched, copy.deepcopy(frozen_world), compiled=False)
    torch_rate = rate(torch_result, start)

    k = args.naive_seeds
    twin = copy.deepcopy(frozen)
    twin.config = short
    twin.seeds, twin.epoch = twin.seeds[:k], twin.epoch[:k]
    start = time.perf_counter()
    naive = run_naive(twin, [reference_world(obj, "articulated", [landmarks[b]]) for b in range(k)])
    naive_rate = rate(naive, start)
    n = 50 + args.torch_epochs
    same = np.array_equal(compiled.attempts[:k, :n], naive.attempts[:k, :n]) and np.array_equal(
        torch_result.attempts[:k], naive.attempts[:k]
    )
    print(f"reach stage 2 on the cube, {args.mode} mode, {args.seeds} seeds")
    print(f"  compiled loop, {fused.workers()} threads, {args.epochs} epochs: {compiled_rate:10.0f} seed-steps/s")
    print(f"  batched torch step, 1 thread, {args.torch_epochs} epochs:  {torch_rate:10.0f} seed-steps/s")
    print(f"  plain autograd loop, {k} seeds, {args.torch_epochs} epochs:   {naive_rate:10.0f} seed-steps/s")
    ratios = f"compiled / plain: {compiled_rate / naive_rate:.1f}x   torch / plain: {torch_rate / naive_rate:.1f}x"
    print(f"  ratio {ratios}")
    print(f"  same trajectories over the first {args.torch_epochs} epochs: {same}")


if __name__ == "__main__":
    main()
