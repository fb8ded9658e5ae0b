"""Pose invariance (issue 9): train with the object at one pose, evaluate held-out at another.

Four ``haptics explore`` runs on the MuJoCo world (cube, 12 landmarks, the Hopfield learner,
whose held-out P_max is well above chance there, so that a change would show): x(t) as the hand
feels it (``--frame object``) and the control that adds the palm's world-frame position
(``--frame world``), each held out at the training pose and at a second random pose. Writes
OUT/<run>.json, OUT/pose.md and prints the table: held-out P_max and D_geodesic, with their
seed-to-seed spread and the change between the two held-out poses.

    python scripts/pose_invariance.py [OUT] [--seeds 12] [--steps 2000] [--heldout 1000]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def run(out: Path, frame: str, heldout_pose: str, args) -> dict:
    path = out / f"{frame}-{heldout_pose}.json"
    if not path.exists():
        command = [sys.executable, "-m", "haptics.cli", "explore", "--world", "mujoco", "--landmarks", "12"]
        command += ["--learner", args.learner]
        command += ["--seeds", str(args.seeds), "--steps", str(args.steps), "--heldout-steps", str(args.heldout)]
        command += ["--object-pose", "random", "--heldout-pose", heldout_pose, "--frame", frame]
        command += ["--quiet", "--out", str(path)]
        subprocess.run(command, check=True, cwd=ROOT, env={**os.environ, "MUJOCO_GL": "disable"})
    return json.loads(path.read_text())


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="?", type=Path, default=Path("runs/pose"))
    p.add_argument("--seeds", type=int, default=12)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--heldout", type=int, default=1000)
    p.add_argument("--learner", default="hopfield", choices=("msom", "hopfield"))
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    lines = [
        "| x(t) | held-out pose | P_max held-out (sd over seeds) | D_geodesic held-out (sd) | P_max online |",
        "|---|---|---|---|---|",
    ]
    figures = {}
    for frame in ("object", "world"):
        for pose in ("same", "random"):
            s = run(args.out, frame, pose, args)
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
    (args.out / "pose.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
