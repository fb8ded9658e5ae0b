"""Pose invariance: train with the object at one pose, evaluate held-out at the same pose or
at another (``scripts/pose_invariance.py`` runs it).

Four explorations on the MuJoCo world (cube, 12 landmarks, the Hopfield learner, whose held-out
P_max is well above chance there, so that a change would show): x(t) as the hand feels it
(``frame="object"``) and the control that adds the palm's world-frame position
(``frame="world"``), each held out at the training pose and at a second random pose. The
training pose is drawn from ``[0, 1]``, the held-out one from ``[0, 2]``, as ``haptics explore
--object-pose random --heldout-pose random`` draws them for seed 0.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from haptics.files import atomic_write
from haptics.worlds import WorldSpec
from learning.explore import ExploreConfig
from learning.learners import learner_config
from studies.pipeline import run_explore
from studies.specs import ExploreSpec, read_pose

LANDMARKS = 12


def spec(frame: str, heldout_pose: str, seeds: int, steps: int, heldout: int, learner: str) -> ExploreSpec:
    """One of the four runs: ``frame`` ``object`` or ``world``, held out at ``same`` or ``random``."""
    world = WorldSpec(world="mujoco", landmarks=LANDMARKS, placement=read_pose("random", 0, 1), frame=frame)
    config = ExploreConfig(steps=steps, heldout_steps=heldout, learner=learner_config(learner))
    return ExploreSpec(world, tuple(range(seeds)), config, heldout_placement=read_pose(heldout_pose, 0, 2))


def run(out: Path, seeds: int = 12, steps: int = 2000, heldout: int = 1000, learner: str = "hopfield") -> str:
    """Run the four explorations (each read back from ``out`` if done before) and write
    ``out/pose.md``: held-out P_max and D_geodesic with their seed-to-seed spread, and the
    change between the two held-out poses. Returns the table."""
    lines = [
        "| x(t) | held-out pose | P_max held-out (sd over seeds) | D_geodesic held-out (sd) | P_max online |",
        "|---|---|---|---|---|",
    ]
    figures = {}
    for frame in ("object", "world"):
        for pose in ("same", "random"):
            path = out / f"{frame}-{pose}.json"
            if not path.exists():
                summary = run_explore(spec(frame, pose, seeds, steps, heldout, learner)).summary
                atomic_write(path, json.dumps(summary, indent=2) + "\n")
            s = json.loads(path.read_text())
            held = s["held_out"]
            pm, dg = np.array(held["p_max"]["per_seed"]), np.array(held["d_geodesic"]["per_seed"])
            figures[frame, pose] = (pm, dg)
            where = "the training pose" if pose == "same" else s["config"]["heldout_pose"]
            lines.append(
                f"| {frame} | {where} | {pm.mean():.3f} ({pm.std(ddof=1):.3f}) | {dg.mean():.3f} ({dg.std(ddof=1):.3f})"
                f" | {s['p_max']['mean']:.3f} |"
            )
    lines.append("")
    for frame in ("object", "world"):
        (pa, da), (pb, db) = figures[frame, "same"], figures[frame, "random"]
        lines.append(
            f"{frame}: moving the object changes held-out P_max by {pb.mean() - pa.mean():+.3f} "
            f"(seed-to-seed sd {pa.std(ddof=1):.3f}) and D_geodesic by {db.mean() - da.mean():+.3f} "
            f"(sd {da.std(ddof=1):.3f}); per seed, P_max identical in {(pa == pb).sum()} of {len(pa)} seeds"
        )
    text = "\n".join(lines)
    atomic_write(out / "pose.md", text + "\n")
    return text
