"""Every script runs as a user would run it (as `__main__`, with its arguments: the `script`
fixture), on a tiny budget, and says what it measured."""

import json

import numpy as np
import pytest

from haptics.worlds import WorldFactory, WorldSpec
from learning.explore import ExploreConfig, explore
from learning.learners.clone import CloneConfig
from studies import oracle
from studies.reproduce import world_of


@pytest.mark.parametrize(
    ("name", "args", "needle"),
    [
        ("bench_explore.py", ["--steps", "40", "--batch", "3"], "ratio batched / single"),
        ("bench_dead_ends.py", ["--steps", "30", "--seeds", "2", "--repeats", "1"], "(the same walks: True)"),
        pytest.param(
            "bench_physics.py",
            ["--actions", "30", "--batch", "1", "3", "--repeats", "1", "--objects", "L"],
            "ratio box geoms / before",
            marks=pytest.mark.mujoco,
        ),
        pytest.param(
            "bench_physics.py",
            ["--actions", "12", "--batch", "1", "3", "--hand", "unarticulated", "--repeats", "1"],
            "final physics states equal to the bit: True",
            marks=pytest.mark.mujoco,
        ),
        pytest.param(
            "bench_mesh.py",
            ["--actions", "3", "--batch", "1", "--repeats", "1", "--corpus"],
            "now / before",
            marks=pytest.mark.mujoco,
        ),
        (
            "bench_reach.py",
            ["--seeds", "3", "--epochs", "4", "--torch-epochs", "2", "--naive-seeds", "1"],
            "epochs: True",
        ),
        ("literal_ceiling.py", ["--epochs", "40"], "e / (e + 9) = 0.232"),
        pytest.param(
            "bench_record.py",
            ["--steps", "20", "--repeats", "1"],
            "ratio recorded / unrecorded",
            marks=pytest.mark.mujoco,
        ),
        pytest.param(
            "bench_envs.py", ["--steps", "200", "--physics", "5"], "AsyncVectorEnv, 2 envs", marks=pytest.mark.mujoco
        ),
        ("bench_clone.py", ["--steps", "300", "--units", "40", "--iterations", "2"], "ratio stepwise / blocked"),
        pytest.param(
            "contact_margin.py",
            ["--object", "cube", "--runs", "2"],
            "placements disagreeing: 0 of 384",
            marks=pytest.mark.mujoco,
        ),
        pytest.param(
            "contact_margin.py",
            ["--object", "cube", "--runs", "2", "--hand", "unarticulated"],
            "placements disagreeing: 0 of 192",
            marks=pytest.mark.mujoco,
        ),
        pytest.param(
            "structure.py",
            ["--objects", "cuboid", "--steps", "200"],
            "| 3x2x1 | articulated | 0 | 184 | 4 | 46 | 46 |",
        ),
        pytest.param(
            "surface_following.py",
            ["--objects", "sphere", "--steps", "3", "--batch", "2"],
            "within 0.2 cell of one cell along the surface",
            marks=pytest.mark.mujoco,
        ),
    ],
)
def test_benchmarks_and_studies_run(script, name, args, needle):
    assert needle in script(name, *args)


@pytest.mark.mujoco
def test_the_palm_roll_figure_shows_a_roll_over_the_edge_and_none_on_the_face(script, tmp_path):
    out = script("palm_roll.py", "--figure", str(tmp_path / "palm_roll.png"))
    assert "on the face: rolled False, felt as forward, pitch 0.0 deg" in out
    assert "over the edge: rolled True, felt as forward, pitch 90.0 deg" in out
    assert (tmp_path / "palm_roll.png").stat().st_size > 10_000


def test_summarize_and_plot_explore_results(script, haptics, tmp_path):
    out = tmp_path / "r.json"
    args = ("--steps", "60", "--window", "20", "--heldout-steps", "20", "--seeds", "2", "--landmarks", "3")
    assert haptics("explore", *args, "--quiet", "--out", out).code == 0
    table = script("summarize_explore.py", str(out))
    assert "| 2x2x2 | articulated | 3 |" in table
    png = tmp_path / "f.png"
    script("plot_explore.py", str(png), str(out))
    assert png.stat().st_size > 10_000
    assert json.loads(out.read_text())["config"]["landmarks"] == 3


def test_the_true_structure_localises_better_than_the_structure_em_learns():
    """studies.oracle (scripts/clone_oracle.py): the same protocol (cube, palm/finger, 4 landmarks, 3000 steps)
    with the world's true automaton in place of each EM fit names the square held out more often
    than the clone HMM that learns it."""
    seeds, steps, heldout = 2, 3000, 500
    true = oracle.run("cube", "articulated", 4, seeds, steps, heldout)
    config = ExploreConfig(steps=steps, heldout_steps=heldout, learner=CloneConfig(units=400))
    world = WorldFactory(WorldSpec(world=world_of("articulated"), landmarks=4))
    learned = np.mean([f.p_max for f in explore(world, list(range(seeds)), config).held_out])
    assert true["p_max"] > learned > 1 / 24


def test_same_results_compares_results_and_lists_what_only_the_layout_changed(script, tmp_path):
    """scripts/same_results.py: identical results in the old and the new configuration layouts
    compare equal (the layout change and added keys listed); any changed figure is a difference."""
    old = {
        "p_max": {"mean": 0.5, "per_seed": [0.5]},
        "wall_s": 3.0,
        "config": {"learner": "msom", "msom": {"side": 10, "nu": 10.0}, "hopfield": {"units": 100}, "steps": 9},
    }
    new = {"p_max": {"mean": 0.5, "per_seed": [0.5]}, "wall_s": 4.0,
           "config": {"learner": {"name": "msom", "side": 10, "nu": 10.0}, "steps": 9, "frame": "object"}}  # fmt: skip
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    for folder, summary in ((a, old), (b, new), (c, {**new, "p_max": {"mean": 0.6, "per_seed": [0.6]}})):
        folder.mkdir()
        (folder / "explore.json").write_text(json.dumps(summary))
    same = script("same_results.py", "compare", a, b)
    assert "results identical" in same and "config.frame added" in same
    assert "p_max.mean: 0.5 != 0.6" in script("same_results.py", "compare", a, c, expect=1)


def test_fold_structure_tabulates_the_states_found_and_draws_them(script, tmp_path):
    """Every square a landmark, one fit (at 1 250 steps): the row names the cube's 192 quotient classes,
    no learned state holds two of them (purity 1.000), and both figures are written."""
    out = script(
        "fold_structure.py",
        *("--conditions", "cube:articulated:all", "--seeds", "1", "--steps", "1300", "--heldout", "20"),
        *("--figure", str(tmp_path / "confusion.png"), "--graph", str(tmp_path / "graph.png")),
    )
    row = next(line for line in out.splitlines() if line.startswith("| cube | articulated | all | 1 |"))
    assert row.split("|")[7].strip() == "192" and row.split("|")[8].strip() == "1.000"
    assert (tmp_path / "confusion.png").stat().st_size > 10_000 and (tmp_path / "graph.png").stat().st_size > 10_000
