"""Checkpoints: files refused by name when broken, and runs that resume to the result of an
uninterrupted run (exploration on every world, through the pipeline and through the command)."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from haptics.worlds import WorldSpec, reference_world
from learning import checkpoint as ckpt
from learning.explore import ExploreConfig
from learning.learners import learner_config
from learning.reach import ReachConfig, new_state
from studies.checkpoints import ARRAYS, META, Checkpoint
from studies.pipeline import run_explore
from studies.specs import ExploreSpec

ENV = {**os.environ, "MUJOCO_GL": "disable"}


def test_corrupt_checkpoints_are_refused_by_name(tmp_path):
    from haptics.objects import Box

    world = reference_world(Box((2, 2, 2)), "articulated", [np.array([], dtype=np.int64)])
    world.reset("rl")
    state = new_state(world, [0], ReachConfig(epochs=3, representation_epochs=1))
    with pytest.raises(ckpt.BadCheckpoint, match="no checkpoint"):
        Checkpoint(tmp_path).read()
    arrays, facts = ckpt.reach_arrays(state)
    Checkpoint(tmp_path).write(arrays, facts, world)
    (tmp_path / ARRAYS).write_bytes(b"garbage")
    with pytest.raises(ckpt.BadCheckpoint, match="do not match"):
        Checkpoint(tmp_path).read()
    (tmp_path / META).write_text("{nope")
    with pytest.raises(ckpt.BadCheckpoint, match="not a readable checkpoint"):
        Checkpoint(tmp_path).read()


def stop_after(steps: int):
    count = [0]

    def stop() -> bool:
        count[0] += 1
        return count[0] >= steps

    return stop


@pytest.mark.parametrize(
    ("world", "learner", "cut"),
    [
        ("reference", "clone", 130),  # after the clone HMM's first fit (100 steps), before its second
        ("reference", "fold", 130),  # the same for the folding learner, whose walk keeps refusals too
        pytest.param("table", "msom", 40, marks=pytest.mark.mujoco),  # a physics-checked table
        pytest.param("mujoco", "msom", 90, marks=pytest.mark.mujoco),
        pytest.param("mujoco", "hopfield", 170, marks=pytest.mark.mujoco),  # in the held-out phase
    ],
)
def test_an_interrupted_exploration_resumes_to_the_uninterrupted_result(tmp_path, world, learner, cut):
    model = learner_config(learner, 10, first_fit=100) if learner in ("clone", "fold") else learner_config(learner)
    config = ExploreConfig(steps=150, window=50, heldout_steps=60, learner=model)
    spec = ExploreSpec(WorldSpec(world=world, landmarks=4), (0, 1), config)
    whole = run_explore(spec).summary
    folder = Checkpoint(tmp_path / "run")
    cut_short = run_explore(spec, checkpoint=folder, stop=stop_after(cut))
    assert cut_short.interrupted and folder.exists()
    again = run_explore(spec, checkpoint=folder, resume=True).summary
    for key in ("p_max", "p_max_top3", "d_geodesic", "held_out", "first_try_allowed", "physics"):
        assert again.get(key) == whole.get(key), key
    assert not folder.exists()  # a finished run leaves no checkpoint behind


@pytest.mark.mujoco
def test_explore_on_the_physics_stops_on_ctrl_c_and_resumes_from_the_command_line(tmp_path, haptics):
    """A MuJoCo exploration checkpoints; Ctrl-C saves it and says how to go on; ``--resume``
    ends with the same result as an uninterrupted run (written to the first run's ``--out``)."""
    args = ["--world", "mujoco", "--steps", "300", "--heldout-steps", "50", "--window", "50", "--quiet"]
    whole, cut = tmp_path / "whole.json", tmp_path / "cut.json"
    assert haptics("explore", *args, "--checkpoint", "none", "--out", whole).code == 0
    explore = [sys.executable, "-m", "studies.cli", "explore", *args]
    folder = tmp_path / "checkpoint"
    proc = subprocess.Popen(
        [*explore, "--checkpoint", str(folder), "--checkpoint-every", "0", "--out", str(cut)],
        env=ENV,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 600  # generous: a loaded machine starts torch and MuJoCo slowly
    while not (folder / META).exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None and (folder / META).exists(), "the run wrote no checkpoint"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 130 and f"--resume {folder}" in err
    assert not cut.exists()
    assert haptics("explore", "--resume", folder, "--quiet").code == 0
    a, b = json.loads(whole.read_text()), json.loads(cut.read_text())
    assert a["held_out"] == b["held_out"] and a["p_max"] == b["p_max"] and a["physics"] == b["physics"]
    assert not folder.exists()
