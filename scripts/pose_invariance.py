"""Pose invariance (issue 9): train with the object at one pose, evaluate held-out at another
(``studies.pose``). Writes OUT/<run>.json and OUT/pose.md, and prints the table.

    python scripts/pose_invariance.py [OUT] [--seeds 12] [--steps 2000] [--heldout 1000]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from studies.pose import run


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="?", type=Path, default=Path("runs/pose"))
    p.add_argument("--seeds", type=int, default=12)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--heldout", type=int, default=1000)
    p.add_argument("--learner", default="hopfield", choices=("msom", "hopfield"))
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    print(run(args.out, args.seeds, args.steps, args.heldout, args.learner))
    return 0


if __name__ == "__main__":
    sys.exit(main())
