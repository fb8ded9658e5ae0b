"""Benchmark: physical actions per second, on one core against the physics-only bound, and
on every core against one.

The bound is measured in the same run: the physics steps the world actually took per action,
times the time of one raw ``mj_step`` on the same scene (the hand resting on the cube). The
ratio says how much of the time is physics, not Python. Then the same batch of hands is run
with one thread and with one per core (``--threads``), and the two runs' final physics states
are compared bit for bit. For the palm/finger hand, its controller (``TouchHands``, which reads
its skin along every translation) is timed against the open-loop hands (``PhysicalHands``) on
the same actions in the same process. Usage:
    python scripts/bench_physics.py [--actions N] [--batch 1 32] [--threads N] [--object cube]
        [--hand articulated|unarticulated]
"""

from __future__ import annotations

import argparse
import os
import time

import mujoco
import numpy as np

os.environ.setdefault("MUJOCO_GL", "disable")

from haptics.objects import parse_object
from haptics.physics import PhysicalHands
from haptics.physics.hands import cores
from haptics.physics.kinds import physical_hands
from haptics.rules import rules_for


def raw_step_seconds(hands: PhysicalHands, steps: int = 20_000) -> float:
    """Seconds per ``mj_step`` of the resting hand (contacts on, servos holding)."""
    m = hands.models[0]
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, hands.state[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    hands._hold(d, hands.poses[0])
    start = time.perf_counter()
    mujoco.mj_step(m, d, nstep=steps)
    return (time.perf_counter() - start) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--actions", type=int, default=9000, help="actions in all, per configuration")
    parser.add_argument("--batch", type=int, nargs="+", default=[1, 32], help="hands stepped together")
    parser.add_argument("--threads", type=int, default=cores(), help="threads of the parallel run (default: cores)")
    parser.add_argument("--object", default="cube")
    parser.add_argument("--hand", default="articulated", choices=("articulated", "unarticulated"))
    args = parser.parse_args()
    obj = parse_object(args.object)
    for batch in args.batch:
        bench(obj, batch, max(1, args.actions // batch), args.hand)
    batch = max(args.batch)
    actions = max(1, args.actions // batch)
    print(f"physics {obj.name}, {batch} hands x {actions} actions: 1 thread against {args.threads}")
    one_rate, one_state = run(obj, batch, actions, 1, args.hand)
    many_rate, many_state = run(obj, batch, actions, args.threads, args.hand)
    print(f"  1 thread             {one_rate:8.0f} actions/s")
    print(f"  {args.threads} threads            {many_rate:8.0f} actions/s")
    print(f"  ratio {args.threads} threads / 1: {many_rate / one_rate:.2f}")
    print(f"  final physics states equal to the bit: {np.array_equal(one_state, many_state)}")


def _hands(obj, batch: int, threads: int, hand: str, kind=None) -> tuple[PhysicalHands, int]:
    """``batch`` hands of the named ``hand`` (of class ``kind``, default the hand's own) placed at
    the RL start, and their number of actions."""
    rules = rules_for(hand, obj)
    hands = (kind or physical_hands(hand))(obj, [()] * batch, threads=threads)
    hands.place([rules.start()] * batch)
    return hands, len(rules.actions)


def run(obj, batch: int, actions: int, threads: int, hand: str = "articulated") -> tuple[float, np.ndarray]:
    """Actions per second of ``batch`` hands taking ``actions`` random actions each, and their final states."""
    hands, n_actions = _hands(obj, batch, threads, hand)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(actions):
        hands.act(rng.integers(n_actions, size=batch))
    return actions * batch / (time.perf_counter() - start), hands.state.copy()


def timed(obj, batch: int, actions: int, hand: str, kind=None) -> tuple[PhysicalHands, float, int]:
    """One core: the hands after ``actions`` random actions each, the wall time, the physics steps."""
    hands, n_actions = _hands(obj, batch, 1, hand, kind)
    rng = np.random.default_rng(0)
    steps0 = hands.stats.physics_steps
    start = time.perf_counter()
    for _ in range(actions):
        hands.act(rng.integers(n_actions, size=batch))
    return hands, time.perf_counter() - start, hands.stats.physics_steps - steps0


def bench(obj, batch: int, actions: int, hand: str = "articulated") -> None:
    hands, wall, steps = timed(obj, batch, actions, hand)
    n = actions * batch
    steps_per_action = steps / n
    t_step = raw_step_seconds(hands)
    bound = 1.0 / (steps_per_action * t_step)
    rate = n / wall
    s = hands.stats
    print(f"physics {obj.name}, {batch} {hand} hand(s) x {actions} uniformly random actions, one core")
    shares = f"allowed {s.allowed / s.actions:.2f}, blocked {s.blocked / s.actions:.2f}"
    print(f"  {shares}, lost contact {s.lost_contact / s.actions:.2f}, faults {s.faults}")
    print(f"  physics steps per action {steps_per_action:.1f}; raw mj_step {t_step * 1e6:.1f} us")
    print(f"  physics-only bound   {bound:8.0f} actions/s")
    print(f"  measured             {rate:8.0f} actions/s")
    print(f"  ratio measured / bound: {rate / bound:.2f}")
    if hand == "articulated":
        _, open_wall, _ = timed(obj, batch, actions, hand, PhysicalHands)
        print(f"  open-loop hands      {n / open_wall:8.0f} actions/s (the same actions)")
        print(f"  ratio controller / open loop: {open_wall / wall:.2f}")


if __name__ == "__main__":
    main()
