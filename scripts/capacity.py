"""The capacity question (issue 9): held-out P_max against landmarks, as a fraction of the
symmetry ceiling, for the MSOM, the Hopfield learner and the clone-structured HMM (400
clones), both hands, cube and cuboid; and against the MSOM's map size on the cube.

Runs go through the reproduction sweep's executor (resumable: a rerun reads finished runs
back from OUT/runs), two at a time by default. Writes OUT/capacity.csv, OUT/capacity.md and
OUT/capacity.png.

    python scripts/capacity.py [OUT] [--seeds 30] [--extra-seeds 10] [--steps 10000] [--workers 2]
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from haptics.reproduce import execute, explore_params
from learning.sweep import Run, run_sweep

COUNTS = {"cube": (0, 4, 12, "all"), "cuboid": (0, 4, 12, "all")}
SIDES = (15, 20)
"""Map sides beyond the paper's 10 x 10 (the MSOM only, articulated hand, cube)."""
SIDE_COUNTS = (4, "all")
"""Landmark counts of the map-size series (a 20 x 20 map costs four times a 10 x 10 one)."""
CLONE_SIDE = 20
"""The clone HMM gets 20 x 20 = 400 clones: about twice the articulated hand's 192 states. It
runs all ``--seeds`` on both hands; the Hopfield memory of its size (a control for the units)
runs ``--extra-seeds`` (default 10): a run of 30 seeds of either costs 5 to 50 minutes of one
core here."""


def plan(seeds: int, steps: int, heldout: int, extra_seeds: int = 10) -> list[Run]:
    runs = []

    def add(obj, hand, learner, k, side=10, n=seeds):
        params = explore_params(obj, hand, k, list(range(n)), steps, heldout, learner, side)
        cost = n * (steps + heldout) * (side / 10) ** 2
        tag = "" if n == seeds else f"-s{n}"
        runs.append(Run(f"{obj}-{hand}-{learner}-n{side}-k{k}{tag}", params, cost=cost))

    for obj, counts in COUNTS.items():
        for hand in ("articulated", "unarticulated"):
            for learner in ("msom", "hopfield"):
                for k in counts:
                    add(obj, hand, learner, k)
            for k in counts:
                if k == 0 and obj == "cube":
                    continue  # one orbit: the ceiling is chance, nothing to learn
                add(obj, hand, "clone", k, CLONE_SIDE)
                if hand == "articulated" and k != 0:  # the Hopfield memory at the clone HMM's size
                    add(obj, hand, "hopfield", k, CLONE_SIDE, extra_seeds)
    for side in SIDES:
        for k in SIDE_COUNTS:
            add("cube", "articulated", "msom", k, side)
    return runs


def rows_of(results: dict[str, dict]) -> list[dict]:
    out = []
    for name, summary in sorted(results.items()):
        cfg, held = summary["config"], summary["held_out"]
        per_seed = np.array(held["p_max"]["per_seed"])
        ceiling = np.array(held["ceiling"]["p_max"]["per_seed"])
        fraction = per_seed / ceiling
        out.append(
            {
                "run": name,
                "object": cfg["object"],
                "hand": cfg["hand"],
                "learner": cfg["learner"],
                "units": cfg["msom"]["side"] ** 2 if cfg["learner"] == "msom" else cfg[cfg["learner"]]["units"],
                "landmarks": cfg["landmarks"],
                "locations": cfg["locations"],
                "p_max": per_seed.mean(),
                "p_max_sd": per_seed.std(ddof=1),
                "ceiling": ceiling.mean(),
                "fraction": fraction.mean(),
                "fraction_sd": fraction.std(ddof=1),
                "chance": summary["chance"]["p_max"],
                "d_geodesic": held["d_geodesic"]["mean"],
                "seeds": len(per_seed),
            }
        )
    return out


