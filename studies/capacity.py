"""The capacity study: held-out P_max against landmarks, as a fraction of the symmetry ceiling,
for the MSOM, the Hopfield learner, the clone-structured HMM (400 clones) and the folding learner
(400 units), both hands, cube and cuboid; and against the MSOM's map size on the cube
(``scripts/capacity.py`` runs it).

Runs go through the reproduction sweep's executor (resumable: a rerun reads finished runs back
from OUT/runs). Writes OUT/capacity.csv, OUT/capacity.md and OUT/capacity.png.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from studies.figures import capacity_figure
from studies.progress import note, progress_bar
from studies.reproduce import execute, explore_params
from studies.summaries import units_of
from studies.sweep import Run, run_sweep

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


LEARNERS = ("msom", "hopfield", "clone", "fold")
"""The learners the study compares."""


def plan(seeds: int, steps: int, heldout: int, extra_seeds: int = 10, learners=LEARNERS) -> list[Run]:
    """The study's runs, of the ``learners`` named (all by default)."""
    runs = []

    def add(obj, hand, learner, landmarks, side=10, n=seeds):
        params = explore_params(obj, hand, landmarks, list(range(n)), steps, heldout, learner, side)
        cost = n * (steps + heldout) * (side / 10) ** 2
        tag = "" if n == seeds else f"-s{n}"
        runs.append(Run(f"{obj}-{hand}-{learner}-n{side}-k{landmarks}{tag}", params, cost=cost))

    for obj, counts in COUNTS.items():
        for hand in ("articulated", "unarticulated"):
            for learner in ("msom", "hopfield"):
                for landmarks in counts:
                    add(obj, hand, learner, landmarks)
            for landmarks in counts:
                if landmarks == 0 and obj == "cube":
                    continue  # one orbit: the ceiling is chance, nothing to learn
                add(obj, hand, "clone", landmarks, CLONE_SIDE)
                add(obj, hand, "fold", landmarks, CLONE_SIDE)
                if hand == "articulated" and landmarks != 0:  # the Hopfield memory at the clone HMM's size
                    add(obj, hand, "hopfield", landmarks, CLONE_SIDE, extra_seeds)
    for side in SIDES:
        for landmarks in SIDE_COUNTS:
            add("cube", "articulated", "msom", landmarks, side)
    return [r for r in runs if r.params["learner"] in learners]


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
                "learner": cfg["learner"]["name"],
                "units": units_of(cfg["learner"]),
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


COLUMNS = ("object", "hand", "learner", "units", "landmarks", "seeds", "P_max held-out", "ceiling",
           "fraction of ceiling", "chance")  # fmt: skip
"""The columns of the study's Markdown table."""


def table(rows: list[dict]) -> str:
    head = "| " + " | ".join(COLUMNS) + " |"
    lines = [head, "|" + "---|" * len(COLUMNS)]
    for r in sorted(rows, key=lambda r: (r["object"], r["hand"], r["learner"], r["units"], r["landmarks"])):
        lines.append(
            f"| {r['object']} | {r['hand']} | {r['learner']} | {r['units']} | {r['landmarks']} | {r['seeds']} | "
            f"{r['p_max']:.3f} (sd {r['p_max_sd']:.3f}) | {r['ceiling']:.3f} | "
            f"{r['fraction']:.3f} (sd {r['fraction_sd']:.3f}) | {r['chance']:.3f} |"
        )
    return "\n".join(lines)


def run(
    out: Path,
    seeds: int = 30,
    steps: int = 10_000,
    heldout: int = 1_000,
    extra_seeds: int = 10,
    workers: int = 2,
    learners=LEARNERS,
):
    """Run (or resume) the study of ``learners`` into ``out``; returns the sweep and its rows."""
    runs = plan(seeds, steps, heldout, extra_seeds, learners)
    with progress_bar(round(sum(r.cost for r in runs)), f"capacity ({len(runs)} runs)") as tick:
        sweep = run_sweep(runs, execute, out / "runs", "local", workers, lambda c: tick(round(c)), note)
    rows = rows_of(sweep.results)
    with open(out / "capacity.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (out / "capacity.md").write_text(table(rows) + "\n")
    capacity_figure(rows, out / "capacity.png", CLONE_SIDE**2)
    return sweep, rows
