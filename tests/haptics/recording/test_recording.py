"""Recordings read back with rerun's own tools: entities and row counts, the blueprint, the
properties, clean files after Ctrl-C and SIGTERM, one run per file, and ``haptics plot``."""

import collections
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
import rerun.chunk as rc

from haptics.objects import parse_object
from haptics.recording.scene import xyzw
from studies.cli import main

pytestmark = pytest.mark.mujoco

ENV = {**os.environ, "MUJOCO_GL": "disable"}
RERUN = Path(sys.executable).with_name("rerun")


@pytest.fixture(autouse=True)
def strict_rerun():
    """A logging call rerun refuses raises here instead of warning."""
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(False)


def rows_of(path: Path) -> tuple[dict[str, int], set[str]]:
    rows: dict[str, int] = collections.Counter()
    static = set()
    for ch in rc.RrdReader(str(path)).stream():
        if ch.is_static:  # geometry, styles and properties: once
            static.add(ch.entity_path)
        else:
            rows[ch.entity_path] += ch.num_rows
    return rows, static


def verify(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(RERUN), "rrd", "verify", str(path)], capture_output=True, text=True, env=ENV)


def test_a_physics_exploration_records_every_channel(tmp_path, capsys):
    rrd, out = tmp_path / "run.rrd", tmp_path / "run.json"
    steps, held = 60, 20
    run = ["explore", "--world", "mujoco", "--landmarks", "4", "--steps", str(steps), "--heldout-steps", str(held)]
    code = main([*run, "--record", str(rrd), "--out", str(out), "--quiet"])
    assert code == 0
    assert "recording written to" in capsys.readouterr().out
    assert verify(rrd).returncode == 0
    rows, static = rows_of(rrd)
    tried = json.loads(out.read_text())["physics"]["actions"]
    allowed = steps + held  # one allowed action per step, with one seed
    for entity in ("/input/x", "/msom/activity", "/msom/winner", "/world/location", "/world/location/outline"):
        assert rows[entity] == allowed, entity
    assert rows["/world/eye"] == rows["/world/hand/palm"]  # the close view's camera at every pose
    # the curves (and their static style): the held-out phase under names of its own
    assert rows["/metrics/p_max/hand"] == steps and rows["/metrics/p_max/hand_heldout"] == held
    assert "/metrics/p_max/mean" not in rows  # one seed: the mean is the hand's own curve
    for channel in ("palm_forward", "palm_yaw", "finger_left", "hinge"):
        assert rows[f"/slip/{channel}"] == allowed
    assert rows["/slip/events"] == tried  # every attempt, refused ones included
    assert rows["/world/contacts"] == rows["/world/contacts/forces"] == allowed
    assert rows["/world/hand/palm"] > tried  # several poses along every motion (and the static box)
    assert {"/world/object", "/world/object/squares", "/world/object/landmarks"} <= static
    assert rows["/msom/hit_map"] == rows["/msom/unit_location"] == 2  # the first step and the end (every 500)
    reader = rc.RrdReader(str(rrd))
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) >= 1  # framed again once the learner is known
    assert {"/__properties/run", "/__properties/versions"} <= static


def test_the_recorded_hand_lies_over_the_square_the_world_reports(tmp_path):
    """Poses come from MuJoCo (wxyz) and are written as rerun's xyzw; at each step end the
    palm or the finger pad must sit over the ground-truth square, which the world measures apart."""
    rrd = tmp_path / "run.rrd"
    assert main(["explore", "--world", "mujoco", "--steps", "40", "--heldout-steps", "0", "--record", str(rrd)]) == 0
    box, cell = parse_object("cube"), 0.05
    pads: dict[str, dict] = {"palm": {}, "finger": {}}
    location = {}
    for ch in rc.RrdReader(str(rrd)).stream():
        batch = ch.to_record_batch()
        part = ch.entity_path.removeprefix("/world/hand/")
        if part in pads and "step" in batch.schema.names:
            steps = batch.column("step").to_numpy()
            pos = np.array(batch.column("Transform3D:translation").to_pylist()).reshape(-1, 3)
            pads[part].update(zip(steps.tolist(), pos, strict=True))  # the last pose of each step wins
        if ch.entity_path == "/world/location":
            steps = batch.column("step").to_numpy()
            pos = np.array(batch.column("Points3D:positions").to_pylist()).reshape(-1, 3)
            location.update(zip(steps.tolist(), pos, strict=True))
    assert len(location) == 40
    centres = np.array([loc.centre for loc in box.locations]) * cell / 2
    for step, square in location.items():
        assert (np.abs(centres - square).sum(axis=1) < 1e-6).any()  # a square centre (float32)
        nearest = min(np.linalg.norm(pads[p][step] - square) for p in pads)
        assert nearest < 0.3 * cell  # a pad over that square (its centre a few mm above the face)


