"""Figures as PNG (headless matplotlib): the paper's Figures 3, 4, 6 and 7 from run summaries,
and the capacity study's."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # never a window
import matplotlib.pyplot as plt
import numpy as np
from scipy.sparse.csgraph import shortest_path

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
    return save(fig, path)


def save(fig, path: Path) -> Path:
    """Lay ``fig`` out, write it to ``path`` (its folder made) and close it."""
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _rolling(values, width: int):
    width = max(1, min(width, len(values)))
    kernel = np.ones(width) / width
    return np.convolve(values, kernel, mode="valid"), np.arange(width - 1, len(values)) + 1


def reach_figure(attempts, reward, baseline, baseline_reward, optimum: int, title: str, path: Path) -> Path:
    """Figure 6: median attempts per epoch (model, baseline, optimum) and median reward."""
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
    return save(fig, path)


def _legend_and_save(fig, ax, path: Path) -> Path:
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return save(fig, path)


def reproduction_figures(results: dict, out: Path, modes: Sequence[str] = ("paper", "improved")) -> list[Path]:
    """The reproduction's figures from its runs' summaries: Figures 3 and 4 (``figures_3_4.png``),
    6 and 7 (``figure_6.png``, ``figure_7.png``), as far as the runs are there."""
    paths = []
    explores = [s for name, s in sorted(results.items()) if name.startswith("explore-")]
    if explores:
        paths.append(landmark_figure(explores, out / "figures_3_4.png"))
    reach = {name: s for name, s in results.items() if name.startswith("reach-")}
    if reach:
        fig, ax = plt.subplots(figsize=(8, 5))
        for mode, colour in zip(modes, ("tab:blue", "tab:green"), strict=True):
            s = reach.get(f"reach-cube-{mode}-k0")
            if s:
                c = s["median_curve"]
                ax.plot(c["epoch"], np.array(c["model"]) / c["width"], color=colour, label=f"model, {mode} mode")
                base = np.array(c["baseline"]) / c["width"]
                ax.plot(
                    c["epoch"], base, color="tab:orange", label="random walk with memory" if mode == "paper" else None
                )
                ax.axhline(s["final_median_attempts"]["optimum"], color="k", ls="--", lw=1)
        ax.axhline(12.5, color="tab:blue", ls=":", lw=1, label="paper: model 12.5")
        ax.axhline(13.5, color="tab:orange", ls=":", lw=1, label="paper: baseline 13.5")
        ax.set(
            xlabel="epoch",
            ylabel="median attempts per epoch (binned)",
            ylim=(0, 105),
            title="Figure 6: cube, no landmarks",
        )
        paths.append(_legend_and_save(fig, ax, out / "figure_6.png"))
        fig, ax = plt.subplots(figsize=(7, 4.5))
        baseline: dict[int, float] = {}
        for mode, colour in zip(modes, ("tab:blue", "tab:green"), strict=True):
            ks = sorted(int(s["config"]["landmarks"]) for s in reach.values() if s["config"]["mode"] == mode)
            if not ks:
                continue
            finals = [reach[f"reach-cube-{mode}-k{k}"]["final_median_attempts"] for k in ks]
            ax.plot(ks, [f["model"] for f in finals], "o-", color=colour, label=f"model, {mode} mode")
            baseline.update({k: f["baseline"] for k, f in zip(ks, finals, strict=True)})
        ks = sorted(baseline)
        ax.plot(ks, [baseline[k] for k in ks], "s--", color="tab:orange", label="random walk with memory")
        ax.set(xlabel="landmarks", ylabel="final median attempts per epoch", title="Figure 7: cube", ylim=(0, 105))
        paths.append(_legend_and_save(fig, ax, out / "figure_7.png"))
    return paths


def capacity_figure(rows: list[dict], path: Path, clones: int) -> Path:
    """The capacity study: held-out P_max as a fraction of the ceiling against landmarks, per
    object, learner and hand; and against the MSOM's map size (cube, palm/finger hand)."""
    objects = sorted({r["object"] for r in rows})
    fig, axes = plt.subplots(1, len(objects) + 1, figsize=(5 * (len(objects) + 1), 5.6), squeeze=False)
    styles = {
        ("msom", 100, "articulated"): "C0-o",
        ("msom", 100, "unarticulated"): "C0--s",
        ("hopfield", 100, "articulated"): "C3-o",
        ("hopfield", 100, "unarticulated"): "C3--s",
        ("hopfield", clones, "articulated"): "C1:^",
        ("clone", clones, "articulated"): "C2-o",
        ("clone", clones, "unarticulated"): "C2--s",
        ("fold", clones, "articulated"): "C4-o",
        ("fold", clones, "unarticulated"): "C4--s",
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
        # below the panel: the curves fill it
        ax.legend(fontsize=7, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.14))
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
    if ax.get_legend_handles_labels()[0]:  # rows without the MSOM (one learner's): an empty panel
        ax.legend(fontsize=8)
    return save(fig, path)


