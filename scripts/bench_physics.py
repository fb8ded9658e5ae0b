"""Benchmark: physical actions per second on one core, the default physics against the object as
the fewest box geoms, in the same run; then on every core against one.

Before: the object a mesh geom (a polycube one box per cell), every hold its full length
(``PhysicsConfig.uncut``, on boxes the default). Box geoms: the object as the fewest box geoms
that partition its cells (``scene.SceneConfig.box_geoms``; off by default, docs/decisions.md).
Both run the same uniformly random actions from the RL start, one thread, in turn, the best CPU
time of ``--repeats`` kept. For each: the physics steps the hands took per action, one raw
``mj_step`` of the resting hand, their product's bound on actions per second (how much of the
time is physics, not Python), and MuJoCo's own stage timers (``mjData.timer``: collision,
constraints, the whole step) with the resting hand's contacts and constraint rows. Then the same
batch of hands is run with one thread and with one per core (``--threads``, wall clock), and the
two runs' final physics states are compared bit for bit.
Usage:
    python scripts/bench_physics.py [--actions N] [--batch 1 32] [--threads N] [--objects cube cuboid]
        [--hand articulated|unarticulated] [--repeats 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

import mujoco
import numpy as np

os.environ.setdefault("MUJOCO_GL", "disable")

from haptics.objects import parse_object
from haptics.physics import PhysicalHands
from haptics.physics.hands import PhysicsConfig, cores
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


BEFORE = "before"
AFTER = "box geoms"


def configs() -> dict[str, PhysicsConfig]:
    """The physics as it is by default on boxes and polycubes (the box as a mesh geom, a polycube
    as one box per cell, every hold its full ``hold_time``: ``PhysicsConfig.uncut``) and with the
    object as the fewest box geoms (``SceneConfig.box_geoms``, off by default)."""
    now = PhysicsConfig()
    return {BEFORE: now.uncut(), AFTER: dataclasses.replace(now, scene=dataclasses.replace(now.scene, box_geoms=True))}


STAGES = (
    ("collision", mujoco.mjtTimer.mjTIMER_POS_COLLISION),
    ("  narrow phase", mujoco.mjtTimer.mjTIMER_COL_NARROW),
    ("make constraints", mujoco.mjtTimer.mjTIMER_POS_MAKE),
    ("solve constraints", mujoco.mjtTimer.mjTIMER_CONSTRAINT),
    ("kinematics", mujoco.mjtTimer.mjTIMER_POS_KINEMATICS),
    ("whole step", mujoco.mjtTimer.mjTIMER_STEP),
)
"""MuJoCo's stage timers (``mjData.timer``) that ``stage_times`` reports."""


def stage_times(hands: PhysicalHands, steps: int = 5000) -> tuple[dict[str, float], int, int]:
    """Microseconds per step in each of MuJoCo's ``STAGES`` for the resting hand (the timers run
    only with a time callback, which costs a little in every stage), its contacts and constraint rows."""
    m = hands.models[0]
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, hands.state[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    hands._hold(d, hands.poses[0])
    mujoco.set_mjcb_time(time.perf_counter)
    try:
        mujoco.mj_step(m, d, nstep=steps)
    finally:
        mujoco.set_mjcb_time(None)
    out = {name: d.timer[t].duration / max(1, d.timer[t].number) * 1e6 for name, t in STAGES}
    return out, int(d.ncon), int(d.nefc)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--actions", type=int, default=6000, help="actions in all, per configuration")
    parser.add_argument("--batch", type=int, nargs="+", default=[1, 32], help="hands stepped together")
    parser.add_argument("--threads", type=int, default=cores(), help="threads of the parallel run (default: cores)")
    parser.add_argument("--objects", nargs="+", default=["cube", "cuboid"])
    parser.add_argument("--hand", default="articulated", choices=("articulated", "unarticulated"))
    parser.add_argument("--repeats", type=int, default=3, help="runs of each configuration, the best taken")
    args = parser.parse_args()
    physics = configs()
    for name in args.objects:
        obj = parse_object(name)
        for batch in args.batch:
            compare(obj, batch, max(1, args.actions // batch), args.hand, physics, args.repeats)
    obj = parse_object(args.objects[0])
    batch = max(args.batch)
    actions = max(1, args.actions // batch)
    print(f"physics {obj.name}, {batch} hands x {actions} actions: 1 thread against {args.threads} (wall clock)")
    one_rate, one_state = run(obj, batch, actions, 1, args.hand)
    many_rate, many_state = run(obj, batch, actions, args.threads, args.hand)
    print(f"  1 thread             {one_rate:8.0f} actions/s")
    print(f"  {args.threads} threads            {many_rate:8.0f} actions/s")
    print(f"  ratio {args.threads} threads / 1: {many_rate / one_rate:.2f}")
    print(f"  final physics states equal to the bit: {np.array_equal(one_state, many_state)}")


def _hands(obj, batch: int, threads: int, hand: str, kind=None, config=None) -> tuple[PhysicalHands, int]:
    """``batch`` hands of the named ``hand`` (of class ``kind``, default the hand's own; physics
    ``config``) placed at the RL start, and their number of actions."""
    rules = rules_for(hand, obj)
    hands = (kind or physical_hands(hand))(obj, [()] * batch, config=config, threads=threads)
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


def timed(obj, batch: int, actions: int, hand: str, kind=None, config=None) -> tuple[PhysicalHands, float, int]:
    """One core: the hands after ``actions`` random actions each, the CPU time, the physics steps."""
    hands, n_actions = _hands(obj, batch, 1, hand, kind, config)
    rng = np.random.default_rng(0)
    steps0 = hands.stats.physics_steps
    start = time.process_time()
    for _ in range(actions):
        hands.act(rng.integers(n_actions, size=batch))
    return hands, time.process_time() - start, hands.stats.physics_steps - steps0


def compare(obj, batch: int, actions: int, hand: str, physics: dict[str, PhysicsConfig], repeats: int) -> None:
    """The same random actions under each physics configuration, on one core, in turn
    (``repeats`` rounds, the best CPU time of each kept): rates, bounds and stage times."""
    n = actions * batch
    best: dict[str, tuple[PhysicalHands, float, int]] = {}
    for _ in range(repeats):
        for label, config in physics.items():
            got = timed(obj, batch, actions, hand, config=config)
            if label not in best or got[1] < best[label][1]:
                best[label] = got
    print(f"physics {obj.name}, {batch} {hand} hand(s) x {actions} uniformly random actions, one core (CPU time)")
    rates = {}
    for label, (hands, cpu, steps) in best.items():
        s = hands.stats
        t_step = raw_step_seconds(hands)
        steps_per_action = steps / n
        rates[label] = rate = n / cpu
        bound = 1.0 / (steps_per_action * t_step)
        stages, ncon, nefc = stage_times(hands)
        print(f"  {label}: allowed {s.allowed / s.actions:.2f}, blocked {s.blocked / s.actions:.2f}, faults {s.faults}")
        print(f"    physics steps per action {steps_per_action:.1f}; raw mj_step {t_step * 1e6:.1f} us")
        print(f"    {rate:8.0f} actions/s against a physics-only bound of {bound:.0f} (ratio {rate / bound:.2f})")
        timers = ", ".join(f"{k.strip()} {v:.2f}" for k, v in stages.items())
        print(f"    stage times, us per step (timers on): {timers}; {ncon} contacts, {nefc} constraint rows")
    print(f"  ratio {AFTER} / {BEFORE}: {rates[AFTER] / rates[BEFORE]:.2f}")


if __name__ == "__main__":
    main()
