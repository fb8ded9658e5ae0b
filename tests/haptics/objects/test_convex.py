"""Convex parts for collision: a concave mesh decomposed (CoACD, or the voxel-box fallback), checked
both ways against it and cached; a convex one is its own."""

import warnings

import manifold3d
import numpy as np
import pytest
import trimesh

from haptics.objects import convex, voxels
from haptics.objects.convex import ConvexParts, convex_parts, given_parts


def _solid(*boxes: tuple[tuple[float, float, float], tuple[float, float, float]]) -> trimesh.Trimesh:
    """The union of axis-aligned boxes ``(low, high)``, one closed mesh (cells)."""
    cubes = [manifold3d.Manifold.cube(np.subtract(hi, lo).tolist()).translate(list(lo)) for lo, hi in boxes]
    out = manifold3d.Manifold.batch_boolean(cubes, manifold3d.OpType.Add).to_mesh()
    return trimesh.Trimesh(np.asarray(out.vert_properties[:, :3], dtype=np.float64), np.asarray(out.tri_verts))


L_SHAPE = (((0, 0, 0), (2, 1, 1)), ((0, 0, 1), (1, 1, 2)))
"""Two unit-thick boxes: 3 cells of volume; its hull, the prism over the L's profile, 3.5."""
EXACT = 1e-9
"""Volumes and distances that are exact up to rounding (boxes on the voxels' own grid)."""


def _convex(part: tuple[np.ndarray, np.ndarray]) -> bool:
    v, f = part
    mesh = trimesh.Trimesh(v, f)
    return mesh.is_watertight and abs(mesh.volume - mesh.convex_hull.volume) <= 1e-9 * mesh.convex_hull.volume


def test_an_l_is_decomposed_by_coacd_within_tolerance_and_cached_with_its_method(tmp_path):
    ell = _solid(*L_SHAPE)
    first = convex_parts(ell, cache=tmp_path)
    assert first.method == "CoACD" and not first.convex and not first.cached and not first.poor
    assert first.hull_excess == pytest.approx(3.5 / 3 - 1)
    assert len(first.parts) >= 2 and all(_convex(p) for p in first.parts)
    assert first.volume_error < 0.01 and first.surface_distance < 0.01 and first.proud_distance < 0.01
    again = convex_parts(ell, cache=tmp_path)
    assert again.cached and again.method == first.method and again.describe().endswith(first.describe()[-40:])
    assert [a.tobytes() for p in again.parts for a in p] == [a.tobytes() for p in first.parts for a in p]
    assert (again.volume_error, again.surface_distance, again.proud_distance) == (
        first.volume_error,
        first.surface_distance,
        first.proud_distance,
    )
    (cached,) = tmp_path.glob("*.npz")
    cached.write_bytes(b"not an npz")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        redone = convex_parts(ell, cache=tmp_path)
    assert not redone.cached and any("unreadable cached decomposition" in str(w.message) for w in caught)
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    assert convex_parts(sphere, cache=tmp_path).convex


def test_coacd_gives_the_same_parts_on_one_thread_as_on_every_core(monkeypatch):
    ell = _solid(*L_SHAPE)
    runs = []
    for threads in (1, None):
        monkeypatch.setattr(convex, "COACD_THREADS", threads)
        runs.append([a.tobytes() for p in convex._coacd(ell) for a in p])
    assert runs[0] == runs[1]


@pytest.mark.parametrize(
    ("setting", "value", "why"),
    [
        ("COACD_SETTINGS", {"no_such_setting": 1}, "CoACD stopped its process"),  # dies before it answers
        ("COACD_CPU_SECONDS", 1, "CoACD used up its 1 s of CPU"),  # the L needs less, the torus more
    ],
)
def test_a_coacd_failure_falls_back_to_voxel_boxes_that_fit(tmp_path, monkeypatch, setting, value, why):
    monkeypatch.setattr(convex, setting, value)
    if setting == "COACD_CPU_SECONDS":
        mesh = trimesh.creation.torus(major_radius=2.0, minor_radius=0.7, major_sections=40, minor_sections=20)
        volume = 2 * np.pi**2 * 2.0 * 0.7**2  # the round torus the mesh approximates
        tolerance = 0.03  # its 40 x 20 facets (1.9 %) and the voxels' staircase
    else:
        mesh, volume, tolerance = _solid(*L_SHAPE), 3.0, EXACT  # the voxels fit the L exactly
    out = convex_parts(mesh, cache=tmp_path)
    assert out.method.startswith(f"voxel boxes of 0.1 cells (fallback: {why}") and "fallback" in out.describe()
    assert all(_convex(p) for p in out.parts) and len(out.parts) <= voxels.MAX_BOXES
    assert abs(convex._union(out.parts).volume - volume) <= tolerance * volume
    assert not out.poor and out.surface_distance <= convex.MAX_SURFACE_DISTANCE
    assert out.proud_distance <= np.sqrt(3) / 2 * 0.1  # a voxel's centre is inside
    again = convex_parts(mesh, cache=tmp_path)
    assert again.cached and again.method == out.method and len(again.parts) == len(out.parts)


def test_the_l_s_voxel_boxes_are_the_l_exactly():
    ell = _solid(*L_SHAPE)
    parts, pitch = voxels.voxel_boxes(ell, 0.1)
    low = np.array([v.min(axis=0) for v, _ in parts])
    high = np.array([v.max(axis=0) for v, _ in parts])
    assert pitch == 0.1 and len(parts) == 2  # the first voxel grows the 2 x 1 x 1 bar, the next the cube above it
    assert np.allclose(sorted(map(tuple, np.round(low, 9))), [(0, 0, 0), (0, 0, 1)], atol=EXACT)
    assert np.allclose(sorted(map(tuple, np.round(high, 9))), [(1, 1, 2), (2, 1, 1)], atol=EXACT)


