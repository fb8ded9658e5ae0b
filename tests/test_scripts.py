"""Every script runs as a user would run it, on a tiny budget, and says what it measured."""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from haptics.box import parse_object
from haptics.reproduce import world_of
from haptics.worlds import world_factory
from learning.clone import CloneConfig
from learning.explore import ExploreConfig, explore

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "MUJOCO_GL": "disable"}


def script(name: str, *args: str) -> str:
    r = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / name), *args],
        capture_output=True,
        text=True,
        env=ENV,
        cwd=ROOT,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.mark.parametrize(
    ("name", "args", "needle"),
    [
        ("bench_explore.py", ["--steps", "40", "--batch", "3"], "ratio batched / single"),
        ("bench_physics.py", ["--actions", "30", "--batch", "1", "3"], "ratio measured / bound"),
        (
            "bench_reach.py",
            ["--seeds", "3", "--epochs", "4", "--torch-epochs", "2", "--naive-seeds", "1"],
            "epochs: True",
        ),
        ("literal_ceiling.py", ["--epochs", "40"], "e / (e + 9) = 0.232"),
        ("bench_record.py", ["--steps", "20", "--repeats", "1"], "ratio recorded / unrecorded"),
        ("bench_envs.py", ["--steps", "200", "--physics", "5"], "AsyncVectorEnv, 2 envs"),
        ("bench_clone.py", ["--steps", "300", "--units", "40", "--iterations", "2"], "ratio stepwise / blocked"),
    ],
)
def test_benchmarks_and_studies_run(name, args, needle):
    assert needle in script(name, *args)


def test_summarize_and_plot_explore_results(tmp_path):
    out = tmp_path / "r.json"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "haptics.cli",
            "explore",
            "--steps",
            "60",
            "--window",
            "20",
            "--heldout-steps",
            "20",
            "--seeds",
            "2",
            "--landmarks",
            "3",
            "--quiet",
            "--out",
            str(out),
        ],
        check=True,
        env=ENV,
        capture_output=True,
    )
    table = script("summarize_explore.py", str(out))
    assert "| 2x2x2 | articulated | 3 |" in table
    png = tmp_path / "f.png"
    script("plot_explore.py", str(png), str(out))
    assert png.stat().st_size > 10_000
    assert json.loads(out.read_text())["config"]["landmarks"] == 3


def test_the_true_structure_localises_better_than_the_structure_em_learns():
    """scripts/clone_oracle.py: the same protocol (cube, palm/finger, 4 landmarks, 3000 steps)
    with the world's true automaton in place of each EM fit names the square held out more often
    than the clone HMM that learns it."""
    spec = importlib.util.spec_from_file_location("clone_oracle", ROOT / "scripts" / "clone_oracle.py")
    oracle = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(oracle)
    seeds, steps, heldout = 2, 3000, 500
    true = oracle.run("cube", "articulated", 4, seeds, steps, heldout)
    config = ExploreConfig(steps=steps, heldout_steps=heldout, learner="clone", clone=CloneConfig(units=400))
    world = world_factory(parse_object("cube"), "articulated", world_of("articulated"), 4)
    learned = np.mean([f.p_max for f in explore(world, list(range(seeds)), config).held_out])
    assert true["p_max"] > learned > 1 / 24
