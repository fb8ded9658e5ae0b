"""Convex parts recognised as boxes, spheres and capsules (``haptics.objects.primitives``),
against shapes whose primitive is known by construction."""

import numpy as np
import pytest
import trimesh

from haptics.objects.primitives import PRIMITIVE_TOLERANCE, fit_primitive

ROTATION = trimesh.transformations.random_rotation_matrix(np.random.default_rng(1).random(3))


def moved(mesh: trimesh.Trimesh, offset=(0.3, -1.2, 2.0)) -> np.ndarray:
    """The mesh's vertices turned by ``ROTATION`` and moved by ``offset``."""
    transform = ROTATION.copy()
    transform[:3, 3] = offset
    return mesh.copy().apply_transform(transform).vertices


def test_a_turned_box_is_its_box():
    fit = fit_primitive(moved(trimesh.creation.box(extents=[1.0, 2.0, 0.5])))
    assert fit.kind == "box"
    assert sorted(fit.size) == pytest.approx([0.25, 0.5, 1.0])
    assert fit.pos == pytest.approx([0.3, -1.2, 2.0])
    assert np.linalg.det(fit.rotation) == pytest.approx(1.0)
    # its frame is the box's: the corners are where the box's are
    corners = np.array(list(np.ndindex(2, 2, 2))) * 2 - 1.0
    placed = (corners * fit.size) @ fit.rotation.T + fit.pos
    expected = moved(trimesh.creation.box(extents=[1.0, 2.0, 0.5]))
    gaps = np.linalg.norm(placed[:, None] - expected[None], axis=2).min(axis=1)
    assert gaps.max() < 1e-9


def test_a_fine_icosphere_is_a_sphere_of_its_radius():
    fit = fit_primitive(moved(trimesh.creation.icosphere(subdivisions=4, radius=2.0)))
    assert fit.kind == "sphere"
    assert fit.size[0] == pytest.approx(2.0, abs=1e-3)
    assert fit.pos == pytest.approx([0.3, -1.2, 2.0], abs=1e-9)
    # the facets sag below the sphere by r (1 - cos(theta)), a fraction of the tolerance
    assert 0.0 < fit.error < PRIMITIVE_TOLERANCE


def test_a_capsule_is_a_capsule_along_its_axis():
    fit = fit_primitive(moved(trimesh.creation.capsule(height=2.0, radius=0.4, count=[32, 32])))
    assert fit.kind == "capsule"
    assert fit.size == pytest.approx([0.4, 1.0], abs=2e-3)
    axis = ROTATION[:3, 2]  # trimesh's capsule lies along z
    assert abs(fit.rotation[:, 2] @ axis) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize(
    "mesh",
    [
        trimesh.creation.cylinder(radius=0.5, height=2.0),  # flat ends: no capsule, no box
        trimesh.creation.cone(radius=0.5, height=1.0),
        trimesh.creation.icosphere(subdivisions=1, radius=1.0),  # too coarse to be round
    ],
    ids=["cylinder", "cone", "coarse icosphere"],
)
def test_a_shape_that_is_no_primitive_is_none(mesh):
    assert fit_primitive(mesh.vertices) is None


def test_a_box_with_a_chamfered_edge_is_no_box():
    """Its corners lie on its bounding box's faces, but they are not the box's 8 corners: the edge
    cut off (0.05 cells) is five times the tolerance."""
    corners = np.array(list(np.ndindex(2, 2, 2)), dtype=np.float64) - 0.5
    keep = corners[~((corners[:, 0] > 0) & (corners[:, 1] > 0))]
    cut = [[0.5, 0.45, 0.5], [0.5, 0.45, -0.5], [0.45, 0.5, 0.5], [0.45, 0.5, -0.5]]
    assert fit_primitive(np.vstack([keep, cut])) is None
    # a corner 0.005 cells off its place is within the tolerance (0.01): still the box
    near = np.vstack([keep, [[0.5, 0.5, -0.5], [0.5, 0.497, 0.496]]])
    fit = fit_primitive(near)
    assert fit.kind == "box" and 0.0 < fit.error < PRIMITIVE_TOLERANCE
