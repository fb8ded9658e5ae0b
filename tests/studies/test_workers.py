"""An exploration split over worker processes gives the figures of one process."""

import json

import pytest

from studies.cli import main
from studies.workers import parts

pytestmark = pytest.mark.mujoco


def test_seeds_are_cut_into_contiguous_parts_of_nearly_equal_size():
    assert parts(list(range(5, 12)), 2) == [(5, 6, 7, 8), (9, 10, 11)]
    assert parts([3], 4) == [(3,)]
    assert [len(p) for p in parts(list(range(32)), 3)] == [11, 11, 10]


def test_a_run_split_over_two_processes_equals_the_run_in_one(capsys):
    args = ["explore", "--world", "mujoco", "--seeds", "3", "--steps", "40", "--window", "20"]
    args += ["--heldout-steps", "10", "--landmarks", "4", "--json", "--quiet"]
    got = {}
    for workers in ("1", "2"):
        assert main([*args, "--workers", workers]) == 0
        got[workers] = json.loads(capsys.readouterr().out)
        got[workers].pop("wall_s")
    assert got["2"] == got["1"]  # every figure of every seed, and the physics counters summed
    assert got["2"]["physics"]["actions"] >= 3 * 50


def test_a_split_run_refuses_what_only_one_process_can_do(tmp_path, capsys):
    args = ["explore", "--world", "mujoco", "--seeds", "2", "--steps", "20", "--workers", "2"]
    assert main([*args, "--record", str(tmp_path / "run.rrd")]) == 2
    assert "--workers 1" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
