"""Surface following by touch alone: what the sensing-only controller does on curved objects.

On each object (default: the sphere of radius 2 cells, and the scanned bunny of the mesh
corpus, concave between its ears, legs and body) a batch of hands is put down at random
patches and takes uniformly random actions. Reported per object:

- the shares of actions allowed, blocked and refused for lost contact (all actions, and the
  translations alone);
- the palm's normal force (its touch sensor): along the slides (the share of physics steps in
  touch, and the mean and spread while touching) and at rest after each allowed action;
- how often an allowed translation ends within 0.2 cell of one cell along the surface: the
  observer follows the palm (its position sensor) and measures the path its feet on the
  object's mesh trace, a mesh the controller never reads.

``--figure OUT.png`` draws the palm's normal force and its tilt against the true surface under
it along one slide over the sphere and one off the top edge of a 3x2x2 box mesh (the one
controller: compliant on the sphere, whose curve the skin felt when the hand was put down; stiff
on the box's flat faces, as on a box).
Usage:
    python scripts/surface_following.py [--objects sphere bunny PATH...] [--steps 100] [--batch 8]
        [--seed 0] [--json OUT] [--figure OUT.png]
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

os.environ.setdefault("MUJOCO_GL", "disable")

from haptics.objects import parse_object
from haptics.objects.patches import PatchedMesh
from haptics.physics import PhysicsConfig
from haptics.physics.surface import SurfaceHands
from haptics.physics.touch import TRANSLATIONS
from haptics.rules import actions as act

PATH_EVERY = 5
"""Physics steps between the palm positions whose feet trace a slide's path."""


def sphere() -> PatchedMesh:
    return PatchedMesh(trimesh.creation.icosphere(subdivisions=4, radius=2.0), "sphere")


def bunny() -> PatchedMesh | None:
    from studies.corpus import entries, fetch

    found = fetch(entries(["bunny"]))["bunny"]
    return parse_object(str(found)) if isinstance(found, Path) else None


def surface_path(hands: SurfaceHands, positions: np.ndarray) -> float:
    """Length, in cells, of the path the feet of the palm's positions ``[t, 3]`` (world frame,
    metres) trace on the object's surface, for observers (the controller never reads the mesh)."""
    points = hands.placement.to_object(positions[::PATH_EVERY])
    feet = hands.foot(points)[0]
    return float(np.linalg.norm(np.diff(feet, axis=0), axis=1).sum() / hands.cell)


def measure(
    name: str, obj: PatchedMesh, steps: int, batch: int, seed: int, config: PhysicsConfig | None = None
) -> dict:
    hands = SurfaceHands(obj, [[] for _ in range(batch)], config)
    cell = hands.cell
    rng = np.random.default_rng(seed)
    patches = rng.choice(obj.n_locations, size=batch, replace=obj.n_locations < batch)
    placed = [hands.pose_at(obj.centres[p] * cell, rng.uniform(0, 2 * np.pi)) for p in patches]
    hands.place_poses(placed, range(batch))
    touch = hands._s["palm_touch"].start
    where = hands._s["palm_pos"]
    n_read = max(1, round(hands.config.motion.read_time / hands.config.scene.timestep))
    counts = {k: {"allowed": 0, "blocked": 0, "lost_contact": 0, "fault": 0} for k in ("all", "translations")}
    slides, rest, hops = [], [], []
    for _ in range(steps):
        actions = rng.integers(len(act.ARTICULATED), size=batch)
        outs = hands.act(actions)
        rows, sensors = hands.readings
        for i, b in enumerate(rows):
            out = outs[b]
            sliding = actions[b] in TRANSLATIONS
            for k in ["all"] + (["translations"] if sliding else []):
                counts[k]["allowed" if out.allowed else out.reason] += 1
            if out.allowed:
                rest.append(float(sensors[i, -n_read:, touch].mean()))
                if sliding:
                    slides.append(sensors[i, :, touch])
                    hops.append(surface_path(hands, sensors[i, :, where]))
    along = np.concatenate(slides) if slides else np.zeros(0)
    touching = along[along > hands.config.motion.touch_threshold]
    hops, rest = np.array(hops), np.array(rest)
    return {
        "object": name,
        "hands": batch,
        "steps": steps,
        "shares": {k: {r: v / max(1, sum(c.values())) for r, v in c.items()} for k, c in counts.items()},
        "actions": {k: sum(c.values()) for k, c in counts.items()},
        "slide_force": {
            "steps_in_touch": float(len(touching) / max(1, len(along))),
            "mean_N": float(touching.mean()) if len(touching) else None,
            "std_N": float(touching.std()) if len(touching) else None,
            "p5_p95_N": np.percentile(touching, [5, 95]).round(3).tolist() if len(touching) else None,
        },
        "rest_force": {
            "mean_N": float(rest.mean()) if len(rest) else None,
            "std_N": float(rest.std()) if len(rest) else None,
            "p5_p95_N": np.percentile(rest, [5, 95]).round(3).tolist() if len(rest) else None,
        },
        "translation_cells": {
            "n": len(hops),
            "within_0.2_of_one": float(np.mean(np.abs(hops - 1) <= 0.2)) if len(hops) else None,
            "median": float(np.median(hops)) if len(hops) else None,
            "p5_p95": np.percentile(hops, [5, 95]).round(3).tolist() if len(hops) else None,
        },
        "placements_refused": hands.stats.placements_refused,
    }


