"""The capacity study: its plan, its rows from hand-made summaries, its table and figure."""

import numpy as np

from studies.capacity import CLONE_SIDE, plan, rows_of, table
from studies.figures import capacity_figure


def test_the_folding_learner_runs_wherever_the_clone_hmm_does():
    runs = plan(30, 10_000, 1_000)
    clone = {r.name.replace("-clone-", "-") for r in runs if r.params["learner"] == "clone"}
    fold = {r.name.replace("-fold-", "-") for r in runs if r.params["learner"] == "fold"}
    assert clone == fold and len(fold) == 14  # cube 4, 12, all; cuboid 0, 4, 12, all; both hands
    only = plan(10, 10_000, 1_000, learners=("fold",))
    assert {r.params["learner"] for r in only} == {"fold"} and all(r.params["seeds"] == list(range(10)) for r in only)


def summary(per_seed, ceiling, learner="fold"):
    return {
        "config": {
            "object": "2x2x2",
            "hand": "articulated",
            "learner": {"name": learner, "units": CLONE_SIDE**2},
            "landmarks": 4,
            "locations": 24,
        },
        "held_out": {
            "p_max": {"per_seed": per_seed},
            "ceiling": {"p_max": {"per_seed": ceiling}},
            "d_geodesic": {"mean": 0.5},
        },
        "chance": {"p_max": 1 / 24},
    }


def test_rows_are_each_seeds_fraction_of_its_own_ceiling_and_the_table_names_the_seeds(tmp_path):
    (row,) = rows_of({"cube-articulated-fold-n20-k4": summary([0.5, 0.9, 0.3], [1.0, 1.0, 0.5])})
    assert row["fraction"] == np.mean([0.5, 0.9, 0.6]) and row["seeds"] == 3 and row["units"] == 400
    assert row["fraction_sd"] == np.std([0.5, 0.9, 0.6], ddof=1)
    lines = table([row]).splitlines()
    assert lines[0].split("|")[6].strip() == "seeds"
    assert lines[2].split("|")[1:7] == [" 2x2x2 ", " articulated ", " fold ", " 400 ", " 4 ", " 3 "]
    clone = rows_of({"c": summary([0.4, 0.4], [1.0, 1.0], "clone")})
    assert capacity_figure([row, *clone], tmp_path / "c.png", CLONE_SIDE**2).stat().st_size > 10_000