def table(rows: list[dict]) -> str:
    head = "| object | hand | learner | units | landmarks | P_max held-out | ceiling | fraction of ceiling | chance |"
    lines = [head, "|" + "---|" * 9]
    for r in sorted(rows, key=lambda r: (r["object"], r["hand"], r["learner"], r["units"], r["landmarks"])):
        lines.append(
            f"| {r['object']} | {r['hand']} | {r['learner']} | {r['units']} | {r['landmarks']} | "
            f"{r['p_max']:.3f} (sd {r['p_max_sd']:.3f}) | {r['ceiling']:.3f} | "
            f"{r['fraction']:.3f} (sd {r['fraction_sd']:.3f}) | {r['chance']:.3f} |"
        )
    return "\n".join(lines)


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    objects = sorted({r["object"] for r in rows})
    fig, axes = plt.subplots(1, len(objects) + 1, figsize=(5 * (len(objects) + 1), 4), squeeze=False)
    clones = CLONE_SIDE**2
    styles = {
        ("msom", 100, "articulated"): "C0-o",
        ("msom", 100, "unarticulated"): "C0--s",
        ("hopfield", 100, "articulated"): "C3-o",
        ("hopfield", 100, "unarticulated"): "C3--s",
        ("hopfield", clones, "articulated"): "C1:^",
        ("clone", clones, "articulated"): "C2-o",
        ("clone", clones, "unarticulated"): "C2--s",
    }
    for ax, obj in zip(axes[0], objects, strict=False):
        for (learner, units, hand), style in styles.items():
            key = (obj, learner, units, hand)
            mine = [r for r in rows if (r["object"], r["learner"], r["units"], r["hand"]) == key]
            mine.sort(key=lambda r: r["landmarks"])
            if mine:
                x = [r["landmarks"] for r in mine]
                y = [r["fraction"] for r in mine]
                e = [1.96 * r["fraction_sd"] / np.sqrt(r["seeds"]) for r in mine]
                ax.errorbar(x, y, yerr=e, fmt=style, label=f"{learner} {units}, {hand}", capsize=3)
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhline(0.9, color="k", lw=0.8, ls=":", label="target 0.9")
        ax.set(
            title=f"{obj}: held-out P_max / ceiling",
            xlabel="landmarks",
            ylabel="fraction of the ceiling",
            ylim=(0, 1.05),
        )
        ax.legend(fontsize=8)
    ax = axes[0][-1]
    for units in sorted({r["units"] for r in rows if r["learner"] == "msom"}):
        mine = sorted(
            (r for r in rows if r["object"] == "2x2x2" and r["learner"] == "msom" and r["hand"] == "articulated"
             and r["units"] == units),
            key=lambda r: r["landmarks"],
        )  # fmt: skip
        if mine:
            ax.plot([r["landmarks"] for r in mine], [r["fraction"] for r in mine], "-o", label=f"MSOM {units} units")
    ax.set(
        title="cube, articulated: MSOM map size", xlabel="landmarks", ylabel="fraction of the ceiling", ylim=(0, 1.05)
    )
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="?", type=Path, default=Path("runs/capacity"))
    p.add_argument("--seeds", type=int, default=30)
    p.add_argument("--steps", type=int, default=10_000)
    p.add_argument("--heldout", type=int, default=1_000)
    p.add_argument("--extra-seeds", type=int, default=10, help="seeds of the Hopfield-400 rows")
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args(argv)
    runs = plan(args.seeds, args.steps, args.heldout, args.extra_seeds)
    with tqdm(
        total=round(sum(r.cost for r in runs)), desc=f"capacity ({len(runs)} runs)", unit="step", mininterval=0
    ) as bar:
        sweep = run_sweep(
            runs, execute, args.out / "runs", "local", args.workers, lambda c: bar.update(round(c)), bar.write
        )
    rows = rows_of(sweep.results)
    with open(args.out / "capacity.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (args.out / "capacity.md").write_text(table(rows) + "\n")
    plot(rows, args.out / "capacity.png")
    print(table(rows))
    return 1 if sweep.failed else 0


if __name__ == "__main__":
    sys.exit(main())
