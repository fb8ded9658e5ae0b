"""The paper's experiments as one sweep: Figures 3 and 4 (place code against landmarks),
Figure 6 (goal-oriented learning against the random walk with memory) and Figure 7 (against
landmarks), with a results table, the figures and ``REPORT.md``: each claim of the paper
beside our figure, chance and the symmetry ceiling, and whether it holds.

Worlds: both hands explore, and the articulated hand reaches, on their physics-checked tables
(``table``: every outcome measured by MuJoCo, at table speed; the palm-only hand is
``haptics.physics.palm``). The report names the world of every figure.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from haptics.files import atomic_write
from haptics.worlds import WorldSpec
from learning.explore import ExploreConfig
from learning.learners import learner_config
from learning.reach import ReachConfig, reach_learner
from studies.claims import MODES, claims, report
from studies.figures import reproduction_figures
from studies.pipeline import run_explore, run_reach
from studies.specs import ExploreSpec, ReachSpec
from studies.sweep import Run, SweepResult, run_sweep


@dataclasses.dataclass(frozen=True)
class Scale:
    seeds: int
    steps: int
    heldout: int
    epochs: int
    reach_landmarks: tuple[int, ...] = (0, 4, 12, 24)
    representation_epochs: int = 50


FULL = Scale(seeds=30, steps=20_000, heldout=1_000, epochs=50_000)
QUICK = Scale(seeds=10, steps=10_000, heldout=1_000, epochs=5_000)
EXPLORE = [
    ("cube", "articulated", (0, 4, 12, "all")),
    ("cube", "unarticulated", (0, 4)),
    ("cuboid", "articulated", (0, 4, 12, "all")),
    ("cuboid", "unarticulated", (0, 4)),
]
"""(object, hand, landmark counts) of Figures 3 and 4."""


def world_of(hand: str) -> str:
    """The world a hand's runs use: its physics-checked table (both hands have one)."""
    return "table"


def explore_params(
    obj: str, hand: str, landmarks, seeds: list[int], steps: int, heldout: int, learner: str = "msom", side: int = 10
) -> dict:
    """The parameters ``execute`` takes for one exploration run (of 30 seeds, say)."""
    params = {
        "kind": "explore",
        "object": obj,
        "hand": hand,
        "world": world_of(hand),
        "landmarks": landmarks,
        "seeds": seeds,
        "steps": steps,
        "heldout": heldout,
        "learner": learner,
    }
    if side != 10:
        params["side"] = side
    return params


def plan(scale: Scale, learner: str = "msom") -> list[Run]:
    """The sweep's runs; with another ``learner`` than the paper's MSOM, every run uses it (and
    its name says so, so that its results never mix with the MSOM's in a resumed folder)."""
    seeds = list(range(scale.seeds))
    tag = "" if learner == "msom" else f"-{learner}"
    runs = []
    for obj, hand, counts in EXPLORE:
        for landmarks in counts:
            params = explore_params(obj, hand, landmarks, seeds, scale.steps, scale.heldout, learner)
            cost = scale.seeds * (scale.steps + scale.heldout)
            runs.append(Run(f"explore-{obj}-{hand}-k{landmarks}{tag}", params, cost=cost))
    for mode in MODES:
        for landmarks in scale.reach_landmarks:
            params = {
                "kind": "reach",
                "object": "cube",
                "hand": "articulated",
                "world": "table",
                "landmarks": landmarks,
                "mode": mode,
                "seeds": seeds,
                "epochs": scale.epochs,
                "representation_epochs": scale.representation_epochs,
                "learner": learner,
            }
            per_epoch = 100 if mode == "paper" else 12  # attempts an epoch takes, about
            slower = 1 if learner == "msom" else 7  # stage 2 runs compiled for the MSOM only
            cost = scale.seeds * scale.epochs * per_epoch / 40 * slower
            runs.append(Run(f"reach-cube-{mode}-k{landmarks}{tag}", params, cost=cost))
    return runs


def spec_of(params: dict) -> ExploreSpec | ReachSpec:
    """The run specification of a sweep run's parameters: ``kind`` (``explore`` or ``reach``),
    ``object``, ``hand``, ``world``, ``landmarks``, ``seeds``, ``learner`` and its map ``side``
    (default 10, for every learner: the paper's map), and ``steps``, ``heldout`` or ``mode``,
    ``epochs``, ``representation_epochs``."""
    world = WorldSpec(
        object=params["object"], hand=params["hand"], world=params["world"], landmarks=params["landmarks"]
    )
    seeds = tuple(int(s) for s in params["seeds"])
    name, side = params.get("learner", "msom"), params.get("side", 10)
    if params["kind"] == "explore":
        config = ExploreConfig(
            steps=params["steps"], heldout_steps=params["heldout"], learner=learner_config(name, side)
        )
        return ExploreSpec(world, seeds, config)
    config = ReachConfig(
        epochs=params["epochs"],
        representation_epochs=params.get("representation_epochs", 50),
        mode=params["mode"],
        learner=reach_learner(name, side),
    )
    return ReachSpec(world, seeds, config)


