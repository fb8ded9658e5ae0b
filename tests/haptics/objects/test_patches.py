"""Curved objects: surface patches of about one cell, their geodesics, start and goal, symmetry
orbits, and a mesh file read as a curved object."""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph
import trimesh

from haptics.objects.mesh import load_object
from haptics.objects.patches import PatchedMesh

RADIUS = 2.0  # cells: the sphere of tests/haptics/conftest.py


def test_patches_cover_the_surface_in_connected_pieces_of_about_one_cell(sphere):
    fine = sphere.mesh
    assert sphere.n_locations == round(fine.area) == 50
    assert sphere.face_patch.shape == (len(fine.faces),)
    assert np.isclose(sphere.areas.sum(), fine.area)
    assert sphere.areas.min() > 0.6 and sphere.areas.max() < 1.6
    for p in range(sphere.n_locations):
        mine = np.flatnonzero(sphere.face_patch == p)
        pairs = fine.face_adjacency[np.isin(fine.face_adjacency, mine).all(axis=1)]
        index = {f: i for i, f in enumerate(mine)}
        g = scipy.sparse.coo_matrix(
            (np.ones(len(pairs)), ([index[a] for a in pairs[:, 0]], [index[b] for b in pairs[:, 1]])),
            shape=(len(mine),) * 2,
        )
        assert scipy.sparse.csgraph.connected_components(g, directed=False)[0] == 1, f"patch {p} is in pieces"
    for p in range(sphere.n_locations):
        assert 3 <= len(sphere.neighbours(p)) <= 8
        assert all(p in sphere.neighbours(q) for q in sphere.neighbours(p))


def test_patch_geodesics_follow_great_circles(sphere):
    g = sphere.geodesic()
    centre = np.full(3, RADIUS)
    u = sphere.centres - centre
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    great = RADIUS * np.arccos(np.clip(u @ u.T, -1, 1))  # the independent answer
    far = great > 1.0
    assert np.allclose(g, g.T) and (np.diag(g) == 0).all()
    ratio = g[far] / great[far]
    # a path on the patch graph zig-zags a little: never shorter, rarely much longer
    assert (
        0.98 < np.median(ratio) < 1.08 and np.percentile(ratio, 95) < 1.2 and ratio.min() > 0.9 and ratio.max() < 1.45
    )


def test_start_and_goal_are_opposite(sphere):
    centre = np.full(3, RADIUS)
    a, b = sphere.centres[sphere.start] - centre, sphere.centres[sphere.goal] - centre
    assert a @ b / (np.linalg.norm(a) * np.linalg.norm(b)) < -0.9
    assert a[2] > 0 and a[0] < 0 and a[1] < 0  # on top, towards the smallest x and y


def test_symmetry_orbits_of_a_sphere_and_a_cylinder(sphere, cylinder):
    assert sphere.symmetry().sphere and sphere.symmetry().mesh_rotations == 24
    assert len(set(sphere.symmetry_orbits([]).tolist())) == 1  # every patch alike
    assert len(set(sphere.symmetry_orbits([3, 17]).tolist())) == sphere.n_locations
    sym = cylinder.symmetry()
    assert not sym.sphere and sym.mesh_rotations == 8  # quarter turns about the axis, half turns across


def test_a_symmetry_must_fix_every_landmark(sphere):
    """Each landmark has its own bit: a rotation that swaps two landmarks is no symmetry."""
    import copy

    obj = copy.copy(sphere)
    p = obj.n_locations
    swap = np.arange(p)
    swap[[0, 1]] = [1, 0]
    swap[[2, 3]] = [3, 2]
    obj._symmetry = dataclasses.replace(sphere.symmetry(), sphere=False)
    obj._permutations = [np.arange(p), swap]
    assert len(set(obj.symmetry_orbits([]).tolist())) == p - 2  # 0~1 and 2~3
    assert len(set(obj.symmetry_orbits([0, 1]).tolist())) == p  # the swap moves a landmark
    orbits = obj.symmetry_orbits([7])  # the swap fixes patch 7
    assert orbits[0] == orbits[1] and orbits[2] == orbits[3] and len(set(orbits.tolist())) == p - 2


def test_a_sphere_file_becomes_a_curved_object_of_hand_sized_cells(tmp_path):
    path = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=3, radius=0.1).export(path)  # metres: 20 cm across
    obj = load_object(path)
    assert isinstance(obj, PatchedMesh) and np.allclose(obj.size, 4.0, atol=1e-3)
    mm = tmp_path / "ball_mm.stl"
    trimesh.creation.icosphere(subdivisions=3, radius=100.0).export(mm)
    assert np.allclose(load_object(mm, units="mm").size, 4.0, atol=1e-3)
