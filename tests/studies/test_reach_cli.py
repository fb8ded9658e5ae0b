"""``haptics reach`` as a user runs it: outputs, schema, refusals, interruption and resume."""

import gzip
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np

from studies.cli import main

ENV = {**os.environ, "MUJOCO_GL": "disable"}
SMALL = ["reach", "--epochs", "12", "--representation-epochs", "4", "--seeds", "2", "--quiet"]


def csv_rows(path):
    with gzip.open(path, "rt") as f:
        return f.read().splitlines()


def test_reach_json_schema_and_outputs(capsys, tmp_path, haptics):
    out = tmp_path / "run"
    assert main([*SMALL, "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary["final_median_attempts"]) == {"model", "baseline", "optimum"}
    assert summary["final_median_attempts"]["optimum"] == 8
    assert 0.0 <= summary["mann_whitney_p"] <= 1.0 and summary["wall_s"] > 0
    assert summary["config"]["mode"] == "paper" and summary["config"]["seeds"] == [0, 1]
    rows = csv_rows(out / "epochs.csv.gz")
    assert rows[0] == "seed,epoch,stage,attempts,reward,baseline_attempts,baseline_reward"
    assert len(rows) == 1 + 2 * 12
    assert (out / "reach.png").stat().st_size > 10_000 and json.loads((out / "summary.json").read_text())
    # A folder that holds a run is not overwritten; a finished run is not resumed.
    again = haptics(*SMALL, "--out", out)
    assert again.code == 2 and "already holds a run" in again.err and len(again.err.strip().splitlines()) == 1
    resumed = haptics("reach", "--resume", out)
    assert resumed.code == 2 and "has finished" in resumed.err


def test_runs_over_disjoint_seeds_merge_into_the_whole(capsys, tmp_path, script):
    both, a, b = tmp_path / "both", tmp_path / "a", tmp_path / "b"
    assert main([*SMALL, "--out", str(both)]) == 0
    one = ["reach", "--epochs", "12", "--representation-epochs", "4", "--seeds", "1", "--quiet"]
    assert main([*one, "--seed", "0", "--out", str(a)]) == 0
    assert main([*one, "--seed", "1", "--out", str(b)]) == 0
    capsys.readouterr()
    merged = tmp_path / "merged"
    script("merge_reach.py", merged, a, b)
    whole, joined = (json.loads((d / "summary.json").read_text()) for d in (both, merged))
    assert whole["final_median_attempts"] == joined["final_median_attempts"]
    assert whole["mann_whitney_p"] == joined["mann_whitney_p"]


def test_an_interrupted_run_resumes_to_the_same_result(tmp_path, haptics):
    """Ctrl-C mid-run saves a checkpoint and says how to go on; ``--resume`` ends with the result
    of the uninterrupted run. The signal is sent as soon as the first checkpoint (written after
    the first attempt: ``--checkpoint-every 0``) shows stage 1 under way, so that it lands mid-run
    whatever the machine's speed: the 20 epochs of stage 1 alone take hundreds of attempts."""
    args = ["reach", "--epochs", "40", "--representation-epochs", "20", "--seeds", "2", "--quiet"]
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert haptics(*args, "--out", whole).code == 0  # checkpointed at the default interval
    proc = subprocess.Popen(
        [sys.executable, "-m", "studies.cli", *args, "--checkpoint-every", "0", "--out", str(cut)],
        env=ENV,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 600  # generous: a loaded machine starts torch slowly
    while not (cut / "checkpoint.json").exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.01)
    assert proc.poll() is None and (cut / "checkpoint.json").exists(), "the run wrote no checkpoint"
    assert not json.loads((cut / "checkpoint.json").read_text())["frozen"]  # still in stage 1
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=600)  # a loaded machine can take a while to close up
    assert proc.returncode == 130 and "--resume" in err
    assert haptics("reach", "--resume", cut, "--quiet").code == 0
    assert csv_rows(whole / "epochs.csv.gz") == csv_rows(cut / "epochs.csv.gz")
    assert np.isclose(
        json.loads((whole / "summary.json").read_text())["mann_whitney_p"],
        json.loads((cut / "summary.json").read_text())["mann_whitney_p"],
    )