def execute(params: dict) -> dict:
    """One run of the sweep, its summary (a module-level function, so that pools and Ray can call it)."""
    torch.set_num_threads(1)
    started = time.perf_counter()
    spec = spec_of(params)
    # The run's parameters beside the facts every result records (the object's name, not its spec).
    context = {key: v for key, v in params.items() if key not in ("seeds", "landmarks", "object")}
    if isinstance(spec, ExploreSpec):
        summary = run_explore(spec, context=context).summary
    else:
        outcome = run_reach(spec, context=context)
        summary, result, base = outcome.summary, outcome.result, outcome.baseline_attempts
        final = summary["final_window"]
        stage2 = slice(spec.config.representation_epochs, None)
        summary["per_seed_final_attempts"] = result.attempts[:, -final:].mean(axis=1).tolist()
        summary["per_seed_final_baseline"] = base[:, -final:].mean(axis=1).tolist()
        summary["per_seed_mean_stage2_attempts"] = result.attempts[:, stage2].mean(axis=1).tolist()
        epochs = spec.config.epochs
        width = max(1, epochs // 500)
        bins = np.arange(0, epochs, width)
        summary["median_curve"] = {
            "epoch": (bins + width).tolist(),
            "model": np.add.reduceat(np.median(result.attempts, axis=0), bins).astype(float).tolist(),
            "baseline": np.add.reduceat(np.median(base, axis=0), bins).astype(float).tolist(),
            "width": width,
        }
    summary["wall_s"] = time.perf_counter() - started
    return summary


def tidy_rows(results: dict) -> list[dict]:
    rows = []
    for name, s in sorted(results.items()):
        cfg = s["config"]
        base = {k: cfg.get(k) for k in ("kind", "object", "hand", "world", "landmarks", "mode")}
        if cfg.get("kind") == "explore":
            for i, seed in enumerate(s["seeds"]):
                rows.append(
                    base
                    | {
                        "run": name,
                        "seed": seed,
                        "p_max_online": s["p_max"]["per_seed"][i],
                        "p_max_heldout": s["held_out"]["p_max"]["per_seed"][i],
                        "d_geodesic_online": s["d_geodesic"]["per_seed"][i],
                        "d_geodesic_heldout": s["held_out"]["d_geodesic"]["per_seed"][i],
                        "chance_p_max": s["chance"]["p_max"],
                        "chance_d_geodesic": s["chance"]["d_geodesic"],
                        "ceiling_p_max_heldout": s["held_out"]["ceiling"]["p_max"]["per_seed"][i],
                    }
                )
        else:
            for i, seed in enumerate(cfg["seeds"]):
                rows.append(
                    base
                    | {
                        "run": name,
                        "seed": seed,
                        "final_attempts": s["per_seed_final_attempts"][i],
                        "final_baseline_attempts": s["per_seed_final_baseline"][i],
                        "mean_stage2_attempts": s["per_seed_mean_stage2_attempts"][i],
                        "optimum": s["final_median_attempts"]["optimum"],
                    }
                )
    return rows


def write_table(rows: list[dict], path: Path) -> None:
    fields: list[str] = []
    for r in rows:
        fields += [k for k in r if k not in fields]
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)


def reproduce(
    out: Path,
    scale: Scale = FULL,
    backend: str = "local",
    workers: int | None = None,
    progress: Callable[[float], None] | None = None,
    log: Callable[[str], None] = print,
    runs: list[Run] | None = None,
) -> tuple[Path, SweepResult]:
    """Run (or resume) the sweep into ``out``/runs, then write the table, figures and REPORT.md."""
    out = Path(out)
    started = time.perf_counter()
    runs = plan(scale) if runs is None else runs
    sweep = run_sweep(runs, execute, out / "runs", backend, workers, progress, log)
    write_table(tidy_rows(sweep.results), out / "results.csv")
    reproduction_figures(sweep.results, out, MODES)
    path = report(sweep.results, sweep, scale, out, time.perf_counter() - started, backend)
    atomic_write(out / "claims.json", json.dumps(claims(sweep.results), indent=2) + "\n")
    return path, sweep


def total_cost(runs: list[Run]) -> float:
    return float(math.fsum(r.cost for r in runs))
