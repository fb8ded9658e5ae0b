"""The command line as a user runs it: outputs, JSON schemas, and one-line errors."""

import json
import os
import subprocess
import sys

import pytest

from haptics.cli import main

ENV = {**os.environ, "MUJOCO_GL": "disable"}


def haptics(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "haptics.cli", *args], capture_output=True, text=True, env=ENV, timeout=300
    )


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["explore", "--object", "0x2x2"], "positive integers"),
        (["explore", "--object", "teapot"], "unknown object"),
        (["explore", "--landmarks", "25"], "more than the 24 locations"),
        (["explore", "--steps", "0"], "at least 1"),
        (["explore", "--hand", "tentacle"], "invalid choice"),
        (["explore", "--world", "dream"], "unknown world"),
        (["graph", "--object", "1x0x1"], "positive integers"),
        (["explore", "--world", "mujoco", "--hand", "unarticulated"], "articulated hand only"),
        (["check-physics", "--hand", "unarticulated"], "physical hand"),
        (["compile", "--object", "2x0x1"], "positive integers"),
        (["compile", "--runs", "0"], "at least 1"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(args, needle):
    r = haptics(*args)
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in r.stderr


def test_explore_json_schema(capsys, tmp_path):
    out = tmp_path / "r.json"
    code = main(
        [
            "explore",
            "--object",
            "cuboid",
            "--landmarks",
            "3",
            "--steps",
            "200",
            "--seeds",
            "3",
            "--window",
            "50",
            "--heldout-steps",
            "50",
            "--json",
            "--quiet",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    for key in ("p_max", "p_max_top3", "d_geodesic"):
        stat = summary[key]
        assert set(stat) == {"mean", "ci95", "per_seed"} and len(stat["per_seed"]) == 3
        assert stat["ci95"][0] <= stat["mean"] <= stat["ci95"][1]
        assert key in summary["chance"] and key in summary["ceiling"] and key in summary["held_out"]
        assert set(summary["held_out"][key]) == {"mean", "ci95", "per_seed"}
    assert summary["chance"]["p_max"] == pytest.approx(1 / 22)
    assert summary["config"]["object"] == "3x2x1" and summary["config"]["landmarks"] == 3
    assert summary["config"]["steps"] == 200 and summary["seeds"] == [0, 1, 2]
    assert json.loads(out.read_text())["p_max"] == summary["p_max"]


def test_explore_json_is_the_same_for_the_same_seed(capsys):
    args = ["explore", "--steps", "150", "--window", "50", "--heldout-steps", "20", "--seed", "4", "--json", "--quiet"]
    results = []
    for _ in range(2):
        main(args)
        s = json.loads(capsys.readouterr().out)
        results.append((s["p_max"], s["d_geodesic"], s["held_out"]["p_max"]))
    assert results[0] == results[1]


def test_explore_table_and_landmarks_all(capsys):
    assert (
        main(["explore", "--landmarks", "all", "--steps", "100", "--window", "50", "--heldout-steps", "0", "--quiet"])
        == 0
    )
    out = capsys.readouterr().out
    assert "24 landmarks" in out and "P_max" in out and "D_geodesic" in out and "chance" in out


def test_graph_json_schema(capsys):
    assert main(["graph", "--object", "cube", "--json"]) == 0
    g = json.loads(capsys.readouterr().out)
    assert len(g["states"]) == 192 and len(g["transitions"]) == 768 and len(g["locations"]) == 24
    assert {"id", "kind"} <= set(g["states"][0])
    assert g["shortest"][:1] == ["forward"] and len(g["shortest"]) == 8
    # Replay the shortest sequence through the transitions: it ends at the goal.
    step = {(f, a): t for f, a, t in g["transitions"]}
    s = g["start"]
    for a in g["shortest"]:
        s = step[(s, a)]
    assert g["states"][s]["location"] == g["goal"]
    assert len(g["geodesic"]) == 24 and g["geodesic"][g["states"][g["start"]]["location"]][g["goal"]] == 5


def test_graph_readable(capsys):
    assert main(["graph", "--object", "cuboid", "--hand", "unarticulated"]) == 0
    out = capsys.readouterr().out
    assert "88 reachable states" in out and "shortest legal sequence" in out


def test_progress_bar_goes_to_stderr_and_json_stays_clean():
    r = haptics("explore", "--steps", "100", "--window", "50", "--heldout-steps", "10", "--json")
    assert r.returncode == 0
    json.loads(r.stdout)  # nothing but the JSON object on stdout


def test_check_physics_json_schema(capsys):
    assert main(["check-physics", "--object", "1x1x1", "--walk", "100", "--json", "--quiet"]) == 0
    report = json.loads(capsys.readouterr().out)
    for part in ("pairs", "walk"):
        assert set(report[part]) == {"agreement", "n", "disagreements"}
        assert report[part]["agreement"] >= 0.995
    assert report["pairs"]["n"] == 720 and report["walk"]["n"] == 100 and report["wall_s"] > 0


def test_compile_then_explore_on_the_table(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("HAPTICS_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "t.json"
    assert main(["compile", "--object", "1x1x1", "--runs", "1", "--out", str(out), "--json", "--quiet"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["pairs"] == 720 and report["flagged"] == 0 and out.exists()
    args = [
        "explore",
        "--object",
        "1x1x1",
        "--world",
        "table",
        "--steps",
        "120",
        "--window",
        "50",
        "--heldout-steps",
        "20",
        "--json",
        "--quiet",
    ]
    assert main(args) == 0
    captured = capsys.readouterr()
    table_run = json.loads(captured.out)
    assert "compiling the physics table" in captured.err  # the cache was empty
    assert main(["reference" if a == "table" else a for a in args]) == 0
    reference_run = json.loads(capsys.readouterr().out)
    assert table_run["p_max"] == reference_run["p_max"]  # the table agrees with the rules: same run


def test_explore_on_the_mujoco_world_reports_its_physics(capsys):
    args = [
        "explore",
        "--world",
        "mujoco",
        "--steps",
        "60",
        "--window",
        "30",
        "--heldout-steps",
        "10",
        "--json",
        "--quiet",
    ]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["config"]["world"] == "mujoco"
    assert summary["physics"]["faults"] == 0 and summary["physics"]["allowed"] >= 70
