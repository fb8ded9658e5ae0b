"""Figures as PNG (headless matplotlib): the paper's Figures 3 and 4 from explore summaries."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # never a window
import matplotlib.pyplot as plt

HAND_STYLE = {"articulated": ("tab:blue", "o"), "unarticulated": ("tab:orange", "s")}


def _errorbar(ax, xs, stats, label, color, marker):
    means = [s["mean"] for s in stats]
    lo = [s["mean"] - (s["ci95"][0] if s["ci95"][0] is not None else s["mean"]) for s in stats]
    hi = [(s["ci95"][1] if s["ci95"][1] is not None else s["mean"]) - s["mean"] for s in stats]
    ax.errorbar(xs, means, yerr=[lo, hi], label=label, color=color, marker=marker, capsize=3)


def landmark_figure(summaries: Sequence[dict], path: Path, phase: str = "held_out") -> Path:
    """P_max and D_geodesic against landmarks, a column per object, a line per hand.

    ``phase`` is ``"held_out"`` or ``"online"``; chance and the symmetry ceiling are drawn too.
    """
    objects = sorted({s["config"]["object"] for s in summaries})
    fig, axes = plt.subplots(2, len(objects), figsize=(5.5 * len(objects), 7.5), squeeze=False)
    for col, obj in enumerate(objects):
        runs = [s for s in summaries if s["config"]["object"] == obj]
        for hand in sorted({s["config"]["hand"] for s in runs}):
            mine = sorted((s for s in runs if s["config"]["hand"] == hand), key=lambda s: s["config"]["landmarks"])
            xs = [s["config"]["landmarks"] for s in mine]
            figures = [s if phase == "online" else s["held_out"] for s in mine]
            color, marker = HAND_STYLE.get(hand, ("tab:gray", "^"))
            _errorbar(axes[0, col], xs, [f["p_max"] for f in figures], f"{hand} hand", color, marker)
            _errorbar(axes[1, col], xs, [f["d_geodesic"] for f in figures], f"{hand} hand", color, marker)
            if hand == "articulated":
                ceiling = [f["ceiling"]["p_max"]["mean"] for f in figures]
                floor = [f["ceiling"]["d_geodesic"]["mean"] for f in figures]
                axes[0, col].plot(xs, ceiling, ":", color="tab:green", label="symmetry ceiling")
                axes[1, col].plot(xs, floor, ":", color="tab:green", label="symmetry floor")
        chance = runs[0]["chance"]
        axes[0, col].axhline(chance["p_max"], color="k", ls="--", lw=1, label="chance")
        axes[1, col].axhline(chance["d_geodesic"], color="k", ls="--", lw=1, label="chance")
        axes[0, col].set_title(f"{obj} ({phase.replace('_', '-')})")
        axes[0, col].set_ylabel("P_max")
        axes[1, col].set_ylabel("D_geodesic (squares)")
        axes[1, col].set_xlabel("tactile landmarks")
        axes[0, col].set_yscale("log")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.suptitle("Place code of the MSOM: mean and 95 % CI over seeds")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _rolling(values, width: int):
    import numpy as np

    width = max(1, min(width, len(values)))
    kernel = np.ones(width) / width
    return np.convolve(values, kernel, mode="valid"), np.arange(width - 1, len(values)) + 1


def reach_figure(attempts, reward, baseline, baseline_reward, optimum: int, title: str, path: Path) -> Path:
    """Figure 6: median attempts per epoch (model, baseline, optimum) and median reward."""
    import numpy as np

    model_m, base_m = np.median(attempts, axis=0), np.median(baseline, axis=0)
    width = max(1, len(model_m) // 200)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 8), sharex=True)
    for values, label, color in ((model_m, "model", "tab:blue"), (base_m, "random walk with memory", "tab:orange")):
        smooth, x = _rolling(values, width)
        ax1.plot(x, smooth, color=color, label=label)
    ax1.axhline(optimum, color="k", ls="--", lw=1, label=f"optimum ({optimum})")
    ax1.axhline(12.5, color="tab:blue", ls=":", lw=1, label="paper: model 12.5")
    ax1.axhline(13.5, color="tab:orange", ls=":", lw=1, label="paper: baseline 13.5")
    ax1.set_ylabel(f"median attempts per epoch\n(rolling mean over {width} epochs)")
    ax1.set_ylim(0, 105)
    ax1.legend(fontsize=8, loc="center right")
    ax1.grid(alpha=0.3)
    tail = max(1, len(model_m) // 10)
    inset = ax1.inset_axes([0.25, 0.36, 0.38, 0.28])
    xs = np.arange(len(model_m) - tail, len(model_m)) + 1
    inset.plot(xs, _rolling(model_m, width)[0][-tail:], color="tab:blue")
    inset.plot(xs, _rolling(base_m, width)[0][-tail:], color="tab:orange")
    inset.axhline(optimum, color="k", ls="--", lw=1)
    inset.set_title("last tenth", fontsize=8)
    inset.tick_params(labelsize=7)
    for values, label, color in (
        (np.median(reward, axis=0), "model", "tab:blue"),
        (np.median(baseline_reward, axis=0), "random walk with memory", "tab:orange"),
    ):
        smooth, x = _rolling(values, width)
        ax2.plot(x, smooth, color=color, label=label)
    ax2.set_ylabel("median reward per epoch")
    ax2.set_xlabel("epoch")
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
