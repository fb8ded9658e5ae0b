"""The world on a curved object: x(t) laid out as on the boxes; a sphere file explored end to end."""

import json

import numpy as np
import pytest
import trimesh

from haptics.rules import actions as act
from haptics.worlds import CurvedWorld

pytestmark = pytest.mark.mujoco


def test_a_curved_world_gives_x_of_the_models_layout(sphere):
    landmarks = [np.array([0, 1, 2]), np.array([5, 6, 7])]
    world = CurvedWorld(sphere, landmarks)
    world.reset("random", [np.random.default_rng(i) for i in range(2)])
    assert world.input_size == 10 + 3 + 3
    p = world.step(np.array([act.FORWARD, act.ROTATE_CW]))
    assert p.allowed.all()
    assert (p.x[:, :10].argmax(axis=1) == [act.FORWARD, act.ROTATE_CW]).all()
    assert (p.x[:, 10:13] == [0, 1, 0]).all()  # straight, palm touching, finger in the air
    world.reset("rl")
    assert (world.locations() == sphere.start).all() and world.goal() == sphere.goal


def test_explore_and_mesh_info_on_a_sphere_file(tmp_path, haptics):
    path = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=3, radius=0.1).export(path)
    r = haptics("mesh-info", str(path), "--json")
    assert r.code == 0, r.err
    info = json.loads(r.out)
    assert info["kind"] == "curved" and info["convex"] and info["locations"] == 50
    assert info["reachable_locations"] == 50 and info["states"] is None
    r = haptics(
        "explore", "--object", str(path), "--world", "mujoco", "--seeds", "2", "--steps", "60",
        "--heldout-steps", "30", "--window", "30", "--landmarks", "3", "--json", "--quiet",
        "--record", str(tmp_path / "ball.rrd"),
    )  # fmt: skip
    assert r.code == 0, r.err
    summary = json.loads(r.out)
    assert summary["physics"]["faults"] == 0 and summary["physics"]["allowed"] > 0
    assert np.isclose(summary["chance"]["p_max"], 1 / 50)
    assert (tmp_path / "ball.rrd").stat().st_size > 0
    for command in (["explore", "--object", str(path)], ["graph", "--object", str(path)]):
        r = haptics(*command)
        assert r.code == 2 and "curved" in r.err and len(r.err.strip().splitlines()) == 1
