"""The world's true structure (issue 19): per object, hand and landmark count, the states a
learner would have to find (the minimal quotient of the world's automaton, against the orbits
of the object's symmetry group) and how often the last k steps felt fix where the hand is
(``studies.structure``). Landmarks drawn as a run of seed 0 draws them; a walk of uniformly
random allowed actions on the reference rules. Prints a Markdown table.

    python scripts/structure.py [--objects cube cuboid 3x3x3 L] [--steps 6000] [--out FILE]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from haptics.objects import draw_landmarks, parse_object
from haptics.rules.hands import HANDS
from haptics.worlds import reference_world
from studies.structure import localisation, minimal_quotient, structure_of

KS = (1, 2, 4, 8, 16, 32)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--objects", nargs="+", default=["cube", "cuboid", "3x3x3", "L"])
    p.add_argument("--steps", type=int, default=6000, help="steps of the walk that localisation is measured on")
    p.add_argument("--out", type=Path, help="also write the table here")
    args = p.parse_args(argv)
    head = "| object | hand | landmarks | states | feelings | quotient | symmetry orbits | " + " | ".join(
        f"k={k}" for k in KS
    )
    lines = [head + " |", "|---" * (7 + len(KS)) + "|"]
    for name in args.objects:
        obj = parse_object(name)
        for hand in HANDS:
            for count in (0, 4, 12, obj.n_locations):
                lm = draw_landmarks(obj.n_locations, count, np.random.default_rng(0))
                world = structure_of(reference_world(obj, hand, [lm]).automaton())
                classes = minimal_quotient(world)
                fixing = sum(all(obj.location_permutation(r)[x] == x for x in lm) for r in obj.rotations())
                shares = localisation(world, classes, KS, args.steps, np.random.default_rng(0))
                label = "all" if count == obj.n_locations else str(count)
                cells = [obj.name, hand, label, world.n_states, len(np.unique(world.symbol)), len(np.unique(classes))]
                cells.append(f"{world.n_states / fixing:g}")
                lines.append("| " + " | ".join(str(c) for c in cells + [f"{shares[k]:.3f}" for k in KS]) + " |")
                print(lines[-1], flush=True)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
