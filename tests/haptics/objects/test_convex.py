"""Convex parts for collision: a concave mesh decomposed, checked and cached; a convex one is its own."""

import warnings

import numpy as np
import pytest
import trimesh

from haptics.objects.convex import convex_parts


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


def test_coacd_runs_apart_so_a_crash_or_a_hang_is_an_error_not_the_end_of_the_run(monkeypatch):
    from haptics.objects import convex

    torus = trimesh.creation.torus(major_radius=2.0, minor_radius=0.6)
    v, f = np.asarray(torus.vertices), np.asarray(torus.faces)
    with pytest.raises(convex.DecompositionFailed, match="stopped its process"):
        convex._isolated(v, f, {"no_such_setting": 1})  # the child dies before it answers
    monkeypatch.setattr(convex, "COACD_SECONDS", 0.01)
    with pytest.raises(convex.DecompositionFailed, match="took more than"):
        convex._isolated(v, f, {"threshold": 0.02})
