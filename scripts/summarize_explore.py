"""Summarise ``haptics explore --out`` results as one markdown table, one row per run.

Usage: python scripts/summarize_explore.py runs/figures_3_4/*.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def cell(stat: dict) -> str:
    lo, hi = stat["ci95"]
    return f"{stat['mean']:.3f}" if lo is None else f"{stat['mean']:.3f} [{lo:.3f}, {hi:.3f}]"


def nu(summary: dict) -> float:
    """The MSOM's activity sharpness (NaN for other learners)."""
    return summary["config"]["learner"].get("nu", float("nan"))


def main(paths: list[str]) -> int:
    if not paths:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    rows = [json.loads(Path(p).read_text()) for p in paths]
    rows.sort(key=lambda s: (s["config"]["object"], s["config"]["hand"], s["config"]["landmarks"], nu(s)))
    print(
        "| object | hand | K | nu | seeds | P_max online | P_max held-out | chance | ceiling (held-out) "
        "| D online | D held-out | D chance | D floor (held-out) | wall s |"
    )
    print("|---" * 14 + "|")
    for s in rows:
        c, h = s["config"], s["held_out"]
        print(
            f"| {c['object']} | {c['hand']} | {c['landmarks']} | {nu(s):g} | {len(s['seeds'])} "
            f"| {cell(s['p_max'])} | {cell(h['p_max'])} | {s['chance']['p_max']:.3f} | {cell(h['ceiling']['p_max'])} "
            f"| {cell(s['d_geodesic'])} | {cell(h['d_geodesic'])} | {s['chance']['d_geodesic']:.3f} "
            f"| {cell(h['ceiling']['d_geodesic'])} | {s.get('wall_s', float('nan')):.0f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
