"""``haptics mesh-info`` says what a curved object collides as, its primitive parts included."""

import pytest
import trimesh

from studies.corpus.item import parts_method
from studies.describe import mesh_info

pytestmark = pytest.mark.mujoco


def test_a_sphere_file_is_said_to_collide_as_one_sphere_geom(tmp_path):
    path = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=4, radius=0.1).export(path)  # metres: 20 cm across
    report = mesh_info(path, scale=None, units=None)
    assert report.collision == "one sphere geom (convex: its hull is exact, and a sphere within 0.01 cells)"
    assert parts_method(report) == "convex"
