"""The paper's claims C1 to C7, each tested on the reproduction's runs with one test fixed
before the runs (docs/decisions.md), and ``REPORT.md``: each claim beside our figure, chance and
the symmetry ceiling, whether it holds, and the measured cause or the argument where it does not."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy import stats

from studies.sweep import SweepResult

MODES = ("paper", "improved")
"""The reach modes the reproduction runs."""


def _explore(results: dict, obj: str, hand: str, landmarks) -> dict | None:
    return results.get(f"explore-{obj}-{hand}-k{landmarks}")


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
            "window's uneven visits (docs/model.md section 6), so no learner can beat chance here.",
        )
    for claim, metric, sign in (
        ("C2 P_max rises with landmarks", "p_max", 1),
        ("C5 D_geodesic falls with landmarks", "d_geodesic", -1),
    ):
        parts, ok = [], True
        for obj in ("cube", "cuboid"):
            pairs = []
            for count in (0, 4, 12, "all"):
                s = _explore(results, obj, "articulated", count)
                if s:
                    pairs += [(s["config"]["landmarks"], v) for v in _per_seed(s, metric)]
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
        for count in (0, 4):
            a, u = _explore(results, obj, "articulated", count), _explore(results, obj, "unarticulated", count)
            if a and u:
                any_pair = True
                p = _u_greater(_per_seed(a, "p_max"), _per_seed(u, "p_max"))
                ok &= p < alpha
                parts.append(f"{obj} K={count}: {_ci(a, 'p_max')} vs {_ci(u, 'p_max')} (p {p:.2g})")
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
                    "action below e / (e + 9) = 0.23 (docs/model.md section 7)."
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
        for count in (0, 4, 12, 24):
            s = results.get(f"reach-cube-{mode}-k{count}")
            if s:
                pairs += [(count, v) for v in s["per_seed_mean_stage2_attempts"]]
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


def report(results: dict, sweep: SweepResult, scale, out: Path, wall_s: float, backend: str) -> Path:
    """``REPORT.md``: the claims table, failed runs, the figures and every run's figure."""
    rows = claims(results)
    lines = [
        "# Reproduction of Yan, Mills & Knott (2021)",
        "",
        f"{scale.seeds} seeds; exploration {scale.steps} steps plus {scale.heldout} held-out; goal-oriented "
        f"learning {scale.epochs} epochs. Sweep of {len(results) + len(sweep.failed)} runs on `{backend}`, "
        f"wall time {wall_s / 60:.1f} min ({len(sweep.resumed)} runs read back from an earlier, interrupted sweep).",
        "",
        "Worlds: both hands on `table` (each hand's physics-checked table: every outcome measured by MuJoCo, the "
        "palm-only hand with its edge-rolling reflex). Figures are held-out means with 95 % CIs over seeds; chance "
        "is a uniform guess; the ceiling is the symmetry ceiling (docs/model.md section 6).",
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