def test_voxel_centres_inside_the_mesh_are_those_a_ray_test_finds():
    torus = trimesh.creation.torus(major_radius=2.0, minor_radius=0.7, major_sections=24, minor_sections=12)
    pitch = 0.25
    solid, origin = voxels._voxels(torus, pitch)
    centres = origin + np.argwhere(np.ones(solid.shape, bool)) * pitch
    assert np.array_equal(solid.ravel(), torus.contains(centres))


def test_parts_standing_proud_of_a_u_are_found_by_the_check_both_ways():
    # A U: a 4 x 1 x 1 base and two 1 x 1 x 0.5 prongs; its notch is 2 wide and 0.5 deep.
    u = _solid(((0, 0, 0), (4, 1, 1)), ((0, 0, 1), (1, 1, 1.5)), ((3, 0, 1), (4, 1, 1.5)))
    hull = u.convex_hull  # the 4 x 1 x 1.5 box, across the notch
    out = given_parts(u, [(np.asarray(hull.vertices), np.asarray(hull.faces))])
    # The lid over the notch's middle stands the notch's depth above its floor, and the floor's
    # middle lies as far below the lid (or from the box's front and back).
    assert out.proud_distance == pytest.approx(0.5, abs=EXACT)
    assert out.surface_distance == pytest.approx(0.5, abs=1e-3)
    assert out.volume_error == pytest.approx(6.0 / 5.0 - 1, abs=1e-9)  # 4 x 1.5 against 4 + 2 x 0.5
    assert out.poor and any("0.500 cells proud" in flaw for flaw in out.flaws())
    assert out.describe().startswith("1 convex part as the file gives them: ")
    pieces = given_parts(u, [(np.asarray(b.vertices), np.asarray(b.faces)) for b in _boxes_of_u()])
    assert not pieces.poor and pieces.proud_distance < EXACT and pieces.describe().startswith("3 convex parts")


def test_coacd_parts_standing_proud_are_replaced_by_voxel_boxes_that_fit(tmp_path, monkeypatch):
    u = _solid(((0, 0, 0), (4, 1, 1)), ((0, 0, 1), (1, 1, 1.5)), ((3, 0, 1), (4, 1, 1.5)))
    hull = u.convex_hull  # as CoACD gave a scanned frying pan a hull across its hollow
    monkeypatch.setattr(convex, "_coacd", lambda mesh: [(np.asarray(hull.vertices), np.asarray(hull.faces))])
    out = convex_parts(u, cache=tmp_path)
    why = "CoACD fit poorly: the parts stand 0.500 cells proud of the surface"
    assert out.method == f"voxel boxes of 0.1 cells (fallback: {why})" and not out.poor
    assert out.proud_distance < EXACT and abs(convex._union(out.parts).volume - 5.0) < EXACT  # on the voxels' grid


def _boxes_of_u() -> list[trimesh.Trimesh]:
    return [
        trimesh.creation.box(bounds=((0, 0, 0), (4, 1, 1))),
        trimesh.creation.box(bounds=((0, 0, 1), (1, 1, 1.5))),
        trimesh.creation.box(bounds=((3, 0, 1), (4, 1, 1.5))),
    ]


def test_a_thin_bowl_s_volume_error_spread_thinner_than_the_layer_is_not_poor():
    thin = ConvexParts([], False, 0.14, 0.03, 4.0, False, proud_distance=0.03, volume_layer=0.008)
    thick = ConvexParts([], False, 0.14, 0.03, 4.0, False, proud_distance=0.03, volume_layer=0.02)
    assert not thin.poor and thick.poor and thick.flaws() == ["the volume is off by 14.0 %"]


def test_a_poor_fit_still_used_warns_in_one_line_of_its_own_words(tmp_path, monkeypatch):
    monkeypatch.setattr(convex, "COACD_SETTINGS", {"no_such_setting": 1})
    monkeypatch.setattr(convex, "VOXEL_PITCHES", (0.4,))  # the ring's 0.6-cell tube in 0.4-cell voxels
    ring = trimesh.creation.torus(major_radius=2.0, minor_radius=0.3, major_sections=24, minor_sections=12)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = convex_parts(ring, cache=tmp_path)
    (warning,) = [w for w in caught if issubclass(w.category, UserWarning)]
    message = str(warning.message)
    assert issubclass(warning.category, convex.PoorFit) and out.poor and "\n" not in message
    assert message.startswith(f"the object's {len(out.parts)} convex parts (voxel boxes of 0.4 cells (fallback: CoACD")


def test_coacd_runs_apart_so_a_crash_or_a_hang_is_an_error_not_the_end_of_the_run(monkeypatch):
    torus = trimesh.creation.torus(major_radius=2.0, minor_radius=0.6)
    v, f = np.asarray(torus.vertices), np.asarray(torus.faces)
    with pytest.raises(convex.DecompositionFailed, match="stopped its process"):
        convex._isolated(v, f, {"no_such_setting": 1})  # the child dies before it answers
    monkeypatch.setattr(convex, "COACD_WALL_SECONDS", 0.01)
    with pytest.raises(convex.DecompositionFailed, match=r"did not finish in 0\.01 s"):
        convex._isolated(v, f, {"threshold": 0.02})
