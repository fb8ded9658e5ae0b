"""Worked example: stable-baselines3 PPO on the Gymnasium reach task, beside our actor-critic.

Needs the optional extra: ``pip install -e '.[rl]'``. For each seed, PPO learns on
``haptics/Reach-v0`` with the frozen MSOM pattern as its observation (the s_r our
actor-critic sees: the environment runs stage 1 of Algorithm 1 for the same seed, so both
learners start from the same representation). Both get the same budget of stage-2 attempts;
the figure is the median attempts per epoch over the last ``--last`` epochs inside that
budget, the median over seeds, beside the random walk with memory and the optimum.

    python scripts/sb3_reach.py                       # 5 seeds x 100 000 attempts
    python scripts/sb3_reach.py --seeds 1 --timesteps 3000 --json out.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--timesteps", type=int, default=100_000, help="stage-2 attempts per seed (default 100000)")
    p.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 (default 5)")
    p.add_argument("--landmarks", type=int, default=0, help="tactile landmarks (default 0)")
    p.add_argument(
        "--representation-epochs",
        type=int,
        default=50,
        help="stage-1 epochs that learn the MSOM both learners see (default 50, the paper's)",
    )
    p.add_argument("--mode", default="improved", choices=("paper", "improved"), help="our actor-critic's mode")
    p.add_argument("--last", type=int, default=100, help="epochs the figure is the median over (default 100)")
    p.add_argument("--json", type=Path, help="also write the result here")
    return p.parse_args(argv)


def budget_median(attempts: np.ndarray, budget: int, last: int) -> float:
    """Median attempts over the last ``last`` epochs that end within ``budget`` attempts."""
    ends = np.cumsum(attempts)
    inside = attempts[ends <= budget]
    return float(np.median(inside[-last:])) if inside.size else float("nan")


def ppo_attempts(seed: int, timesteps: int, landmarks: int, representation_epochs: int) -> np.ndarray:
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.monitor import Monitor

    import studies.envs  # noqa: F401 - registers the environments

    env = Monitor(
        gym.make(
            "haptics/Reach-v0",
            observation="msom",
            seed=seed,
            landmarks=landmarks,
            representation_epochs=representation_epochs,
        )
    )
    model = PPO("MlpPolicy", env, seed=seed, gamma=0.95, n_steps=1024, batch_size=64, ent_coef=0.01, verbose=0)
    model.set_logger(Logger(folder=None, output_formats=[]))  # the default makes an empty /tmp/SB3-* per run
    model.learn(total_timesteps=timesteps)
    return np.array(env.get_episode_lengths(), dtype=np.int64)


def ours(factory, seeds: list[int], timesteps: int, mode: str, representation_epochs: int) -> np.ndarray:
    from learning.reach import ReachConfig, reach

    epochs = representation_epochs + timesteps // 8 + 1  # an epoch is at least 8 attempts
    config = ReachConfig(epochs=epochs, representation_epochs=representation_epochs, mode=mode)
    result = reach(factory, seeds, config)
    return result.attempts[:, config.representation_epochs :]


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        print("stable-baselines3 is not installed: pip install -e '.[rl]'", file=sys.stderr)
        return 2
    from haptics.worlds import WorldFactory, WorldSpec
    from studies.pipeline import baseline, optimum

    factory = WorldFactory(WorldSpec(object="cube", landmarks=args.landmarks))
    seeds = list(range(args.seeds))
    started = time.perf_counter()
    ppo = []
    for s in seeds:
        t = time.perf_counter()
        lengths = ppo_attempts(s, args.timesteps, args.landmarks, args.representation_epochs)
        ppo.append(budget_median(lengths, args.timesteps, args.last))
        print(f"seed {s}: PPO {ppo[-1]:.1f} attempts ({len(lengths)} epochs, {time.perf_counter() - t:.0f} s)")
    t = time.perf_counter()
    ac_rows = ours(factory, seeds, args.timesteps, args.mode, args.representation_epochs)
    ac = [budget_median(row, args.timesteps, args.last) for row in ac_rows]
    ac_s = time.perf_counter() - t
    walk_attempts, _ = baseline(factory, seeds, args.timesteps // 8 + 1, 100)
    walk = [budget_median(row, args.timesteps, args.last) for row in walk_attempts]
    best = optimum(factory)
    result = {
        "timesteps": args.timesteps,
        "seeds": seeds,
        "landmarks": args.landmarks,
        "representation_epochs": args.representation_epochs,
        "optimum": best,
        "ppo": {"median_attempts": float(np.median(ppo)), "per_seed": ppo},
        "actor_critic": {"mode": args.mode, "median_attempts": float(np.median(ac)), "per_seed": ac, "wall_s": ac_s},
        "random_walk": {"median_attempts": float(np.median(walk)), "per_seed": walk},
        "wall_s": time.perf_counter() - started,
    }
    print(f"cube, {args.landmarks} landmarks, {args.timesteps} stage-2 attempts per seed, seeds {seeds}")
    print(f"median attempts per epoch over the last {args.last} epochs inside the budget (median over seeds):")
    print(f"  PPO (stable-baselines3, on the frozen MSOM pattern)  {result['ppo']['median_attempts']:.1f}")
    print(f"  our actor-critic ({args.mode} mode)                   {result['actor_critic']['median_attempts']:.1f}")
    print(f"  random walk with memory                            {result['random_walk']['median_attempts']:.1f}")
    print(f"  optimum (shortest legal sequence)                  {best}")
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
