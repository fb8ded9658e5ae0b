"""Benchmark: environment steps per second through the Gymnasium interfaces.

Baseline: the bare ``World.step`` loop of one hand, in the same process. Then one
``haptics/Reach-v0`` environment, ``gymnasium.vector.SyncVectorEnv`` and ``AsyncVectorEnv``
of ``--envs`` copies, and (``--physics``) one environment on the MuJoCo world. Printed: steps
per second (environment steps, summed over the copies) and the ratio to the baseline.
Usage:
    python scripts/bench_envs.py [--steps 20000] [--envs 2] [--physics 300]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import studies.envs  # noqa: F401 - registers the environments
from haptics.worlds import WorldFactory, WorldSpec


def rate(n: int, run) -> float:
    start = time.perf_counter()
    run()
    return n / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="steps per measurement (default 20000)")
    parser.add_argument("--envs", type=int, default=2, help="copies in the vector environments (default 2)")
    parser.add_argument("--physics", type=int, default=300, help="steps on the MuJoCo world (0: skip)")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    actions = rng.integers(10, size=(args.steps, args.envs))

    world = WorldFactory(WorldSpec())([np.random.default_rng(0)])
    world.reset("rl")

    def bare():
        for a in actions[:, 0]:
            world.step(np.array([a]))
            if world.locations()[0] == world.goal():
                world.reset("rl")

    base = rate(args.steps, bare)
    rows = [("World.step loop, 1 hand (baseline)", base)]

    def single(env, n):
        env.reset(seed=0)
        for a in actions[:n, 0]:
            _, _, term, trunc, _ = env.step(int(a))
            if term or trunc:
                env.reset()

    env = gym.make("haptics/Reach-v0")
    rows.append(("gymnasium.make('haptics/Reach-v0')", rate(args.steps, lambda: single(env, args.steps))))
    env = gym.make("haptics/Reach-v0", observation="msom")
    rows.append(("... observation='msom'", rate(args.steps, lambda: single(env, args.steps))))
    for kind in ("sync", "async"):
        make = [lambda: gym.make("studies.envs:haptics/Reach-v0")] * args.envs  # imports the module in workers
        vec = gym.vector.SyncVectorEnv(make) if kind == "sync" else gym.vector.AsyncVectorEnv(make, context="spawn")
        vec.reset(seed=0)
        n = args.steps // args.envs

        def stepped(vec=vec, n=n):
            for a in actions[:n]:
                vec.step(a)

        rows.append((f"{type(vec).__name__}, {args.envs} envs", rate(n * args.envs, stepped)))
        vec.close()
    if args.physics:
        env = gym.make("haptics/Reach-v0", world="mujoco")
        rows.append(("... world='mujoco'", rate(args.physics, lambda: single(env, args.physics))))
    width = max(len(r[0]) for r in rows)
    print(f"{'path':<{width}}  {'steps/s':>10}  {'ratio':>6}")
    for name, r in rows:
        print(f"{name:<{width}}  {r:>10.0f}  {r / base:>6.3f}")


if __name__ == "__main__":
    main()
