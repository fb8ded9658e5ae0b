"""The capacity question (issue 9): held-out P_max against landmarks, as a fraction of the
symmetry ceiling, for the MSOM, the Hopfield learner and the clone-structured HMM (400 clones),
both hands, cube and cuboid; and against the MSOM's map size on the cube (``studies.capacity``).

Resumable: a rerun reads finished runs back from OUT/runs. Writes OUT/capacity.csv,
OUT/capacity.md and OUT/capacity.png, and prints the table.

    python scripts/capacity.py [OUT] [--seeds 30] [--extra-seeds 10] [--steps 10000] [--workers 2]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from studies.capacity import LEARNERS, run, table


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="?", type=Path, default=Path("runs/capacity"))
    p.add_argument("--seeds", type=int, default=30)
    p.add_argument("--steps", type=int, default=10_000)
    p.add_argument("--heldout", type=int, default=1_000)
    p.add_argument("--extra-seeds", type=int, default=10, help="seeds of the Hopfield-400 rows")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--learners", nargs="+", choices=LEARNERS, default=LEARNERS, help="only these learners' runs")
    args = p.parse_args(argv)
    sweep, rows = run(args.out, args.seeds, args.steps, args.heldout, args.extra_seeds, args.workers, args.learners)
    print(table(rows))
    return 1 if sweep.failed else 0


if __name__ == "__main__":
    sys.exit(main())
