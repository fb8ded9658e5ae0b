"""What the clone HMM would score if its EM found the world's true structure (issue 9): the
true-structure diagnostic of ``studies.oracle`` on every condition of the capacity table.

    python scripts/clone_oracle.py [OUT] [--seeds 30] [--steps 10000]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from studies.oracle import GRID, run
from studies.progress import note, progress_bar


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="?", type=Path, default=Path("runs/capacity/oracle.md"))
    p.add_argument("--seeds", type=int, default=30)
    p.add_argument("--steps", type=int, default=10_000)
    p.add_argument("--heldout", type=int, default=1_000)
    args = p.parse_args(argv)
    lines = ["| object | hand | landmarks | P_max held-out | fraction of ceiling (sd) | seeds |", "|---" * 6 + "|"]
    with progress_bar(len(GRID), "true structure", unit="run") as tick:
        for obj, hand, landmarks in GRID:
            r = run(obj, hand, landmarks, args.seeds, args.steps, args.heldout)
            lines.append(
                f"| {r['object']} | {r['hand']} | {r['landmarks']} | {r['p_max']:.3f} | "
                f"{r['fraction']:.3f} ({r['fraction_sd']:.3f}) | {r['seeds']} |"
            )
            note(lines[-1])
            tick(1)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
