"""Benchmark: a whole exploration of many hands on one core against every core, beside MuJoCo's
own threaded rollout of the same scene measured in the same run.

Four timings, in turn: ``haptics explore --world mujoco --seeds N`` pinned to one core (one
process, one physics thread), the same command given every core (one process, a physics thread
per core), and again with its seeds split over one process per core (``--workers``,
``studies/workers.py``); and MuJoCo's ``rollout`` of N hands' motions on the cube with one
thread and with one per core (no Python between its steps: what the machine allows). Printed:
each wall time and ratio to one core, each as a share of the rollout's ratio, and whether the
explorations' results are the same. Usage:
    python scripts/bench_cores.py [--seeds 32] [--steps 400] [--heldout-steps 100] [--rollouts 20]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import mujoco
import mujoco.rollout
import numpy as np

os.environ.setdefault("MUJOCO_GL", "disable")

from haptics.objects import parse_object
from haptics.physics.hands import CONTROL, cores
from haptics.physics.kinds import physical_hands
from haptics.rules import rules_for


def explore(seeds: int, steps: int, heldout: int, cpus: set[int], workers: int = 1) -> tuple[float, dict]:
    """Wall time and result of the exploration command on the cores ``cpus``, over ``workers`` processes."""
    args = ["explore", "--world", "mujoco", "--seeds", str(seeds), "--steps", str(steps), "--workers", str(workers)]
    args += ["--heldout-steps", str(heldout), "--landmarks", "4", "--checkpoint", "none", "--json", "--quiet"]
    pin = f"import os, sys; os.sched_setaffinity(0, {sorted(cpus)!r})"
    code = f"{pin}; from studies.cli import main; sys.exit(main({args!r}))"
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    wall = time.perf_counter() - start
    result = json.loads(out.stdout)
    result.pop("wall_s", None)
    return wall, result


def rollout_rate(hands, threads: int, repeats: int) -> float:
    """Physics steps per second of MuJoCo's rollout of every hand's forward slide from its state."""
    n = len(hands.models)
    ctrl, _, _ = hands._plan(np.arange(n), np.zeros(n, dtype=np.int64))
    pool = mujoco.rollout.Rollout(nthread=threads if threads > 1 else 0)
    datas = [mujoco.MjData(hands.models[0]) for _ in range(threads)]
    start = time.perf_counter()
    for _ in range(repeats):
        pool.rollout(list(hands.models), datas, hands.state, ctrl, control_spec=CONTROL, nstep=ctrl.shape[1])
    return repeats * n * ctrl.shape[1] / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=32)
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--heldout-steps", type=int, default=100)
    parser.add_argument("--rollouts", type=int, default=20, help="rollouts of every hand's motion, per thread count")
    args = parser.parse_args()
    allowed = sorted(os.sched_getaffinity(0))
    n = cores()
    one_wall, one = explore(args.seeds, args.steps, args.heldout_steps, {allowed[0]})
    all_wall, every = explore(args.seeds, args.steps, args.heldout_steps, set(allowed))
    split_wall, split = explore(args.seeds, args.steps, args.heldout_steps, set(allowed), workers=n)
    obj = parse_object("cube")
    rules = rules_for("articulated", obj)
    hands = physical_hands("articulated")(obj, [()] * args.seeds, threads=1)
    hands.place([rules.start()] * args.seeds)
    r1 = rollout_rate(hands, 1, args.rollouts)
    rn = rollout_rate(hands, n, args.rollouts)
    rollout_ratio = rn / r1
    print(f"MuJoCo's rollout of {args.seeds} hands' slides: {r1:,.0f} steps/s on 1 thread, {rn:,.0f} on {n}")
    print(f"  ratio {rollout_ratio:.2f}")
    print(
        f"haptics explore --world mujoco --seeds {args.seeds} --steps {args.steps} --heldout-steps {args.heldout_steps}"
    )
    print(f"  1 core                   {one_wall:7.1f} s")
    for label, wall in ((f"{n} cores, 1 process", all_wall), (f"{n} cores, {n} processes", split_wall)):
        ratio = one_wall / wall
        print(f"  {label:24s} {wall:7.1f} s   ratio {ratio:.2f}, {ratio / rollout_ratio:.2f} of the rollout's")
    print(f"  the same result: {one == every == split}")


if __name__ == "__main__":
    main()
