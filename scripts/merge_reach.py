"""Merge ``haptics reach`` runs over disjoint seeds (e.g. one per core) into one result.

Seeds are independent, so runs of seeds 0-14 and 15-29 merge into exactly the run of seeds
0-29: the same table, figure and U test. Usage:
    python scripts/merge_reach.py OUT_DIR RUN_DIR [RUN_DIR ...]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from studies.figures import reach_figure
from studies.summaries import reach_summary, reach_table


def load(run: Path) -> tuple[dict, np.ndarray]:
    summary = json.loads((run / "summary.json").read_text())
    rows = np.loadtxt(run / "epochs.csv.gz", delimiter=",", skiprows=1, dtype=np.int64)
    return summary, rows


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    out, runs = Path(argv[0]), [Path(a) for a in argv[1:]]
    loaded = [load(r) for r in runs]
    first = loaded[0][0]["config"]
    for s, _ in loaded:
        c = s["config"]
        same = all(c[k] == first[k] for k in ("object", "world", "landmarks", "mode", "epochs"))
        if not same:
            raise SystemExit(f"merge_reach: runs differ in their configuration: {c} vs {first}")
    rows = np.concatenate([r for _, r in loaded])
    seeds = sorted(set(rows[:, 0].tolist()))
    if len(seeds) * first["epochs"] != len(rows):
        raise SystemExit("merge_reach: the runs overlap in seeds or are incomplete")
    order = np.lexsort((rows[:, 1], rows[:, 0]))
    rows = rows[order].reshape(len(seeds), first["epochs"], -1)
    attempts, reward, base, base_reward = rows[..., 3], rows[..., 4], rows[..., 5], rows[..., 6]
    optimum = loaded[0][0]["final_median_attempts"]["optimum"]
    context = {**first, "seeds": seeds, "merged_from": [str(r) for r in runs]}
    summary = reach_summary(attempts, reward, base, optimum, context)
    summary["wall_s"] = max(s["wall_s"] for s, _ in loaded)
    summary["cpu_s"] = sum(s["wall_s"] for s, _ in loaded)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    title = (
        f"{first['object']}, {first['world']} world, {first['landmarks']} landmarks, "
        f"{first['mode']} mode, {len(seeds)} seeds"
    )
    reach_figure(attempts, reward, base, base_reward, optimum, title, out / "reach.png")
    print(reach_table(summary))
    print(f"merged {len(runs)} runs ({len(seeds)} seeds) into {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
