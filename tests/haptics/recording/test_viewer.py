"""The real rerun viewer, headless, opens a recording on its layout (slow: it needs software
Vulkan, Debian's ``mesa-vulkan-drivers``; run with ``pytest -m slow``)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from studies.cli import main

pytestmark = [pytest.mark.slow, pytest.mark.mujoco]
SCRIPT = Path(__file__).parents[3] / "scripts" / "viewer_snapshot.py"


def test_the_viewer_opens_a_recording_with_every_view_drawn(tmp_path):
    matplotlib = pytest.importorskip("matplotlib.image")
    rrd = tmp_path / "cube.rrd"
    args = ["explore", "--world", "mujoco", "--landmarks", "4", "--steps", "200", "--heldout-steps", "50"]
    assert main([*args, "--quiet", "--record", str(rrd)]) == 0
    run = subprocess.run(
        [sys.executable, str(SCRIPT), str(rrd), "--out", str(tmp_path / "shots")],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    assert "error" not in run.stderr.lower(), run.stderr  # no view reports a failure to draw
    shots = [Path(line) for line in run.stdout.split()]
    names = {p.name for p in shots}
    for step in (0, 249):
        assert f"cube-at-{step}.png" in names and f"cube-at-{step}-hand-close.png" in names
    for shot in shots:
        pixels = matplotlib.imread(shot)[..., :3]
        assert pixels.std() > 0.02, f"{shot.name} is blank"  # something is drawn in every view
    close = matplotlib.imread(tmp_path / "shots" / "cube-at-249-hand-close.png")[..., :3]
    grey = (np.abs(close - close.mean(axis=2, keepdims=True)).max(axis=2) < 0.03) & (close.mean(axis=2) > 0.15)
    assert grey.mean() > 0.05  # the object (and the hand on it) fill the close view, not the background
