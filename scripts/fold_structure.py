"""The folding learner's structure against the world's (issue 19): per object, hand, landmark count
and seed, the exploration protocol of the capacity study (10 000 steps, 1 000 held out, the
generator's actions, the reference rules), with its held-out P_max as a fraction of the symmetry
ceiling beside the states the learner found at its last fit, the world's states and minimal
quotient classes, and the purity of the learned states (the share of steps whose learned state's
most common quotient class is their own). An observer reads the world's hidden state for this; the
learner never does. Prints a Markdown table (one row per condition, seeds summed up), writes a
JSON line per seed with ``--out``, with ``--figure`` a confusion of learned states against
quotient classes for each condition's first seed, and with ``--graph`` the learned graph beside
the quotient's for the same runs.

    python scripts/fold_structure.py [--conditions cube:articulated:4 ...] [--seeds 5] [--out FILE]
        [--figure PNG] [--graph PNG]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from haptics.objects import draw_landmarks, parse_object
from haptics.worlds import reference_world
from learning.explore import ExploreConfig, explore
from learning.learners.fold import FoldConfig, FoldLearner
from studies.figures import confusion_figure, graph_figure
from studies.structure import NotesHiddenStates, minimal_quotient, structure_of

DEFAULT = ["cube:articulated:4", "cuboid:articulated:4", "cube:unarticulated:4"]


class Watched(NotesHiddenStates, FoldLearner):
    """The folding learner, with an observer noting each step's hidden state."""


def condition(obj: str, hand: str, landmarks: str, seeds: list[int], steps: int, heldout: int) -> list[dict]:
    box = parse_object(obj)
    count = box.n_locations if landmarks == "all" else int(landmarks)
    config = ExploreConfig(steps=steps, heldout_steps=heldout, learner=FoldConfig())
    learners = {}

    def make(rngs):
        return reference_world(box, hand, [draw_landmarks(box.n_locations, count, r) for r in rngs])

    def build(w, rngs):
        learners["it"] = Watched(w, config.learner, w.input_size, len(w.action_names), rngs)
        return learners["it"]

    start = time.time()
    result = explore(make, seeds, config, learner=build)
    learner, rows = learners["it"], []
    for b, seed in enumerate(seeds):
        world = structure_of(learner.world.automaton(), b)
        classes = minimal_quotient(world)
        labels = learner.learned[b]
        true = classes[np.array(learner.true[b])[: len(labels)]]
        purity = sum(np.bincount(true[labels == c]).max() for c in np.unique(labels)) / len(true)
        held = result.held_out[b]
        rows.append(
            {
                "object": obj,
                "hand": hand,
                "landmarks": landmarks,
                "seed": seed,
                "fraction": held.p_max / held.ceiling.p_max,
                "p_max": held.p_max,
                "ceiling": held.ceiling.p_max,
                "learned": len(np.unique(labels)),
                "states": int(world.n_states),
                "quotient": len(np.unique(classes)),
                "purity": float(purity),
                "exact": bool(
                    len(np.unique(labels))
                    == len(np.unique(true))
                    == np.unique(np.stack([labels, true]), axis=1).shape[1]
                ),
                "wall_s": (time.time() - start) / len(seeds),
                "labels": labels,
                "true": true,
                "starts": np.array(learner.starts[b][: len(labels)]),
            }
        )
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--conditions", nargs="+", default=DEFAULT, help="OBJECT:HAND:LANDMARKS (default: %(default)s)")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--steps", type=int, default=10_000)
    p.add_argument("--heldout", type=int, default=1_000)
    p.add_argument("--out", type=Path, help="append one JSON line per seed here")
    p.add_argument("--figure", type=Path, help="draw the first seed's confusion of each condition here (PNG)")
    p.add_argument("--graph", type=Path, help="draw the first seed's learned and quotient graphs here (PNG)")
    args = p.parse_args(argv)
    print("| object | hand | landmarks | seeds | held-out / ceiling | learned states | quotient | purity | exact |")
    print("|---|---|---|---|---|---|---|---|---|")
    panels, graphs = [], []
    for spec in args.conditions:
        obj, hand, landmarks = spec.split(":")
        rows = condition(obj, hand, landmarks, list(range(args.seeds)), args.steps, args.heldout)
        first = rows[0]
        title = f"{obj}, {hand}, {landmarks} landmarks, seed {first['seed']}"
        panels.append((title, first["labels"], first["true"]))
        graphs.append((title, first["labels"], first["true"], first["starts"]))
        if args.out:
            with args.out.open("a") as f:
                kept = ({k: v for k, v in r.items() if k not in ("labels", "true", "starts")} for r in rows)
                f.writelines(json.dumps(r) + "\n" for r in kept)
        frac = np.array([r["fraction"] for r in rows])
        learned, sd = [r["learned"] for r in rows], frac.std(ddof=min(1, len(frac) - 1))
        print(f"| {obj} | {hand} | {landmarks} | {len(rows)} | {frac.mean():.3f} (sd {sd:.3f}) | "
              f"{min(learned)}-{max(learned)} | {rows[0]['quotient']} | {np.mean([r['purity'] for r in rows]):.3f} | "
              f"{sum(r['exact'] for r in rows)} / {len(rows)} |", flush=True)  # fmt: skip
    if args.figure:
        print(f"figure: {confusion_figure(panels, args.figure)}")
    if args.graph:
        print(f"graph: {graph_figure(graphs, args.graph)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
