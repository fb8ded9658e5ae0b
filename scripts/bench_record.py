"""Benchmark: what a rerun recording costs a physics exploration.

The same exploration (MuJoCo world, one seed) runs unrecorded and recorded, alternately, in
the same process; the ratio of wall times is the recording's cost (the target is <= 1.15).
Usage:
    python scripts/bench_record.py [--steps 1000] [--repeats 3] [--seeds 1]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch

from haptics.objects import draw_landmarks, parse_object
from haptics.recording import Recorder
from haptics.worlds import MuJoCoWorld
from learning.explore import ExploreConfig, explore


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--landmarks", type=int, default=4)
    args = parser.parse_args()
    torch.set_num_threads(1)
    obj = parse_object("cube")
    config = ExploreConfig(steps=args.steps, heldout_steps=0)
    seeds = list(range(args.seeds))

    def once(path: Path | None) -> float:
        recorder = None if path is None else Recorder(path, "explore", {"bench": True})

        def make_world(rngs):
            world = MuJoCoWorld(obj, [draw_landmarks(obj.n_locations, args.landmarks, r) for r in rngs])
            if recorder is not None:
                recorder.attach(world)
            return world

        start = time.perf_counter()
        result = explore(make_world, seeds, config, observer=recorder)
        if recorder is not None:
            recorder.snapshot(result.hit_map[0], args.steps - 1)
            recorder.close()
        return time.perf_counter() - start

    plain, recorded = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeats):
            plain.append(once(None))
            recorded.append(once(Path(tmp) / f"run{k}.rrd"))
        size = sum(p.stat().st_size for p in Path(tmp).glob("*.rrd")) / args.repeats
    best_plain, best_rec = min(plain), min(recorded)
    print(f"physics exploration of the cube, {args.seeds} seed(s) x {args.steps} steps, best of {args.repeats}")
    print(f"  unrecorded: {best_plain:7.2f} s")
    print(f"  recorded:   {best_rec:7.2f} s   ({size / 1e6:.1f} MB per recording)")
    print(f"  ratio recorded / unrecorded: {best_rec / best_plain:.3f}")


if __name__ == "__main__":
    main()