def box_mesh() -> PatchedMesh:
    """A 3x2x2 box as a mesh (so that the curved hand, not the box hand, works on it)."""
    box = trimesh.creation.box(extents=(3.0, 2.0, 2.0))
    box.apply_translation((1.5, 1.0, 1.0))
    return PatchedMesh(box, "box-3x2x2-mesh")


def one_slide(obj: PatchedMesh, start: np.ndarray, heading: float) -> dict:
    """One forward slide from ``start`` (cells, on the surface): per physics step, the palm's
    normal force and its tilt (degrees) against the true surface under its centre."""
    hands = SurfaceHands(obj, [[]], threads=1)
    hands.place_poses([hands.pose_at(np.asarray(start) * hands.cell, heading)], [0])
    (out,) = hands.act(np.array([act.FORWARD]))
    _, sensors = hands.readings
    s = hands._s
    pos, quat = sensors[0, :, s["palm_pos"]], sensors[0, :, s["palm_quat"]]
    _, normal, dist, _ = hands.foot(hands.placement.to_object(pos))
    pad = np.array([Rotation.from_quat(q, scalar_first=True).as_matrix()[:, 2] for q in quat])
    tilt = np.degrees(np.arccos(np.clip((pad * (normal @ hands.placement.rot.T)).sum(axis=1), -1, 1)))
    return {
        "time": np.arange(1, hands.n_steps + 1) * hands.config.scene.timestep,
        "force": sensors[0, :, s["palm_touch"]][:, 0],
        "tilt": np.where(dist < hands.cell, tilt, np.nan),
        "cuts": np.array(hands._cuts(0, act.FORWARD)) * hands.config.scene.timestep,  # the pieces it ran in
        "outcome": out.reason,
        "mode": "compliant" if hands._pressing[0] else "stiff",
    }


def figure(path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = [
        ("a slide over the sphere (radius 2 cells)", one_slide(sphere(), (2.0, 2.0, 4.0), 0.3)),
        ("a slide off the top edge of a 3x2x2 box mesh", one_slide(box_mesh(), (2.5, 1.0, 2.0), 0.0)),
    ]
    fig, axes = plt.subplots(2, 2, figsize=(10, 5.5), sharex=True)
    for col, (title, r) in enumerate(cases):
        for row, (key, label) in enumerate([("force", "palm normal force (N)"), ("tilt", "tilt to the surface (deg)")]):
            ax = axes[row, col]
            ax.plot(r["time"], r[key], lw=1.2)
            for t in r["cuts"]:
                ax.axvline(t, color="0.8", lw=0.8, zorder=0)
            ax.set_ylabel(label)
            if row == 0:
                ax.set_title(f"{title}: {r['mode']}, {r['outcome']}", fontsize=10)
            else:
                ax.set_xlabel("time in the action (s); grey: the controller reads its skin")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"figure: {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", nargs="*", default=["sphere", "bunny"], help="sphere, bunny or mesh paths")
    parser.add_argument("--steps", type=int, default=100, help="actions per hand")
    parser.add_argument("--batch", type=int, default=8, help="hands per object")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="write the figures here")
    parser.add_argument("--figure", type=Path, help="draw force and tilt along two slides here (PNG)")
    args = parser.parse_args()
    if args.figure:
        figure(args.figure)
    results = []
    for name in args.objects:
        obj = sphere() if name == "sphere" else bunny() if name == "bunny" else parse_object(name)
        if obj is None:
            print(f"surface_following: no {name}; skipped")
            continue
        r = measure(name, obj, args.steps, args.batch, args.seed)
        results.append(r)
        t, a = r["shares"]["translations"], r["shares"]["all"]
        f, h = r["slide_force"], r["translation_cells"]
        print(f"{name}: {r['actions']['all']} actions, {r['actions']['translations']} translations")
        for label, share in (("all", a), ("translations", t)):
            rates = "  ".join(f"{k.replace('_', ' ')} {share[k]:.3f}" for k in ("allowed", "blocked", "lost_contact"))
            print(f"  {label + ':':14s}{rates}")
        print(
            f"  slide force: in touch {f['steps_in_touch']:.2f} of the steps; mean {f['mean_N']:.3f} N, "
            f"sd {f['std_N']:.3f} N, 5-95 % {f['p5_p95_N']}"
        )
        g = r["rest_force"]
        rest = f"mean {g['mean_N']:.3f} N, sd {g['std_N']:.3f} N, 5-95 % {g['p5_p95_N']}"
        print(f"  at rest after an allowed action: {rest}")
        within = h["within_0.2_of_one"]
        print(f"  translations within 0.2 cell of one cell along the surface: {within:.3f} (median {h['median']:.3f})")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
