"""What the clone HMM would score if its EM found the world's true structure (issue 9).

The capacity protocol unchanged (exploration with the generator's actions, 10 000 steps, the
hit map counted online, 1 000 steps held out from a fresh start), with one change: at each of
the clone HMM's fits, its EM is replaced by the reference world's true automaton, read from
the world's hidden state: one clone per hand state, the transitions counted on the sequence
so far. The filter, the naming of clones after units and the metrics are the learner's own.
This is a diagnostic, not a learner: it reads what no learner may read. It says how much of
the gap to the symmetry ceiling is left to structure learning, and how much the protocol
itself (a hit map counted while the model changes, a fresh start to localise from) costs.

    python scripts/clone_oracle.py [OUT] [--seeds 30] [--steps 10000]
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from haptics.box import parse_object
from haptics.reproduce import world_of
from haptics.worlds import world_factory
from learning.clone import CloneConfig, CloneHMM, _Model, name_clones
from learning.explore import ExploreConfig, explore

explore_module = importlib.import_module("learning.explore")

COUNTS = {"cube": (4, 12, "all"), "cuboid": (0, 4, 12, "all")}
"""The capacity table's landmark counts (on the bare cube the ceiling is chance: nothing to find)."""
GRID = [(obj, hand, k) for obj, counts in COUNTS.items() for hand in ("articulated", "unarticulated") for k in counts]


class TrueStructure(CloneHMM):
    """The clone HMM with each fit replaced by the true automaton of ``world``."""

    def __init__(self, world, *args):
        super().__init__(*args)
        self.world = world
        self.true: list[list[int]] = [[] for _ in range(self.batch_size)]

    def step(self, x, active=None):
        if self.learning:
            rows = np.ones(self.batch_size, bool) if active is None else np.asarray(active, bool)
            for b in np.flatnonzero(rows):
                self.true[b].append(int(self.world.state[b]))
        return super().step(x, active)

    def _refit(self, b: int) -> None:
        a = np.array(self.events[b], dtype=np.int64)
        s = np.array(self.felt[b], dtype=np.int64)
        q = np.array(self.true[b], dtype=np.int64)
        n_symbols = len(self.symbols[b])
        members = [np.unique(q[s == sym]) for sym in range(n_symbols)]
        start = np.concatenate(([0], np.cumsum([max(1, len(m)) for m in members])))
        clone = {(sym, int(state)): int(start[sym]) + i for sym, m in enumerate(members) for i, state in enumerate(m)}
        z = np.array([clone[(int(sym), int(state))] for sym, state in zip(s, q, strict=True)])
        m = int(start[-1])
        T = np.zeros((self.n_events + 1, m, m))
        np.add.at(T, (a[1:], z[:-1], z[1:]), 1.0)
        rows = T.sum(axis=2, keepdims=True)
        np.divide(T, rows, out=T, where=rows > 0)
        model = _Model(start=start, T=T, prior=np.bincount(z, minlength=m).astype(np.float64), unit=np.arange(m))
        model.unit = name_clones(z, np.array(self.winners[b]), m, self.config.units)
        self.models[b] = model
        self.fits[b] += 1


def run(obj: str, hand: str, k, seeds: int, steps: int, heldout: int) -> dict:
    box = parse_object(obj)
    k = box.n_locations if k == "all" else int(k)
    worlds = []

    def make_world(rngs):
        worlds.append(world_factory(box, hand, world_of(hand), k)(rngs))
        return worlds[-1]

    def make_learner(name, msom, hopfield, input_size, n_events, rngs, clone=None):
        return TrueStructure(worlds[-1], clone, input_size, n_events, rngs)

    config = ExploreConfig(
        steps=steps, heldout_steps=heldout, learner="clone", clone=CloneConfig(units=400)
    )  # fmt: skip
    real, explore_module.make_learner = explore_module.make_learner, make_learner
    try:
        result = explore(make_world, list(range(seeds)), config)
    finally:
        explore_module.make_learner = real
    p = np.array([f.p_max for f in result.held_out])
    ceiling = np.array([f.ceiling.p_max for f in result.held_out])
    return {"object": obj, "hand": hand, "k": k, "p_max": p.mean(), "fraction": (p / ceiling).mean(),
            "fraction_sd": (p / ceiling).std(ddof=1), "seeds": seeds}  # fmt: skip


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="?", type=Path, default=Path("runs/capacity/oracle.md"))
    p.add_argument("--seeds", type=int, default=30)
    p.add_argument("--steps", type=int, default=10_000)
    p.add_argument("--heldout", type=int, default=1_000)
    args = p.parse_args(argv)
    lines = ["| object | hand | landmarks | P_max held-out | fraction of ceiling (sd) | seeds |", "|---" * 6 + "|"]
    for obj, hand, k in tqdm(GRID, desc="true structure", unit="run"):
        r = run(obj, hand, k, args.seeds, args.steps, args.heldout)
        lines.append(
            f"| {r['object']} | {r['hand']} | {r['k']} | {r['p_max']:.3f} | "
            f"{r['fraction']:.3f} ({r['fraction_sd']:.3f}) | {r['seeds']} |"
        )
        tqdm.write(lines[-1])
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
