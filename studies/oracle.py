"""What the clone HMM would score if its EM found the world's true structure: a diagnostic.

The capacity protocol unchanged (exploration with the generator's actions, 10 000 steps, the
hit map counted online, 1 000 steps held out from a fresh start), with one change: at each of
the clone HMM's fits, its EM is replaced by the world's true automaton, read from the world's
hidden state: one clone per hand state, the transitions counted on the sequence so far. The
filter, the naming of clones after units and the metrics are the learner's own. It reads what
no learner may read; it says how much of the gap to the symmetry ceiling is left to structure
learning, and how much the protocol itself (a hit map counted while the model changes, a fresh
start to localise from) costs. ``scripts/clone_oracle.py`` runs it.
"""

from __future__ import annotations

import numpy as np

from haptics.worlds import WorldSpec
from learning.explore import ExploreConfig
from learning.learners import CloneConfig, CloneHMM
from learning.learners.clone import CloneModel, name_clones
from studies.pipeline import run_explore
from studies.reproduce import world_of
from studies.specs import ExploreSpec
from studies.structure import NotesHiddenStates

COUNTS = {"cube": (4, 12, "all"), "cuboid": (0, 4, 12, "all")}
"""The capacity table's landmark counts (on the bare cube the ceiling is chance: nothing to find)."""
GRID = [(obj, hand, n) for obj, counts in COUNTS.items() for hand in ("articulated", "unarticulated") for n in counts]
CLONES = 400
"""The clone HMM's size in the capacity study."""


class TrueStructure(NotesHiddenStates, CloneHMM):
    """The clone HMM with each fit replaced by the true automaton of ``world``."""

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
        model = CloneModel(start=start, T=T, prior=np.bincount(z, minlength=m).astype(np.float64), unit=np.arange(m))
        model.unit = name_clones(z, np.array(self.winners[b]), m, self.config.units)
        self.models[b] = model
        self.fits[b] += 1


def run(obj: str, hand: str, landmarks, seeds: int, steps: int, heldout: int) -> dict:
    """The true structure's held-out figures on one condition of the capacity study."""
    world = WorldSpec(object=obj, hand=hand, world=world_of(hand), landmarks=landmarks)
    config = ExploreConfig(steps=steps, heldout_steps=heldout, learner=CloneConfig(units=CLONES))
    spec = ExploreSpec(world, tuple(range(seeds)), config)

    def true_structure(world, rngs):
        return TrueStructure(world, config.learner, world.input_size, len(world.action_names), rngs)

    outcome = run_explore(spec, learner=true_structure)
    p = np.array([f.p_max for f in outcome.result.held_out])
    ceiling = np.array([f.ceiling.p_max for f in outcome.result.held_out])
    fraction = p / ceiling
    return {"object": obj, "hand": hand, "landmarks": outcome.summary["config"]["landmarks"], "p_max": p.mean(),
            "fraction": fraction.mean(), "fraction_sd": fraction.std(ddof=1), "seeds": seeds}  # fmt: skip