def test_quaternions_are_reordered_for_rerun():
    half = np.sqrt(0.5)
    np.testing.assert_allclose(xyzw(np.array([half, 0.0, 0.0, half])), [0.0, 0.0, half, half])  # 90 deg about z


def test_reference_reach_and_check_physics_recordings(tmp_path):
    ref = tmp_path / "ref.rrd"
    assert main(["explore", "--steps", "30", "--heldout-steps", "0", "--seeds", "3", "--record", str(ref)]) == 0
    rows, static = rows_of(ref)
    assert rows["/msom/activity"] == 30 and rows["/metrics/p_max/mean"] == 30
    assert rows["/world/hand/palm"] == 30 and "/world/hand/palm" in static  # each step's pose; the box
    assert "/slip/events" not in rows  # a table world has no motions to log

    reach = tmp_path / "reach.rrd"
    args = ["reach", "--seeds", "2", "--epochs", "8", "--representation-epochs", "3", "--quiet"]
    assert main([*args, "--out", str(tmp_path / "reach"), "--record", str(reach)]) == 0
    rows, _ = rows_of(reach)
    for entity in ("attempts/model", "attempts/baseline", "attempts/optimum", "reward/model"):
        assert rows[f"/reach/{entity}"] == 8
    assert verify(reach).returncode == 0

    check = tmp_path / "check.rrd"
    assert main(["check-physics", "--object", "1x1x1", "--walk", "25", "--record", str(check), "--quiet"]) == 0
    rows, _ = rows_of(check)
    assert rows["/check/log"] == rows["/check/agrees"] == 25
    assert rows["/slip/events"] == 25

    palm = tmp_path / "palm.rrd"  # the palm-only hand: a palm and no finger
    args = ["check-physics", "--hand", "unarticulated", "--object", "1x1x1", "--walk", "25", "--quiet"]
    assert main([*args, "--record", str(palm)]) == 0
    rows, _ = rows_of(palm)
    assert rows["/check/agrees"] == rows["/slip/events"] == 25
    assert rows["/world/hand/palm"] > 25 and "/world/hand/finger" not in rows


def test_a_second_run_replaces_the_file_and_never_mixes(tmp_path):
    rrd = tmp_path / "run.rrd"
    for steps in (40, 25):
        assert main(["explore", "--steps", str(steps), "--heldout-steps", "0", "--record", str(rrd)]) == 0
    rows, _ = rows_of(rrd)
    assert rows["/msom/activity"] == 25
    assert len(rc.RrdReader(str(rrd)).recordings()) == 1


@pytest.mark.parametrize(
    ("record", "needle"),
    [("run.txt", "must end in .rrd"), ("a-file/run.rrd", "cannot write the recording"), (".", "is a directory")],
)
def test_bad_recording_paths_fail_before_the_run(tmp_path, record, needle, haptics):
    (tmp_path / "a-file").write_text("not a folder")
    out = tmp_path / "result.json"
    target = tmp_path / record if record != "." else tmp_path
    r = haptics("explore", "--record", target, "--out", out)
    assert r.code == 2 and needle in r.err
    assert not out.exists()  # nothing ran


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupted_run_leaves_a_file_that_verifies(tmp_path, sig):
    rrd = tmp_path / "run.rrd"
    command = [sys.executable, "-m", "studies.cli", "explore", "--world", "mujoco", "--steps", "100000", "--checkpoint",
               "none"]  # fmt: skip
    proc = subprocess.Popen(
        [*command, "--quiet", "--record", str(rrd)],
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 600  # a loaded machine is slow to start MuJoCo and torch
    while proc.poll() is None and time.monotonic() < deadline and (not rrd.exists() or rrd.stat().st_size < 200_000):
        time.sleep(0.2)  # until a few hundred steps are in the file
    assert proc.poll() is None and rrd.stat().st_size >= 200_000, "the run never got a few hundred steps in"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=600)  # a loaded machine can take a while to close up
    assert proc.returncode == 130 and "interrupted" in err
    assert verify(rrd).returncode == 0
    rows, _ = rows_of(rrd)
    assert rows["/msom/activity"] >= 256  # what was recorded before the signal is kept


def test_plot_makes_a_png_from_a_recording(tmp_path, capsys):
    rrd = tmp_path / "run.rrd"
    assert main(["explore", "--steps", "30", "--heldout-steps", "0", "--record", str(rrd)]) == 0
    assert main(["plot", str(rrd)]) == 0
    png = rrd.with_suffix(".png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (tmp_path / "junk.rrd").write_bytes(b"not a recording at all")
    assert main(["plot", str(tmp_path / "junk.rrd")]) == 2
    assert main(["plot", str(tmp_path / "missing.rrd")]) == 2
    assert "no such recording" in capsys.readouterr().err
