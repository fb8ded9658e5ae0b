"""Summaries of runs over seeds: means with 95 % confidence intervals, JSON and tables."""

from __future__ import annotations

import dataclasses
import importlib.metadata
import math
from collections.abc import Sequence

import numpy as np
from scipy import stats

from learning.explore import ExploreResult, Figures

METRICS: tuple[tuple[str, str, str], ...] = (
    ("p_max", "p_max", "P_max"),
    ("p_max_top3", "p_max_top", "P_max top-3"),
    ("d_geodesic", "d_geodesic", "D_geodesic"),
)
"""(JSON key, attribute of Figures / Levels, table label) for each reported metric."""

PACKAGES = ("numpy", "scipy", "torch", "mujoco", "dm-control", "trimesh", "rerun-sdk")
"""Packages whose versions a result records."""


def mean_ci95(values: Sequence[float]) -> dict:
    """``{"mean", "ci95": [lo, hi], "per_seed"}``; Student-t interval, null below two seeds."""
    v = np.asarray(values, dtype=np.float64)
    mean = float(v.mean())
    if len(v) < 2:
        ci: list[float | None] = [None, None]
    else:
        half = float(stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v)))
        ci = [mean - half, mean + half]
    return {"mean": mean, "ci95": ci, "per_seed": [float(x) for x in v]}


def versions() -> dict[str, str | None]:
    out: dict[str, str | None] = {}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def _phase(figures: list[Figures]) -> dict:
    out = {key: mean_ci95([getattr(f, attr) for f in figures]) for key, attr, _ in METRICS}
    out["ceiling"] = {key: mean_ci95([getattr(f.ceiling, attr) for f in figures]) for key, attr, _ in METRICS}
    out["first_try_allowed"] = mean_ci95([f.first_try_allowed for f in figures])
    return out


def explore_summary(result: ExploreResult, context: dict) -> dict:
    """The stable JSON schema of ``haptics explore --json``; ``context`` adds run facts."""
    online = _phase(result.online)
    summary = {key: online[key] for key, _, _ in METRICS}
    summary["chance"] = {key: getattr(result.chance, attr) for key, attr, _ in METRICS}
    summary["ceiling"] = online["ceiling"]
    summary["first_try_allowed"] = online["first_try_allowed"]
    summary["held_out"] = None if result.held_out is None else _phase(result.held_out)
    summary["seeds"] = result.seeds
    summary["mode"] = "paper"
    summary["config"] = {**context, **dataclasses.asdict(result.config)}
    summary["versions"] = versions()
    return summary


def _cell(stat: dict | None) -> str:
    if stat is None:
        return "-"
    lo, hi = stat["ci95"]
    if lo is None:
        return f"{stat['mean']:.3f}"
    return f"{stat['mean']:.3f} [{lo:.3f}, {hi:.3f}]"


def explore_table(summary: dict) -> str:
    """A readable table of an ``explore_summary``."""
    cfg = summary["config"]
    seeds = summary["seeds"]
    held = summary["held_out"]
    head = (
        f"{cfg['object']} ({cfg['locations']} locations), {cfg['hand']} hand, {cfg['landmarks']} landmarks, "
        f"{cfg['world']} world, {summary['mode']} mode\n"
        f"{len(seeds)} seed{'s' if len(seeds) != 1 else ''} ({seeds[0]}..{seeds[-1]}), {cfg['steps']} steps, "
        f"window {cfg['window']}, held-out {cfg['heldout_steps']} steps; mean [95 % CI]\n"
    )
    cols = ("metric", "online", "held-out", "chance", "ceiling (held-out)")
    rows = []
    for key, _, label in METRICS:
        ceiling = (held or summary)["ceiling"][key]
        name = label + (" (floor)" if key == "d_geodesic" else "")
        rows.append(
            (
                label,
                _cell(summary[key]),
                _cell(held[key] if held else None),
                f"{summary['chance'][key]:.3f}",
                _cell(ceiling) + ("  floor" if name != label else ""),
            )
        )
    rows.append(
        (
            "first try allowed",
            _cell(summary["first_try_allowed"]),
            _cell(held["first_try_allowed"] if held else None),
            "",
            "",
        )
    )
    widths = [max(len(r[i]) for r in (cols, *rows)) for i in range(len(cols))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in (cols, *rows)]
    physics = summary.get("physics")
    if physics:
        n = max(1, physics["actions"])
        lines.append(
            f"physics: {physics['actions']} actions tried, {physics['allowed'] / n:.2f} allowed, "
            f"{physics['blocked'] / n:.2f} blocked, {physics['lost_contact'] / n:.2f} lost contact, "
            f"{physics['faults']} faults"
        )
    return head + "\n".join(lines)
