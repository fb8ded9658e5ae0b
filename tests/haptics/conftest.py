"""Shared by the tests of curved objects: a sphere and a cylinder cut into patches."""

import pytest
import trimesh

from haptics.objects.patches import PatchedMesh

RADIUS = 2.0  # cells


@pytest.fixture(scope="module")
def sphere() -> PatchedMesh:
    return PatchedMesh(trimesh.creation.icosphere(subdivisions=4, radius=RADIUS), "sphere")


@pytest.fixture(scope="module")
def cylinder() -> PatchedMesh:
    return PatchedMesh(trimesh.creation.cylinder(radius=1.5, height=3.0, sections=64), "cylinder")
