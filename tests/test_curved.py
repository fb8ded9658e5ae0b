"""Curved objects: patches, convex parts, the physical hand walking a sphere and a cylinder."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import warnings

import numpy as np
import pytest
import scipy.sparse
import scipy.sparse.csgraph
import trimesh

from haptics import actions as act
from haptics.convex import convex_parts
from haptics.curved import CurvedWorld, SurfaceHands
from haptics.mesh import load_object
from haptics.patches import PatchedMesh

RADIUS = 2.0  # cells


@pytest.fixture(scope="module")
def sphere() -> PatchedMesh:
    return PatchedMesh(trimesh.creation.icosphere(subdivisions=4, radius=RADIUS), "sphere")


@pytest.fixture(scope="module")
def cylinder() -> PatchedMesh:
    return PatchedMesh(trimesh.creation.cylinder(radius=1.5, height=3.0, sections=64), "cylinder")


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


def test_a_concave_mesh_is_decomposed_checked_and_cached(tmp_path):
    torus = trimesh.creation.torus(major_radius=2.0, minor_radius=0.7, major_sections=20, minor_sections=10)
    first = convex_parts(torus, cache=tmp_path)
    assert not first.convex and not first.cached and len(first.parts) > 3
    assert first.hull_excess > 0.3  # its hull would fill the hole
    assert first.volume_error < 0.05 and first.surface_distance < 0.08
    for v, _ in first.parts:  # every part is convex
        hull = trimesh.Trimesh(v).convex_hull
        assert hull.volume > 0
    again = convex_parts(torus, cache=tmp_path)
    assert again.cached and len(again.parts) == len(first.parts)
    assert all(np.array_equal(a[0], b[0]) for a, b in zip(first.parts, again.parts, strict=True))
    (cached,) = tmp_path.glob("*.npz")
    cached.write_bytes(b"not an npz")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        redone = convex_parts(torus, cache=tmp_path)
    assert not redone.cached and any("unreadable cached decomposition" in str(w.message) for w in caught)
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    assert convex_parts(sphere, cache=tmp_path).convex


def test_a_sphere_file_becomes_a_curved_object_of_hand_sized_cells(tmp_path):
    path = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=3, radius=0.1).export(path)  # metres: 20 cm across
    obj = load_object(path)
    assert isinstance(obj, PatchedMesh) and np.allclose(obj.size, 4.0, atol=1e-3)
    mm = tmp_path / "ball_mm.stl"
    trimesh.creation.icosphere(subdivisions=3, radius=100.0).export(mm)
    assert np.allclose(load_object(mm, units="mm").size, 4.0, atol=1e-3)


def _hands(obj, n=1):
    return SurfaceHands(obj, [[] for _ in range(n)])


def test_the_hand_walks_a_sphere_feeling_each_move_and_cannot_bend(sphere):
    """On a sphere of radius 2 cells a straight finger hangs in the air and meets the surface
    at about 30 degrees of bend: translations and turns are possible, bendings are not."""
    hands = _hands(sphere, 4)
    cell = hands.cell
    rng = np.random.default_rng(0)
    hands.place_poses([hands.pose_at(sphere.centres[p] * cell, rng.uniform(0, 6)) for p in (0, 10, 20, 30)], range(4))
    assert (hands.contacts == [1, 0]).all()
    moved = felt = bends = 0
    for _ in range(40):
        a = rng.integers(len(act.ARTICULATED), size=4)
        before = [p.pos.copy() for p in hands.poses]
        for b, out in enumerate(hands.act(a)):
            if a[b] in (act.BEND_FINGER, act.BEND_PALM, act.UNBEND_FINGER, act.UNBEND_PALM):
                bends += 1
                assert not out.allowed
                continue
            moved += out.allowed
            felt += out.slip == a[b]
            if out.allowed and a[b] in (act.FORWARD, act.BACK, act.LEFT, act.RIGHT):
                hop = np.linalg.norm(hands.poses[b].pos - before[b]) / cell
                assert 0.95 < hop < 1.05
                r = np.linalg.norm(hands.poses[b].pos / cell - RADIUS) - hands.pad_half / cell
                assert abs(r - RADIUS) < 0.01  # still on the sphere
    assert bends > 20 and moved >= 0.95 * (160 - bends) and felt == moved


def test_the_location_is_the_patch_under_the_palm(sphere):
    hands = _hands(sphere, 1)
    cell = hands.cell
    hands.place_poses([hands.pose_at(sphere.centres[7] * cell, 0.3)], [0])
    for a in [act.FORWARD, act.LEFT, act.FORWARD, act.ROTATE_CW, act.FORWARD, act.BACK]:
        (out,) = hands.act(np.array([a]))
        assert out.allowed
        site = hands.poses[0].pos / cell
        assert out.location == sphere.patch_at(site)  # the patch below the palm's centre


def test_at_a_cylinder_rim_the_finger_bends_over_the_edge(cylinder):
    """The rim is a right-angled edge: as on a box, a finger past it bends down onto the side."""
    hands = _hands(cylinder, 1)
    cell = hands.cell
    top = np.array([1.5 + 1.0, 1.5, 3.0]) * cell  # half a cell in from the rim (x = 3), heading +x
    hands.place_poses([hands.pose_at(top, 0.0)], [0])
    assert tuple(hands.contacts[0]) == (1, 0)
    (out,) = hands.act(np.array([act.BEND_FINGER]))
    assert out.allowed and out.bent == 1 and out.contacts == (1, 1) and out.slip == act.BEND_FINGER
    (out,) = hands.act(np.array([act.UNBEND_FINGER]))
    assert out.allowed and out.bent == 0 and out.contacts == (1, 0) and out.slip == act.UNBEND_FINGER
    (out,) = hands.act(np.array([act.FORWARD]))  # the palm would leave the top: nothing holds the hand
    assert not out.allowed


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


def run(*args):
    return subprocess.run([sys.executable, "-m", "haptics.cli", *args], capture_output=True, text=True)


def test_explore_and_mesh_info_on_a_sphere_file(tmp_path):
    path = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=3, radius=0.1).export(path)
    r = run("mesh-info", str(path), "--json")
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["kind"] == "curved" and info["convex"] and info["locations"] == 50
    assert info["reachable_locations"] == 50 and info["states"] is None
    r = run(
        "explore", "--object", str(path), "--world", "mujoco", "--seeds", "2", "--steps", "60",
        "--heldout-steps", "30", "--window", "30", "--landmarks", "3", "--json", "--quiet",
        "--record", str(tmp_path / "ball.rrd"),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["physics"]["faults"] == 0 and summary["physics"]["allowed"] > 0
    assert np.isclose(summary["chance"]["p_max"], 1 / 50)
    assert (tmp_path / "ball.rrd").stat().st_size > 0
    for command in (["explore", "--object", str(path)], ["graph", "--object", str(path)]):
        r = run(*command)
        assert r.returncode == 2 and "curved" in r.stderr and len(r.stderr.strip().splitlines()) == 1
