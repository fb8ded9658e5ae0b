"""The paper's experiments as one sweep: Figures 3 and 4 (place code against landmarks),
Figure 6 (goal-oriented learning against the random walk with memory) and Figure 7 (against
landmarks), with a results table, the figures and ``REPORT.md``: each claim of the paper
beside our figure, chance and the symmetry ceiling, and whether it holds.

Worlds: the articulated hand explores and reaches on the physics-checked table (``table``:
every outcome measured by MuJoCo, at table speed); the palm-only hand has no physical
model, so it runs on the reference rules. The report names the world of every figure.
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
from scipy import stats

from learning.sweep import Run, SweepResult, run_sweep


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
MODES = ("paper", "improved")


def world_of(hand: str) -> str:
    return "table" if hand == "articulated" else "reference"


def explore_params(
    obj: str, hand: str, k, seeds: list[int], steps: int, heldout: int, learner: str = "msom", side: int = 10
) -> dict:
    """The parameters ``execute`` takes for one exploration run (of 30 seeds, say)."""
    params = {
        "kind": "explore",
        "object": obj,
        "hand": hand,
        "world": world_of(hand),
        "landmarks": k,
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
        for k in counts:
            params = explore_params(obj, hand, k, seeds, scale.steps, scale.heldout, learner)
            cost = scale.seeds * (scale.steps + scale.heldout)
            runs.append(Run(f"explore-{obj}-{hand}-k{k}{tag}", params, cost=cost))
    for mode in MODES:
        for k in scale.reach_landmarks:
            params = {
                "kind": "reach",
                "object": "cube",
                "hand": "articulated",
                "world": "table",
                "landmarks": k,
                "mode": mode,
                "seeds": seeds,
                "epochs": scale.epochs,
                "representation_epochs": scale.representation_epochs,
                "learner": learner,
            }
            per_epoch = 100 if mode == "paper" else 12  # attempts an epoch takes, about
            slower = 1 if learner == "msom" else 7  # stage 2 runs compiled for the MSOM only
            cost = scale.seeds * scale.epochs * per_epoch / 40 * slower
            runs.append(Run(f"reach-cube-{mode}-k{k}{tag}", params, cost=cost))
    return runs


def learner_configs(params: dict, reach: bool) -> dict:
    """The learner fields of a run's config: ``learner`` (default msom) and ``side`` (the map is
    side x side units; the Hopfield learner and the clone HMM get as many units)."""
    from learning.clone import CloneConfig
    from learning.hopfield import HopfieldConfig
    from learning.msom import MSOMConfig

    side = int(params.get("side", 10))
    msom = MSOMConfig(side=side, decay_steps=2_500) if reach else MSOMConfig(side=side)
    units = side * side
    return {
        "learner": params.get("learner", "msom"),
        "msom": msom,
        "hopfield": HopfieldConfig(units=units),
        "clone": CloneConfig(units=units),
    }


def execute(params: dict) -> dict:
    """One run of the sweep (a module-level function, so that pools and Ray can call it)."""
    import torch

    from haptics.box import parse_object
    from haptics.rules import rules_for
    from haptics.table import compile_rules
    from haptics.worlds import world_factory

    torch.set_num_threads(1)
    started = time.perf_counter()
    box = parse_object(params["object"])
    k = box.n_locations if params["landmarks"] == "all" else int(params["landmarks"])
    make_world = world_factory(box, params["hand"], params["world"], k)
    context = {key: v for key, v in params.items() if key != "seeds"} | {"landmarks": k, "locations": box.n_locations}
    context["object"] = box.name
    if params["kind"] == "explore":
        from learning.explore import ExploreConfig, explore
        from learning.report import explore_summary

        config = ExploreConfig(
            steps=params["steps"], heldout_steps=params["heldout"], **learner_configs(params, reach=False)
        )
        summary = explore_summary(explore(make_world, params["seeds"], config), context)
    else:
        from learning.reach import ReachConfig, random_walk_with_memory, reach
        from learning.report import reach_summary, reach_windows

        config = ReachConfig(
            epochs=params["epochs"],
            representation_epochs=params.get("representation_epochs", 50),
            mode=params["mode"],
            **learner_configs(params, reach=True),
        )
        result = reach(make_world, params["seeds"], config)
        walk = world_factory(box, "articulated", params["world"], 0)
        empty = np.random.default_rng(0)
        base, _ = random_walk_with_memory(
            lambda n: walk([empty] * n), params["seeds"], config.epochs, config.max_attempts
        )
        optimum = len(compile_rules(rules_for("articulated", box)).shortest_to_goal())
        summary = reach_summary(result.attempts, result.reward, base, optimum, context | {"seeds": params["seeds"]})
        _, final = reach_windows(config.epochs)
        stage2 = slice(config.representation_epochs, None)
        summary["per_seed_final_attempts"] = result.attempts[:, -final:].mean(axis=1).tolist()
        summary["per_seed_final_baseline"] = base[:, -final:].mean(axis=1).tolist()
        summary["per_seed_mean_stage2_attempts"] = result.attempts[:, stage2].mean(axis=1).tolist()
        width = max(1, config.epochs // 500)
        bins = np.arange(0, config.epochs, width)
        summary["median_curve"] = {
            "epoch": (bins + width).tolist(),
            "model": np.add.reduceat(np.median(result.attempts, axis=0), bins).astype(float).tolist(),
            "baseline": np.add.reduceat(np.median(base, axis=0), bins).astype(float).tolist(),
            "width": width,
        }
    summary["wall_s"] = time.perf_counter() - started
    return summary


# -- the report ------------------------------------------------------------------------------


def _explore(results: dict, obj: str, hand: str, k) -> dict | None:
    return results.get(f"explore-{obj}-{hand}-k{k}")


def _per_seed(summary: dict, metric: str) -> np.ndarray:
    return np.array(summary["held_out"][metric]["per_seed"])


def _ci(summary: dict, metric: str) -> str:
    s = summary["held_out"][metric]
    lo, hi = s["ci95"]
    return f"{s['mean']:.3f}" if lo is None else f"{s['mean']:.3f} [{lo:.3f}, {hi:.3f}]"


def _spearman(pairs: list[tuple[float, float]]) -> tuple[float, float]:
    x, y = np.array(pairs, dtype=np.float64).T
    if len(set(x.tolist())) < 2 or np.all(y == y[0]):
        return 0.0, 1.0
    rho, p = stats.spearmanr(x, y)
    return float(rho), float(p)


def _u_greater(a: np.ndarray, b: np.ndarray) -> float:
    if np.all(a == a[0]) and np.all(b == b[0]) and a[0] == b[0]:
        return 1.0
    return float(stats.mannwhitneyu(a, b, alternative="greater").pvalue)


def claims(results: dict, alpha: float = 0.01) -> list[dict]:
    """C1 to C7 with our evidence: figure, chance, ceiling, verdict, and the cause where it fails."""
    out = []

    def add(claim, paper, ours, chance, ceiling, holds, why=""):
        out.append({"claim": claim, "paper": paper, "ours": ours, "chance": chance, "ceiling": ceiling})
        out[-1].update({"holds": holds, "why": why})

    cube0 = _explore(results, "cube", "articulated", 0)
    if cube0:
        lo = cube0["held_out"]["p_max"]["ci95"][0]
        chance = cube0["chance"]["p_max"]
        add(
            "C1 P_max on the bare cube beats chance",
            "Fig. 3: P_max above chance with no landmarks",
            f"held-out P_max {_ci(cube0, 'p_max')}",
            f"{chance:.3f}",
            f"{cube0['held_out']['ceiling']['p_max']['mean']:.3f}",
            lo is not None and lo > chance,
            "On the bare cube every square is mapped onto every other by a rotation, and egocentric "
            "input cannot tell rotated squares apart: the symmetry ceiling is chance up to the "
            "window's uneven visits (MODEL.md section 6), so no learner can beat chance here.",
        )
    for claim, metric, sign in (
        ("C2 P_max rises with landmarks", "p_max", 1),
        ("C5 D_geodesic falls with landmarks", "d_geodesic", -1),
    ):
        parts, ok = [], True
        for obj in ("cube", "cuboid"):
            pairs = []
            for k in (0, 4, 12, "all"):
                s = _explore(results, obj, "articulated", k)
                if s:
                    kk = s["config"]["landmarks"]
                    pairs += [(kk, v) for v in _per_seed(s, metric)]
            if pairs:
                rho, p = _spearman(pairs)
                ok &= sign * rho > 0 and p < alpha
                parts.append(f"{obj}: Spearman rho {rho:+.2f} (p {p:.2g})")
        if claim.startswith("C5"):
            below = []
            for obj in ("cube", "cuboid"):
                s = _explore(results, obj, "articulated", 4)
                if s:
                    hi = s["held_out"]["d_geodesic"]["ci95"][1]
                    below.append(hi is not None and hi < s["chance"]["d_geodesic"])
                    parts.append(
                        f"{obj} 4 landmarks: D {_ci(s, 'd_geodesic')} vs chance {s['chance']['d_geodesic']:.3f}"
                    )
            ok &= all(below) and bool(below)
            claim = "C5 D_geodesic is below chance and falls with landmarks"
        if parts:
            add(claim, "Fig. 3/4" if metric == "p_max" else "Fig. 4", "; ".join(parts), "", "", ok)
    cube, cuboid = _explore(results, "cube", "articulated", 0), _explore(results, "cuboid", "articulated", 0)
    if cube and cuboid:
        p = _u_greater(_per_seed(cuboid, "p_max"), _per_seed(cube, "p_max"))
        add(
            "C3 the cuboid beats the cube",
            "Fig. 3: higher P_max on the cuboid",
            f"no landmarks, held-out P_max: cuboid {_ci(cuboid, 'p_max')}, cube {_ci(cube, 'p_max')}; "
            f"one-sided U p {p:.2g}",
            f"{cuboid['chance']['p_max']:.3f} / {cube['chance']['p_max']:.3f}",
            f"{cuboid['held_out']['ceiling']['p_max']['mean']:.3f} / "
            f"{cube['held_out']['ceiling']['p_max']['mean']:.3f}",
            p < alpha,
        )
    parts, ok, any_pair = [], True, False
    for obj in ("cube", "cuboid"):
        for k in (0, 4):
            a, u = _explore(results, obj, "articulated", k), _explore(results, obj, "unarticulated", k)
            if a and u:
                any_pair = True
                p = _u_greater(_per_seed(a, "p_max"), _per_seed(u, "p_max"))
                ok &= p < alpha
                parts.append(f"{obj} K={k}: {_ci(a, 'p_max')} vs {_ci(u, 'p_max')} (p {p:.2g})")
    if any_pair:
        add(
            "C4 the articulated hand beats the unarticulated one below 5 landmarks",
            "Fig. 3",
            "; ".join(parts),
            "",
            "",
            ok,
            "",
        )
    for mode in MODES:
        s = results.get(f"reach-cube-{mode}-k0")
        if s:
            f = s["final_median_attempts"]
            holds = s["mann_whitney_p"] < alpha
            why = ""
            if mode == "paper" and not holds:
                why = (
                    "With the paper's rates (actor 1e-5, critic 1e-4) the critic settles near -20 and the "
                    "actor's logits stay small, so softmax(z * g) stays near the generator's prior and the "
                    "median epoch runs to the 100-attempt cap; the printed policy read literally caps every "
                    "action below e / (e + 9) = 0.23 (MODEL.md section 7)."
                )
            add(
                f"C6 the goal-oriented model beats the random walk with memory ({mode} mode)",
                "Fig. 6: 12.5 against 13.5 attempts, U test p < 0.01",
                f"final median attempts {f['model']:.2f} vs baseline {f['baseline']:.2f} (optimum {f['optimum']}); "
                f"one-sided U p {s['mann_whitney_p']:.2g}",
                "",
                f"optimum {f['optimum']}",
                holds,
                why,
            )
    for mode in MODES:
        pairs = []
        for k in (0, 4, 12, 24):
            s = results.get(f"reach-cube-{mode}-k{k}")
            if s:
                pairs += [(k, v) for v in s["per_seed_mean_stage2_attempts"]]
        if pairs:
            rho, p = _spearman(pairs)
            add(
                f"C7 goal-oriented learning improves with landmarks ({mode} mode)",
                "Fig. 7: fewer attempts with more landmarks",
                f"mean stage-2 attempts per seed against landmarks: Spearman rho {rho:+.2f} (p {p:.2g})",
                "",
                "",
                rho < 0 and p < alpha,
                ""
                if rho < 0 and p < alpha
                else "In paper mode every epoch runs to the cap whatever the landmarks."
                if mode == "paper"
                else "",
            )
    return out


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


def _save(fig, ax, path: Path) -> Path:
    import matplotlib.pyplot as plt

    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def figures(results: dict, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from learning.plots import landmark_figure

    paths = []
    explores = [s for name, s in sorted(results.items()) if name.startswith("explore-")]
    if explores:
        paths.append(landmark_figure(explores, out / "figures_3_4.png"))
    reach = {name: s for name, s in results.items() if name.startswith("reach-")}
    if reach:
        fig, ax = plt.subplots(figsize=(8, 5))
        for mode, colour in zip(MODES, ("tab:blue", "tab:green"), strict=True):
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
        paths.append(_save(fig, ax, out / "figure_6.png"))
        fig, ax = plt.subplots(figsize=(7, 4.5))
        baseline: dict[int, float] = {}
        for mode, colour in zip(MODES, ("tab:blue", "tab:green"), strict=True):
            ks = sorted(int(s["config"]["landmarks"]) for s in reach.values() if s["config"]["mode"] == mode)
            if not ks:
                continue
            finals = [reach[f"reach-cube-{mode}-k{k}"]["final_median_attempts"] for k in ks]
            ax.plot(ks, [f["model"] for f in finals], "o-", color=colour, label=f"model, {mode} mode")
            baseline.update({k: f["baseline"] for k, f in zip(ks, finals, strict=True)})
        ks = sorted(baseline)
        ax.plot(ks, [baseline[k] for k in ks], "s--", color="tab:orange", label="random walk with memory")
        ax.set(xlabel="landmarks", ylabel="final median attempts per epoch", title="Figure 7: cube", ylim=(0, 105))
        paths.append(_save(fig, ax, out / "figure_7.png"))
    return paths


def report(results: dict, sweep: SweepResult, scale: Scale, out: Path, wall_s: float, backend: str) -> Path:
    rows = claims(results)
    lines = [
        "# Reproduction of Yan, Mills & Knott (2021)",
        "",
        f"{scale.seeds} seeds; exploration {scale.steps} steps plus {scale.heldout} held-out; goal-oriented "
        f"learning {scale.epochs} epochs. Sweep of {len(results) + len(sweep.failed)} runs on `{backend}`, "
        f"wall time {wall_s / 60:.1f} min ({len(sweep.resumed)} runs read back from an earlier, interrupted sweep).",
        "",
        "Worlds: the articulated hand on `table` (the physics-checked table: every outcome measured by MuJoCo); "
        "the palm-only hand on `reference` (it has no physical model). Figures are held-out means with 95 % CIs "
        "over seeds; chance is a uniform guess; the ceiling is the symmetry ceiling (MODEL.md section 6).",
        "",
        "## Claims",
        "",
        "| claim | paper | ours | chance | ceiling | holds | why not |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in rows:
        verdict = "yes" if c["holds"] else "**no**"
        why = (c["why"] or "no measured cause yet; the figures give the values") if not c["holds"] else ""
        lines.append(
            f"| {c['claim']} | {c['paper']} | {c['ours']} | {c['chance']} | {c['ceiling']} | {verdict} | {why} |"
        )
    if sweep.failed:
        lines += ["", "## Failed runs", ""] + [f"- `{n}`: {e}" for n, e in sorted(sweep.failed.items())]
    lines += ["", "## Figures", ""]
    for name in ("figures_3_4.png", "figure_6.png", "figure_7.png"):
        if (out / name).exists():
            lines.append(f"![{name}]({name})")
    lines += ["", "## Runs", "", "| run | world | figure | wall s |", "|---|---|---|---|"]
    for name, s in sorted(results.items()):
        cfg = s["config"]
        if cfg["kind"] == "explore":
            fig = f"held-out P_max {_ci(s, 'p_max')}, D {_ci(s, 'd_geodesic')}"
        else:
            f = s["final_median_attempts"]
            fig = f"final median attempts {f['model']:.2f} vs {f['baseline']:.2f}, U p {s['mann_whitney_p']:.2g}"
        lines.append(f"| {name} | {cfg['world']} | {fig} | {s['wall_s']:.0f} |")
    path = out / "REPORT.md"
    path.write_text("\n".join(lines) + "\n")
    return path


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
    figures(sweep.results, out)
    path = report(sweep.results, sweep, scale, out, time.perf_counter() - started, backend)
    (out / "claims.json").write_text(json.dumps(claims(sweep.results), indent=2) + "\n")
    return path, sweep


def total_cost(runs: list[Run]) -> float:
    return float(math.fsum(r.cost for r in runs))
