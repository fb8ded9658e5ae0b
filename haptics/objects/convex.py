"""Convex parts for collision: MuJoCo collides a mesh geom as its convex hull.

A convex mesh is its own hull and collides as one geom. A concave one is decomposed by CoACD
(approximate convex decomposition) into parts, once per mesh: the parts are cached under
the cache folder (``haptics.files.cache_dir``) by a hash of the mesh and the settings, and checked
against the mesh (volume, and how far the mesh's surface lies from the parts' surfaces), so
that a concave object is never explored as its hull.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import warnings
from pathlib import Path

import numpy as np
import trimesh

from haptics.files import atomic_write, cache_dir

CONVEX_RATIO = 0.999
"""A mesh whose volume is at least this fraction of its hull's is convex."""
COACD_THRESHOLD = 0.02
"""CoACD's concavity threshold (its default is 0.05): smaller gives more, tighter parts. On a
torus of 5.6 cells, 0.05 gives 9 parts whose surfaces lie up to 0.12 cells (6 mm) from the
mesh; 0.02 gives 19 parts within 0.04 cells (2 mm), in 5 s."""
MAX_VOLUME_ERROR = 0.05
"""Relative volume difference between parts and mesh above which the decomposition is reported as poor."""
MAX_SURFACE_DISTANCE = 0.05
"""Distance, in cells, from the mesh's surface to the parts' above which the decomposition is poor."""
CHECK_POINTS = 2000


@dataclasses.dataclass(frozen=True)
class ConvexParts:
    """The convex pieces an object collides as, and how well they match it."""

    parts: list[tuple[np.ndarray, np.ndarray]]
    """``(vertices [v, 3], faces [f, 3])`` of each part, in the mesh's units."""
    convex: bool
    """The mesh was convex: one part, the mesh itself."""
    volume_error: float
    """``|sum of part volumes - mesh volume| / mesh volume``."""
    surface_distance: float
    """Largest distance from sampled mesh surface points to the nearest part's surface."""
    hull_excess: float
    """``hull volume / mesh volume - 1``: how wrong colliding with the hull would be."""
    cached: bool
    """Read from the cache (True) or computed now."""

    @property
    def poor(self) -> bool:
        return self.volume_error > MAX_VOLUME_ERROR or self.surface_distance > MAX_SURFACE_DISTANCE

    def describe(self) -> str:
        if self.convex:
            return "one mesh geom (convex: its hull is exact)"
        source = "cached" if self.cached else "computed now"
        return (
            f"{len(self.parts)} convex parts (CoACD, {source}): volume off by {100 * self.volume_error:.1f} %, "
            f"surface within {self.surface_distance:.3f} cells; its hull would add {100 * self.hull_excess:.0f} %"
        )


def convex_parts(mesh: trimesh.Trimesh, cache: Path | None = None) -> ConvexParts:
    """The parts ``mesh`` (units: cells) collides as: itself if convex, else CoACD's, cached."""
    hull = mesh.convex_hull
    excess = float(hull.volume / mesh.volume - 1.0)
    if mesh.volume >= CONVEX_RATIO * hull.volume:
        return ConvexParts([(mesh.vertices.copy(), mesh.faces.copy())], True, 0.0, 0.0, excess, False)
    cache = cache_dir("coacd") if cache is None else cache
    key = _key(mesh)
    path = cache / f"{key}.npz"
    parts, cached = _read_cache(path), True
    if parts is None:
        parts, cached = _decompose(mesh), False
        _write_cache(path, parts)
    volume = sum(trimesh.Trimesh(v, f).convex_hull.volume for v, f in parts)
    out = ConvexParts(
        parts=parts,
        convex=False,
        volume_error=float(abs(volume - mesh.volume) / mesh.volume),
        surface_distance=_surface_distance(mesh, parts),
        hull_excess=excess,
        cached=cached,
    )
    if out.poor:
        warnings.warn(f"a poor convex decomposition: {out.describe()}", stacklevel=2)
    return out


def _key(mesh: trimesh.Trimesh) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    h.update(json.dumps({"threshold": COACD_THRESHOLD, "seed": 0}).encode())
    return h.hexdigest()[:32]


def _decompose(mesh: trimesh.Trimesh) -> list[tuple[np.ndarray, np.ndarray]]:
    import coacd

    coacd.set_log_level("error")
    out = coacd.run_coacd(coacd.Mesh(mesh.vertices, mesh.faces), threshold=COACD_THRESHOLD, seed=0)
    return [(np.asarray(v, dtype=np.float64), np.asarray(f, dtype=np.int64)) for v, f in out]


def _read_cache(path: Path) -> list[tuple[np.ndarray, np.ndarray]] | None:
    if not path.is_file():
        return None
    try:
        with np.load(path) as z:
            n = int(z["n"])
            return [(z[f"v{i}"], z[f"f{i}"]) for i in range(n)]
    except Exception as e:  # a truncated or foreign file: decompose again
        warnings.warn(f"{path}: unreadable cached decomposition ({type(e).__name__}); computing it again", stacklevel=3)
        return None


def _write_cache(path: Path, parts) -> None:
    arrays = {"n": np.array(len(parts))}
    for i, (v, f) in enumerate(parts):
        arrays[f"v{i}"], arrays[f"f{i}"] = v, f
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    atomic_write(path, buffer.getvalue())


def _surface_distance(mesh: trimesh.Trimesh, parts) -> float:
    step = max(1, len(mesh.faces) // CHECK_POINTS)
    points = mesh.triangles_center[::step]
    best = np.full(len(points), np.inf)
    for v, _ in parts:
        hull = trimesh.Trimesh(v).convex_hull
        _, dist, _ = trimesh.proximity.closest_point(hull, points)
        best = np.minimum(best, dist)
    return float(best.max())