def confusion_figure(panels: Sequence[tuple[str, np.ndarray, np.ndarray]], path: Path) -> Path:
    """Learned states against the world's quotient classes, one panel per ``(title, learned, true)``
    (a label per step each): how many steps each pair shares, on a log scale. Rows are the learned
    states ordered by their most common class, so that an exact recovery is a diagonal and a
    learned state that holds two classes a row with two marks."""
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4.6), squeeze=False)
    for ax, (title, learned, true) in zip(axes[0], panels, strict=True):
        rows, r = np.unique(learned, return_inverse=True)
        cols, c = np.unique(true, return_inverse=True)
        counts = np.zeros((len(rows), len(cols)))
        np.add.at(counts, (r, c), 1.0)
        order = np.lexsort((-counts.max(axis=1), counts.argmax(axis=1)))
        image = ax.imshow(np.log10(1 + counts[order]), aspect="auto", interpolation="nearest", cmap="magma_r")
        ax.set(title=title, xlabel=f"quotient class ({len(cols)})", ylabel=f"learned state ({len(rows)})")
        fig.colorbar(image, ax=ax, label="log10(1 + steps)")
    return save(fig, path)


def _walk_graph(labels: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nodes (labels, sorted) and the undirected adjacency of the steps taken between them."""
    nodes, z = np.unique(labels, return_inverse=True)
    link = ~np.asarray(starts, bool)[1:]
    adjacency = np.zeros((len(nodes), len(nodes)), bool)
    adjacency[z[:-1][link], z[1:][link]] = True
    return nodes, adjacency | adjacency.T


def _layout(adjacency: np.ndarray) -> np.ndarray:
    """Positions in the plane by classical scaling of the graph's shortest-path distances (a
    node unreachable from another is put one step beyond the farthest)."""
    d = shortest_path(adjacency.astype(float), unweighted=True, directed=False)
    d[~np.isfinite(d)] = np.nanmax(np.where(np.isfinite(d), d, np.nan)) + 1
    n = len(d)
    j = np.eye(n) - 1.0 / n
    w, v = np.linalg.eigh(-0.5 * j @ (d**2) @ j)
    top = np.argsort(w)[::-1][:2]
    return v[:, top] * np.sqrt(np.maximum(w[top], 0.0))


def _edges(ax, xy: np.ndarray, adjacency: np.ndarray, colour="0.8") -> None:
    i, j = np.nonzero(np.triu(adjacency, 1))
    ax.plot(np.stack([xy[i, 0], xy[j, 0]]), np.stack([xy[i, 1], xy[j, 1]]), "-", color=colour, lw=0.5, zorder=1)


def graph_figure(panels: Sequence[tuple[str, np.ndarray, np.ndarray, np.ndarray]], path: Path) -> Path:
    """The learned graph and the world's quotient graph, one row per ``(title, learned, true,
    starts)`` (a label per step each; ``starts`` true where a sequence began). Each graph is the
    steps taken between its states. Left, the learned graph laid out by classical scaling of its
    own path lengths; middle, the same graph with each learned state put where the quotient's
    layout has the class most of its steps were in (jittered), its edges red where they join
    classes the quotient does not; right, the quotient's graph. A class is coloured by its angle
    in the quotient's layout and a learned state by its class's colour: a recovered structure
    shows the same colours in the same arrangement, and the middle panel without red."""
    fig, axes = plt.subplots(len(panels), 3, figsize=(15, 5 * len(panels)), squeeze=False)
    rng = np.random.default_rng(0)
    for row, (title, learned, true, starts) in zip(axes, panels, strict=True):
        classes, true_adj = _walk_graph(true, starts)
        at = _layout(true_adj)
        angle = (np.arctan2(at[:, 1], at[:, 0]) / (2 * np.pi)) % 1.0
        colours = plt.cm.hsv(angle)
        states, learned_adj = _walk_graph(learned, starts)
        majority = np.searchsorted(classes, [np.bincount(true[learned == s]).argmax() for s in states])
        spread = 0.02 * np.ptp(at, axis=0).max()
        placed = (
            at[majority] + rng.normal(0.0, spread, (len(states), 2)) * (np.bincount(majority)[majority] > 1)[:, None]
        )
        foreign = learned_adj & ~true_adj[np.ix_(majority, majority)] & (majority[:, None] != majority[None, :])
        own = _layout(learned_adj)
        _edges(row[0], own, learned_adj)
        _edges(row[1], placed, learned_adj & ~foreign)
        _edges(row[1], placed, foreign, "red")
        _edges(row[2], at, true_adj)
        n_foreign = int(np.triu(foreign, 1).sum())
        for ax, xy, c, name in (
            (row[0], own, colours[majority], f"learned graph ({len(states)} states)"),
            (row[1], placed, colours[majority], f"placed at their classes ({n_foreign} foreign edges)"),
            (row[2], at, colours, f"quotient graph ({len(classes)} classes)"),
        ):
            ax.scatter(xy[:, 0], xy[:, 1], s=14, c=c, edgecolors="k", linewidths=0.3, zorder=2)
            ax.set(title=name, xticks=[], yticks=[])
            ax.set_aspect("equal", adjustable="datalim")
        row[0].set_ylabel(title)
    return save(fig, path)
