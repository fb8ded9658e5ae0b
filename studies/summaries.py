"""Summaries of runs over seeds: means with 95 % confidence intervals, the results' stable JSON
schemas, and the tables the commands print."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import stats

from haptics.versions import versions
from learning.explore import ExploreResult, Figures

METRICS: tuple[tuple[str, str, str], ...] = (
    ("p_max", "p_max", "P_max"),
    ("p_max_top3", "p_max_top", "P_max top-3"),
    ("d_geodesic", "d_geodesic", "D_geodesic"),
)
"""(JSON key, attribute of Figures / Levels, table label) for each reported metric."""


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
    learner = result.config.learner
    summary["mode"] = "paper" if learner.name == "msom" and learner.units == 100 else "improved"
    if context.get("frame") == "world":
        summary["mode"] = "control"  # x(t) carries world-frame positions: not the model
    summary["learner"] = learner.name
    summary["config"] = {**context, **result.config.as_dict()}
    summary["versions"] = versions()
    return summary


def _cell(stat: dict | None) -> str:
    if stat is None:
        return "-"
    lo, hi = stat["ci95"]
    if lo is None:
        return f"{stat['mean']:.3f}"
    return f"{stat['mean']:.3f} [{lo:.3f}, {hi:.3f}]"


def _posed(cfg: dict) -> str:
    """The object's poses and x(t)'s frame, when they are not the defaults."""
    out = ""
    if cfg.get("frame") == "world":
        out += "; x(t) + world-frame palm position"
    if cfg.get("object_pose"):
        out += f"; object at {cfg['object_pose']}"
    if cfg.get("heldout_pose"):
        out += f"; held out at {cfg['heldout_pose']}"
    return out


def units_of(learner: dict) -> int:
    """The pattern size of a learner as a result's ``config`` records it."""
    return learner["side"] ** 2 if learner["name"] == "msom" else learner["units"]


def _learner(cfg: dict) -> str:
    """E.g. ``msom learner, 100 units``."""
    learner = cfg["learner"] if isinstance(cfg.get("learner"), dict) else cfg["config"]["learner"]
    return f"{learner['name']} learner, {units_of(learner)} units"


def verdict(summary: dict) -> str:
    """What the place code's P_max says, in one line: against chance and the symmetry ceiling."""
    phase = summary["held_out"] or summary
    p, chance, ceiling = phase["p_max"]["mean"], summary["chance"]["p_max"], phase["ceiling"]["p_max"]["mean"]
    where = "held-out" if summary["held_out"] else "online"
    return (
        f"{where} P_max {p:.3f}: {p / chance:.1f} times chance ({chance:.3f}), "
        f"{p / ceiling:.2f} of the symmetry ceiling ({ceiling:.3f}: what no learner can beat)"
    )


def explore_table(summary: dict) -> str:
    """A readable table of an ``explore_summary``."""
    cfg = summary["config"]
    seeds = summary["seeds"]
    held = summary["held_out"]
    head = (
        f"{cfg['object']} ({cfg['locations']} locations), {cfg['hand']} hand, {cfg['landmarks']} landmarks, "
        f"{cfg['world']} world, {summary['mode']} mode ({_learner(cfg)}){_posed(cfg)}\n"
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
    lines.append(verdict(summary))
    physics = summary.get("physics")
    if physics:
        n = max(1, physics["actions"])
        lines.append(
            f"physics: {physics['actions']} actions tried, {physics['allowed'] / n:.2f} allowed, "
            f"{physics['blocked'] / n:.2f} blocked, {physics['lost_contact'] / n:.2f} lost contact, "
            f"{physics['faults']} faults"
        )
        if physics.get("placements_refused"):  # results written before placements were counted lack it
            lines[-1] += f"; {physics['placements']} placements, {physics['placements_refused']} refused"
    return head + "\n".join(lines)


PAPER_REACH = {"model": 12.5, "baseline": 13.5}
"""The paper's final median attempts on the cube (section 5.3), for reference beside ours."""


def reach_windows(epochs: int) -> tuple[int, int]:
    """(first epoch of the U test, epochs averaged for the final figure).

    The paper tests epochs 45,000 to 50,000 of 50,000: the last tenth; the final figure is the
    per-epoch median over seeds, averaged over the last 500 epochs (or the last tenth if fewer).
    """
    return epochs - max(1, epochs // 10), min(500, max(1, epochs // 10))


def reach_summary(attempts: np.ndarray, reward: np.ndarray, baseline: np.ndarray, optimum: int, context: dict) -> dict:
    """The stable JSON schema of ``haptics reach --json``."""
    epochs = attempts.shape[1]
    first_test, final = reach_windows(epochs)
    model_median = np.median(attempts, axis=0)
    base_median = np.median(baseline, axis=0)
    test = stats.mannwhitneyu(model_median[first_test:], base_median[first_test:], alternative="less")
    return {
        "final_median_attempts": {
            "model": float(model_median[-final:].mean()),
            "baseline": float(base_median[-final:].mean()),
            "optimum": int(optimum),
        },
        "paper_final_median_attempts": PAPER_REACH,
        "last_epoch_median_attempts": {"model": float(model_median[-1]), "baseline": float(base_median[-1])},
        "final_median_reward": float(np.median(reward, axis=0)[-final:].mean()),
        "mann_whitney_p": float(test.pvalue),
        "mann_whitney_u": float(test.statistic),
        "tested_epochs": [int(first_test), int(epochs)],
        "final_window": int(final),
        "config": context,
        "versions": versions(),
    }


def reach_table(summary: dict) -> str:
    f, paper = summary["final_median_attempts"], summary["paper_final_median_attempts"]
    cfg = summary["config"]
    lo, hi = summary["tested_epochs"]
    lines = [
        f"{cfg['object']}, {cfg['world']} world, {cfg['landmarks']} landmarks, {cfg['mode']} mode ({_learner(cfg)}), "
        f"{len(cfg['seeds'])} seeds x {cfg['epochs']} epochs",
        f"median attempts per epoch (mean of the last {summary['final_window']} epochs' medians over seeds):",
        f"  model     {f['model']:7.2f}   (paper {paper['model']})",
        f"  baseline  {f['baseline']:7.2f}   (random walk with memory; paper {paper['baseline']})",
        f"  optimum   {f['optimum']:7d}   (shortest legal sequence)",
        f"one-sided Mann-Whitney U (model < baseline) over epochs {lo + 1}-{hi}: p = {summary['mann_whitney_p']:.3g}",
        f"wall time {summary['wall_s']:.1f} s" + (f" (stage 2: {cfg['engine']})" if "engine" in cfg else ""),
    ]
    return "\n".join(lines)
