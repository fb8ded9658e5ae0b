"""Every script runs as a user would run it, on a tiny budget, and says what it measured."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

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
