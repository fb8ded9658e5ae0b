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
import time
import warnings
from pathlib import Path

import numpy as np
import trimesh

from haptics.files import atomic_write, cache_dir
from haptics.objects.box import BadObject

CONVEX_RATIO = 0.999
"""A mesh whose volume is at least this fraction of its hull's is convex."""
COACD_THRESHOLD = 0.02
"""CoACD's concavity threshold (its default is 0.05): smaller gives more, tighter parts. On a
torus of 5.6 cells, 0.05 gives 9 parts whose surfaces lie up to 0.12 cells (6 mm) from the
mesh; 0.02 gives 19 parts within 0.04 cells (2 mm), in 5 s."""
COACD_SETTINGS = {"threshold": COACD_THRESHOLD, "preprocess_mode": "off", "mcts_iterations": 60, "mcts_nodes": 10}
"""CoACD's settings (seed 0), the convex parts budget (docs/decisions.md, "Convex parts budget"):
the threshold that keeps the parts within ``MAX_SURFACE_DISTANCE`` of the surface on the bunny,
the torus, the mug and the duck; no remeshing first (the importer has made the mesh watertight
and consistently wound; CoACD's voxel remeshing made the duck's parts 5 times slower and twice as
far off; the coarser second try does remesh); a tree search of 60 iterations over 10 nodes (its
defaults: 150 and 20), which finds the same parts in half the time. The parts' hulls are not
simplified: 64 or 128 corners put a snowman's halves 0.2 or 0.15 cells inside its surface."""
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
    given: bool = False
    """The parts are the file's own (an MJCF model's collision geoms), used as given."""

    @property
    def poor(self) -> bool:
        return self.volume_error > MAX_VOLUME_ERROR or self.surface_distance > MAX_SURFACE_DISTANCE

    def describe(self) -> str:
        if self.given:
            return (
                f"{len(self.parts)} convex parts as the file gives them: "
                f"volume off by {100 * self.volume_error:.1f} %, surface within {self.surface_distance:.3f} cells"
            )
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
        try:
            parts, cached = _decompose(mesh), False
        except DecompositionFailed as e:
            raise BadObject(f"its convex parts cannot be worked out: {e}") from e
        _write_cache(path, parts)
    hulls = [trimesh.Trimesh(v, f).convex_hull for v, f in parts]  # what MuJoCo collides
    volume = sum(h.volume for h in hulls)
    out = ConvexParts(
        parts=parts,
        convex=False,
        volume_error=float(abs(volume - mesh.volume) / mesh.volume),
        surface_distance=_surface_distance(mesh, hulls),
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
    # every setting that can shape the parts: the first try's and the coarser second's
    h.update(json.dumps({"settings": COACD_SETTINGS, "coarse": COARSE, "seed": 0}, sort_keys=True).encode())
    return h.hexdigest()[:32]


class DecompositionFailed(RuntimeError):
    """CoACD crashed or gave no parts on a mesh, even after cleaning it."""


COACD_SECONDS = 90.0
"""Longest a decomposition may take before it is stopped and tried with the coarser settings."""
COARSE = {"threshold": 0.05, "max_convex_hull": 24, "mcts_iterations": 60, "mcts_nodes": 10, "preprocess_mode": "on"}
"""CoACD's settings for a second try (after a crash or a time-out): coarser, quicker, preprocessed."""


def _decompose(mesh: trimesh.Trimesh) -> list[tuple[np.ndarray, np.ndarray]]:
    """CoACD's parts of ``mesh``. CoACD runs in a child process: on some inputs (slivers of
    a fraction of a micrometre) it stops the process with a failed C assertion, and on others
    (a LEGO brick's studs) it searches for many minutes; either would take the whole run with
    it. Then it is tried once more with coarser, preprocessed settings."""
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    try:
        return _isolated(v, f, COACD_SETTINGS)
    except DecompositionFailed as first:
        try:
            return _isolated(v, f, COARSE)
        except DecompositionFailed as second:
            raise DecompositionFailed(f"{first}; with coarser settings, {second}") from second


def _isolated(v: np.ndarray, f: np.ndarray, settings: dict) -> list[tuple[np.ndarray, np.ndarray]]:
    import multiprocessing
    import queue

    context = multiprocessing.get_context("spawn")
    results = context.Queue()
    child = context.Process(target=_run_coacd, args=(v, f, settings, results), daemon=True)
    child.start()
    parts, crashed = None, False
    deadline = time.monotonic() + COACD_SECONDS
    try:
        while parts is None and time.monotonic() < deadline:
            try:
                parts = results.get(timeout=0.25)
            except queue.Empty:
                if not child.is_alive() and results.empty():
                    crashed = True
                    break
    finally:
        child.join(timeout=1.0)
        if child.is_alive():
            child.kill()
            child.join()
    if parts is None:
        if crashed:
            raise DecompositionFailed(f"CoACD stopped its process (exit code {child.exitcode})")
        raise DecompositionFailed(f"CoACD took more than {COACD_SECONDS:g} s")
    if not parts:
        raise DecompositionFailed("CoACD gave no parts")
    return parts


def _run_coacd(v: np.ndarray, f: np.ndarray, settings: dict, results) -> None:
    """In the child process: CoACD's decomposition, put on ``results``."""
    import coacd

    coacd.set_log_level("error")
    out = coacd.run_coacd(coacd.Mesh(v, f), seed=0, **settings)
    results.put([(np.asarray(pv, dtype=np.float64), np.asarray(pf, dtype=np.int64)) for pv, pf in out])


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


def _surface_distance(mesh: trimesh.Trimesh, hulls: list[trimesh.Trimesh]) -> float:
    """Largest distance from the mesh's surface (up to ``CHECK_POINTS`` face centres) to the
    nearest part's surface (the parts' ``hulls``): one query against all of them at once."""
    step = max(1, len(mesh.faces) // CHECK_POINTS)
    points = mesh.triangles_center[::step]
    offsets = np.cumsum([0] + [len(h.vertices) for h in hulls[:-1]])
    vertices = np.concatenate([h.vertices for h in hulls])
    faces = np.concatenate([h.faces + o for h, o in zip(hulls, offsets, strict=True)])
    _, dist, _ = trimesh.proximity.closest_point(trimesh.Trimesh(vertices, faces, process=False), points)
    return float(dist.max())


def given_parts(mesh: trimesh.Trimesh, parts: list[tuple[np.ndarray, np.ndarray]]) -> ConvexParts:
    """The parts a file gives (units: cells, the frame of ``mesh``), checked like CoACD's.

    MuJoCo collides each part as its hull, so the volume compared is the hulls'."""
    hulls = [trimesh.Trimesh(v, f).convex_hull for v, f in parts]
    volume = sum(h.volume for h in hulls)
    hull = mesh.convex_hull
    return ConvexParts(
        parts=[(np.asarray(h.vertices, dtype=np.float64), np.asarray(h.faces, dtype=np.int64)) for h in hulls],
        convex=False,
        volume_error=float(abs(volume - mesh.volume) / mesh.volume),
        surface_distance=_surface_distance(mesh, hulls),
        hull_excess=float(hull.volume / mesh.volume - 1.0),
        cached=False,
        given=True,
    )
