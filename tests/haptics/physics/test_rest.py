"""Where a flat pad rests on convex parts (``PadRest``), and nearest points on a mesh
(``SurfaceIndex``), against answers worked out independently: by hand for planes and wedges, by
brute force over every triangle for nearest points."""

import numpy as np
import pytest
import trimesh

from haptics.physics.surface import MERGE, PadRest, SurfaceIndex, closest_on_triangles

HALF = 0.0225  # the pad's half side, metres
UP, DOWN = 0.0125, 0.005


def box(lo, hi):
    b = trimesh.creation.box(bounds=np.array([lo, hi], dtype=np.float64))
    return b.vertices, b.faces


def wedge(slope: float, side: float):
    """The convex solid under the plane ``z = side * slope * x`` for ``side * x`` in [0, 0.1]."""
    x = np.array([0.0, 0.1]) * side
    top = x * side * slope
    v = [(xi, y, z) for xi, zt in zip(x, top, strict=True) for y in (-0.1, 0.1) for z in (-0.05, zt)]
    hull = trimesh.Trimesh(np.array(v)).convex_hull
    return hull.vertices, hull.faces


def frame(turn: float = 0.0) -> np.ndarray:
    """The pad's frame: heading turned ``turn`` radians about +z, normal +z."""
    c, s = np.cos(turn), np.sin(turn)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def heights(parts, feet, turn=0.0):
    rest = PadRest(parts, HALF, UP, DOWN)
    feet = np.asarray(feet, dtype=np.float64).reshape(-1, 3)
    return rest.heights(feet, np.repeat(frame(turn)[None], len(feet), axis=0))


def test_over_a_flat_top_the_pad_rests_on_it_within_reach_and_not_beyond():
    slab = [box([-0.2, -0.2, -0.1], [0.2, 0.2, 0.0])]
    got = heights(slab, [[0, 0, -0.003], [0.05, 0.02, 0.002], [0, 0, 0.02], [0, 0, -0.01]])
    # 3 mm up to the top; 2 mm down to it; 20 mm above: nothing within reach under it (0); 10 mm
    # inside: 10 mm up
    np.testing.assert_allclose(got, [0.003, -0.002, 0.0, 0.01], atol=1e-12)


def test_in_a_v_the_pad_rests_on_both_slopes_at_its_edges_or_at_its_corners_when_turned():
    slope = np.tan(np.radians(10.0))
    valley = [wedge(slope, 1.0), wedge(slope, -1.0)]  # z = |x| tan 10 degrees, in two convex parts
    np.testing.assert_allclose(heights(valley, [0, 0, 0]), [HALF * slope], rtol=1e-9)
    # turned 45 degrees, a corner of the square reaches sqrt(2) further across the valley
    np.testing.assert_allclose(heights(valley, [0, 0, 0], np.pi / 4), [np.sqrt(2) * HALF * slope], rtol=1e-9)
    # off-centre by 5 mm: the far edge is 5 mm further up the slope
    np.testing.assert_allclose(heights(valley, [0.005, 0, 0]), [(HALF + 0.005) * slope], rtol=1e-9)


def test_a_wall_through_the_footprint_stops_the_pad_at_the_limit_and_an_overhang_is_ignored():
    floor = box([-0.2, -0.2, -0.1], [0.2, 0.2, 0.0])
    wall = box([0.015, -0.2, -0.1], [0.2, 0.2, 0.1])  # rises through the pad's +x edge
    overhang = box([-0.2, -0.2, 0.03], [0.2, 0.2, 0.05])  # wholly above the reach
    np.testing.assert_allclose(heights([floor, wall], [0, 0, 0]), [UP])
    np.testing.assert_allclose(heights([floor, overhang], [0, 0, 0]), [0.0], atol=1e-12)
    # beyond the pad's edge the wall does not count
    np.testing.assert_allclose(heights([floor, box([0.03, -0.2, -0.1], [0.2, 0.2, 0.1])], [0, 0, 0]), [0.0], atol=1e-12)


@pytest.mark.parametrize("offset", [0.0, 0.0005, 0.003, 0.03])
def test_nearest_points_are_the_nearest_of_all_triangles(offset):
    """Against brute force over every triangle: never further than trimesh's tie tolerance
    (two triangles within ``MERGE`` of each other: the one facing the point), never nearer."""
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=0.1)
    mesh = trimesh.graph.smooth_shade(mesh)
    index = SurfaceIndex(mesh)
    rng = np.random.default_rng(0)
    points = mesh.vertices[rng.integers(len(mesh.vertices), size=200)] + rng.normal(scale=offset, size=(200, 3))
    close, dist, tri = index.closest(points)
    every, _ = closest_on_triangles(index.triangles[None], points[:, None])
    best = ((points[:, None] - every) ** 2).sum(axis=2).min(axis=1)
    assert (dist**2 - best > -1e-15).all() and (dist**2 - best < MERGE).all()
    np.testing.assert_allclose(np.linalg.norm(points - close, axis=1), dist, atol=1e-12)
    # the nearest point lies on its triangle
    _, (s, t) = closest_on_triangles(index.triangles[tri], close)
    assert (s >= -1e-9).all() and (t >= -1e-9).all() and (s + t <= 1 + 1e-9).all()
    _, ref_dist, _ = trimesh.proximity.closest_point(mesh, points)  # the same rule, within its tolerance
    assert (np.abs(dist**2 - ref_dist**2) < MERGE).all()
