"""The command line as a user runs it: outputs, JSON schemas, one-line errors, outputs checked
before a run, learners and poses."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from studies.cli import main

ENV = {**os.environ, "MUJOCO_GL": "disable"}


def subprocess_haptics(*args: str) -> subprocess.CompletedProcess:
    """The command as a user starts it: a fresh interpreter (``python -m studies.cli``)."""
    return subprocess.run(
        [sys.executable, "-m", "studies.cli", *args], capture_output=True, text=True, env=ENV, timeout=300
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
        (["compile", "--object", "2x0x1"], "positive integers"),
        (["compile", "--runs", "0"], "at least 1"),
        (["explore", "--object-pose", "random", "--steps", "10"], "mujoco world"),
        (["explore", "--world", "mujoco", "--object-pose", "1,2", "--steps", "10"], "X,Y,Z,RX,RY,RZ"),
        (["explore", "--heldout-pose", "random", "--steps", "10"], "mujoco world"),
        (["explore", "--out", "/proc/nowhere/r.json"], "cannot write the result"),
        (["reach", "--out", "/proc/nowhere"], "cannot write to the output folder"),
        (["reach", "--resume", "/nonexistent/run"], "no checkpoint here"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(args, needle, haptics):
    r = haptics(*args)
    assert r.code == 2
    assert r.out == ""
    lines = r.err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0]


def test_a_fresh_interpreter_reports_bad_input_in_one_line_without_a_traceback():
    r = subprocess_haptics("explore", "--landmarks", "25")
    assert r.returncode == 2 and r.stdout == "" and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines() == ["haptics explore: error: 25 landmarks are more than the 24 locations "
                                             "of the 2x2x2 object"]  # fmt: skip


def test_an_output_that_cannot_be_written_stops_the_run_before_it_starts(tmp_path, haptics):
    """The result's path is checked first: a run of an hour never ends by losing its result."""
    (tmp_path / "a-file").write_text("not a folder")
    for out in (tmp_path, tmp_path / "a-file" / "r.json"):
        r = haptics("explore", "--steps", "20000", "--out", out, "--quiet")
        assert r.code == 2 and "--out" in r.err and r.out == ""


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
    r = subprocess_haptics("explore", "--steps", "100", "--window", "50", "--heldout-steps", "10", "--json")
    assert r.returncode == 0
    json.loads(r.stdout)  # nothing but the JSON object on stdout


def test_a_large_graph_reports_its_progress(haptics):
    """``haptics graph`` on a large box shows a bar (on a terminal) fed by the search itself."""
    from haptics.objects import Box
    from studies.describe import graph_summary

    told = []
    graph = graph_summary(Box((16, 16, 16)), "articulated", progress=told.append)
    assert len(graph["states"]) == 6912 and sum(told) == 6000 and set(told) == {1000}
    r = haptics("graph", "--object", "16x16x16")
    assert r.code == 0 and "6912 reachable states" in r.out


@pytest.mark.mujoco
def test_check_physics_json_schema(capsys):
    assert main(["check-physics", "--object", "1x1x1", "--walk", "100", "--json", "--quiet"]) == 0
    report = json.loads(capsys.readouterr().out)
    for part in ("pairs", "walk"):
        assert set(report[part]) == {"agreement", "n", "disagreements"}
        assert report[part]["agreement"] >= 0.995
    assert report["pairs"]["n"] == 720 and report["walk"]["n"] == 100 and report["wall_s"] > 0


@pytest.mark.mujoco
def test_compile_then_explore_on_the_table(capsys, tmp_path, monkeypatch):
    """``haptics compile`` fills the cache that ``--world table`` reads: the exploration that
    follows does not compile again, and runs as on the rules (the 1x1x1 box's table equals them)."""
    monkeypatch.setenv("HAPTICS_CACHE", str(tmp_path / "cache"))
    assert main(["compile", "--object", "1x1x1", "--json", "--quiet"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["pairs"] == 720 and report["flagged"] == 0 and report["runs"] == 3
    assert Path(report["path"]).is_relative_to(tmp_path / "cache")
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
    assert "compiling the physics table" not in captured.err  # read from the cache
    assert main(["reference" if a == "table" else a for a in args]) == 0
    reference_run = json.loads(capsys.readouterr().out)
    assert table_run["p_max"] == reference_run["p_max"]  # the table agrees with the rules: same run


@pytest.mark.mujoco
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


def test_explore_takes_the_learner_and_says_which(haptics):
    common = ["explore", "--steps", "60", "--heldout-steps", "20", "--window", "20", "--landmarks", "4", "--json"]
    r = haptics(*common, "--learner", "hopfield", "--map-side", "6", "--quiet")
    assert r.code == 0, r.err
    summary = json.loads(r.out)
    assert summary["learner"] == "hopfield" and summary["mode"] == "improved"
    assert summary["config"]["learner"] == {**summary["config"]["learner"], "name": "hopfield", "units": 36}
    r = haptics(*common, "--learner", "clone", "--map-side", "10", "--quiet")
    assert r.code == 0, r.err
    summary = json.loads(r.out)
    assert summary["learner"] == "clone" and summary["mode"] == "improved"
    assert summary["config"]["learner"]["units"] == 100


@pytest.mark.mujoco
def test_a_held_out_phase_elsewhere_scores_as_at_home(haptics):
    """Train with the object at one random pose; held out at the same pose or at another,
    the per-seed figures are the same: the percepts are (tests/haptics/worlds/test_pose.py),
    so is the score."""
    common = ["explore", "--world", "mujoco", "--seeds", "2", "--steps", "80", "--heldout-steps", "40",
              "--window", "40", "--landmarks", "12", "--object-pose", "random", "--json", "--quiet",
              "--checkpoint", "none"]  # fmt: skip
    home, away = (json.loads(haptics(*args).out) for args in (common, [*common, "--heldout-pose", "random"]))
    assert away["config"]["heldout_pose"] != away["config"]["object_pose"]
    for key in ("p_max", "d_geodesic"):
        assert home["held_out"][key]["per_seed"] == away["held_out"][key]["per_seed"]
