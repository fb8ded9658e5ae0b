"""Convex parts for collision: MuJoCo collides a mesh geom as its convex hull.

A convex mesh is its own hull and collides as one geom. A concave one is decomposed once: by
CoACD (approximate convex decomposition) in a child process with a budget of work and of CPU
time, or, where CoACD fails or fits poorly, by the solid's voxels merged into boxes, which always
succeeds. Either is checked against the mesh both ways (how far the mesh's surface lies from the
parts', how far the parts stand proud of the mesh, and the volume), so that a concave object is
never explored as its hull; the parts, the method and its figures are cached under the cache
folder (``haptics.files.cache_dir``) by a hash of the mesh and of every setting.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
import signal
import time
import warnings
from pathlib import Path

import numpy as np
import trimesh

from haptics.files import atomic_write, cache_dir
from haptics.objects.voxels import MAX_BOXES, MAX_VOXELS, VOXELS_PER_BOX, voxel_boxes

CONVEX_RATIO = 0.999
"""A mesh whose volume is at least this fraction of its hull's is convex."""

# -- what a decomposition must achieve (docs/decisions.md, "Convex parts budget") -------------

MAX_SURFACE_DISTANCE = 0.1
"""Cells (5 mm): a decomposition is poor when the mesh's surface lies further than this from the
parts', or the parts stand further than this proud of the mesh."""
MAX_VOLUME_ERROR = 0.1
"""A decomposition is poor when its volume is off by more than this fraction of the mesh's..."""
MAX_VOLUME_LAYER = 0.01
"""...and by more than a layer this thick (cells: 0.5 mm) over the mesh's whole surface: the white
bowl's parts, within 0.044 cells of its surface both ways, are 13.8 % off in volume, a layer of
0.4 mm, which the hand cannot feel."""
CHECK_POINTS = 10_000
"""Points sampled (seed 0) on the mesh's surface, and on the parts', for the distances both ways."""

# -- CoACD: the work asked of it, and its budget ----------------------------------------------

COACD_DISTANCE = 0.04
"""Cells (2 mm): the concavity asked of CoACD, as a distance. CoACD scales a mesh to span
[-1, 1] along its longest side, so its threshold is this over half that side
(``coacd_threshold``): 0.02 on an object 4 cells long, 0.048 on a can 1.7 cells tall."""
COACD_THRESHOLDS = (0.02, 0.1)
"""The range CoACD's threshold is kept in. CoACD does the same work on a mesh at any size, and
its work grows fast below 0.02: the bunny's 146 parts take 22-26 s at 0.02; at a search of 30
iterations, 241 took 29 s at 0.015 and 507 took 50 s at 0.01 (the duck: 96 s). A larger object's
parts are as far off as its size makes them, and the check says so."""
COACD_SETTINGS = {"preprocess_mode": "off", "mcts_iterations": 60, "mcts_nodes": 10, "seed": 0}
"""CoACD's other settings: no remeshing first (the importer has made the mesh watertight and
consistently wound; CoACD's voxel remeshing made the duck's parts 5 times slower and twice as far
off); a tree search of 60 iterations over 10 nodes (its defaults: 150 and 20), which finds the
same parts in half the time. 30 saved a quarter more on the bowl, but do not shorten CoACD's long
tail: a snowman took more than 120 s at 30 iterations and 3.8 s at 60. The parts' hulls are not
simplified: 64 or 128 corners put a snowman's halves 0.2 or 0.15 cells inside its surface."""
SIMPLIFY_TOLERANCE = 0.02
"""Cells (1 mm): CoACD decomposes the mesh simplified by manifold3d (edges collapsed where they
move the surface less than this; a solid stays a solid), and its parts are checked against the
full mesh: a scanned can's 2 672 faces become 436, CoACD's time falls from 36 to 17 s, the fit
stays within 0.05 cells."""
SIMPLIFY_GAIN = 0.75
"""The simplified mesh is decomposed only when it has at most this fraction of the faces: where it
saves few (a smooth snowman: 2 052 faces to 1 900) it only moves vertices, and CoACD's search is
chaotic under that (the snowman: 12 s as given, 42 s simplified)."""
COACD_CPU_SECONDS = 40
"""CPU seconds (of all the child's threads, from its start: ``RLIMIT_CPU``) after which CoACD is
stopped and the fallback is used. The meshes of docs/decisions.md need 4 to 24 s (the bunny), the
differential's pinion (its teeth) 48 s, and gets boxes that fit; one that uses it all is imported
in about 55 s (the rest of an import: 3 to 8 s, the fallback: 2 to 5 s). The same work takes the
same CPU time, to 14 %, with every core busy as on a quiet machine."""
COACD_THREADS: int | None = None
"""OpenMP threads of the CoACD child (None: OpenMP's default, one per core); the parts are the same
bytes on 1, 2 or 4."""
COACD_WALL_SECONDS = 10 * COACD_CPU_SECONDS
"""Wall seconds after which a child that has not used its CPU budget is stopped: a last resort
against a child that hangs without computing; one that computes meets its CPU limit first unless
it gets less than a tenth of a core."""

# -- the fallback -----------------------------------------------------------------------------

VOXEL_PITCHES = (0.1, 0.07, 0.05)
"""Cells: the voxels of the fallback, tried in turn until the boxes fit. A voxel is solid when its
centre is inside the mesh, so each surface lies within half a voxel's diagonal of the other (0.087,
0.061, 0.043 cells) where the solid is thicker than a voxel: 0.1 fits the bowl, the duck and the
torus; the bunny's ears and a frying pan's 3 mm wall need 0.07."""
BOXES_BETTER = 0.5
"""Where CoACD's parts and the fallback's boxes both fit poorly, the boxes are used only when they
are at most this fraction as far beyond the tolerances: they are many, and a staircase. The bunny
read at 2 m (39.5 cells): CoACD's 146 parts stand 0.455 cells proud, 988 boxes of 0.57 cells lie
0.44 off: CoACD's are kept."""


class DecompositionFailed(RuntimeError):
    """CoACD crashed, used up its budget or gave no parts."""


class PoorFit(UserWarning):
    """Convex parts used although they fit the mesh worse than the tolerances (one line)."""


@dataclasses.dataclass(frozen=True)
class ConvexParts:
    """The convex pieces an object collides as, how they were had, and how well they match it."""

    parts: list[tuple[np.ndarray, np.ndarray]]
    """``(vertices [v, 3], faces [f, 3])`` of each part, in the mesh's units."""
    convex: bool
    """The mesh was convex: one part, the mesh itself."""
    volume_error: float
    """``|volume of the parts' union - mesh volume| / mesh volume``."""
    surface_distance: float
    """Largest distance, in cells, from points sampled on the mesh's surface to the parts' surfaces."""
    hull_excess: float
    """``hull volume / mesh volume - 1``: how wrong colliding with the hull would be."""
    cached: bool
    """Read from the cache (True) or computed now."""
    given: bool = False
    """The parts are the file's own (an MJCF model's collision geoms), used as given."""
    proud_distance: float = 0.0
    """Largest distance, in cells, from points sampled on the parts' surfaces outside the mesh to
    the mesh's surface: how far the parts stand proud of it (a hull across a dish's hollow)."""
    volume_layer: float = 0.0
    """``|volume of the parts' union - mesh volume| / mesh area``, cells: the volume error as a layer."""
    method: str = "CoACD"
    """How the parts were had: ``convex``, ``as the file gives them``, ``CoACD``, ``voxel boxes of P
    cells (fallback: why CoACD's were not used)`` or ``CoACD (the voxel boxes fit no better)``."""

    @property
    def poor(self) -> bool:
        return bool(self.flaws())

    def against_tolerances(self) -> list[tuple[float, str]]:
        """Each figure over its tolerance (above 1: beyond it), and what it says in words."""
        volume = self.volume_error / MAX_VOLUME_ERROR if self.volume_layer > MAX_VOLUME_LAYER else 0.0
        return [
            (
                self.surface_distance / MAX_SURFACE_DISTANCE,
                f"the surface lies {self.surface_distance:.3f} cells from the parts'",
            ),
            (
                self.proud_distance / MAX_SURFACE_DISTANCE,
                f"the parts stand {self.proud_distance:.3f} cells proud of the surface",
            ),
            (volume, f"the volume is off by {100 * self.volume_error:.1f} %"),
        ]

    def flaws(self) -> list[str]:
        """What is beyond the tolerances, in words (empty when nothing)."""
        return [words for ratio, words in self.against_tolerances() if ratio > 1.0]

    def describe(self) -> str:
        if self.convex:
            return "one mesh geom (convex: its hull is exact)"
        fit = (
            f"volume off by {100 * self.volume_error:.1f} %, surface within {self.surface_distance:.3f} cells, "
            f"parts proud by {self.proud_distance:.3f} cells"
        )
        if self.given:
            return f"{_count(len(self.parts))} as the file gives them: {fit}"
        source = "cached" if self.cached else "computed now"
        return (
            f"{_count(len(self.parts))} ({self.method}, {source}): {fit}; "
            f"its hull would add {100 * self.hull_excess:.0f} %"
        )


def _count(n: int) -> str:
    return "1 convex part" if n == 1 else f"{n} convex parts"


def convex_parts(mesh: trimesh.Trimesh, cache: Path | None = None) -> ConvexParts:
    """The parts ``mesh`` (units: cells) collides as: itself if convex, else CoACD's or the
    fallback's, cached. A poor fit that is still used (the fallback was poor too) is a ``PoorFit``
    warning."""
    hull = mesh.convex_hull
    excess = float(hull.volume / mesh.volume - 1.0)
    if mesh.volume >= CONVEX_RATIO * hull.volume:
        return ConvexParts([(mesh.vertices.copy(), mesh.faces.copy())], True, 0.0, 0.0, excess, False, method="convex")
    cache = cache_dir("coacd") if cache is None else cache
    path = cache / f"{_key(mesh)}.npz"
    out = _read_cache(path)
    if out is None:
        out = _decompose(mesh)
        _write_cache(path, out)
    out = dataclasses.replace(out, hull_excess=excess)
    if out.poor:
        warnings.warn(
            f"the object's {_count(len(out.parts))} ({out.method}) fit it poorly: {'; '.join(out.flaws())}",
            PoorFit,
            stacklevel=2,
        )
    return out


def given_parts(mesh: trimesh.Trimesh, parts: list[tuple[np.ndarray, np.ndarray]]) -> ConvexParts:
    """The parts a file gives (units: cells, the frame of ``mesh``), checked like CoACD's.

    MuJoCo collides each part as its hull, so what is compared is the hulls."""
    hulls = [trimesh.Trimesh(v, f).convex_hull for v, f in parts]
    hull = mesh.convex_hull
    return _checked(
        mesh,
        [(np.asarray(h.vertices, dtype=np.float64), np.asarray(h.faces, dtype=np.int64)) for h in hulls],
        "as the file gives them",
        excess=float(hull.volume / mesh.volume - 1.0),
        given=True,
    )


def _key(mesh: trimesh.Trimesh) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    # every setting that can shape the parts or the choice between them
    settings = {
        "coacd": COACD_SETTINGS,
        "distance": COACD_DISTANCE,
        "thresholds": COACD_THRESHOLDS,
        "simplify": [SIMPLIFY_TOLERANCE, SIMPLIFY_GAIN],
        "cpu": COACD_CPU_SECONDS,
        "voxel": [VOXEL_PITCHES, MAX_BOXES, VOXELS_PER_BOX, MAX_VOXELS, BOXES_BETTER],
        "check": [CHECK_POINTS, MAX_SURFACE_DISTANCE, MAX_VOLUME_ERROR, MAX_VOLUME_LAYER],
        "version": 2,
    }
    h.update(json.dumps(settings, sort_keys=True).encode())
    return h.hexdigest()[:32]


# -- the choice ---------------------------------------------------------------------------------


def _decompose(mesh: trimesh.Trimesh) -> ConvexParts:
    """CoACD's parts where it succeeds and fits; else the voxel boxes that fit (the coarsest of
    ``VOXEL_PITCHES`` that does), or fit least badly, unless CoACD's fit nearly as well (``BOXES_BETTER``)."""
    coacd = None
    try:
        coacd = _checked(mesh, _coacd(mesh), "CoACD")
        if not coacd.poor:
            return coacd
        why = f"CoACD fit poorly: {max(coacd.against_tolerances())[1]}"
    except DecompositionFailed as e:
        why = str(e)
    boxes, coarsest = None, np.inf
    for asked in VOXEL_PITCHES:
        parts, pitch = voxel_boxes(mesh, asked)
        if pitch >= coarsest:
            break  # finer voxels would give more than MAX_BOXES
        coarsest = pitch
        fit = _checked(mesh, parts, f"voxel boxes of {pitch:.2g} cells (fallback: {why})")
        if boxes is None or _badness(fit) < _badness(boxes):
            boxes = fit
        if not boxes.poor:
            break
    if boxes.poor and coacd is not None and _badness(boxes) > BOXES_BETTER * _badness(coacd):
        return dataclasses.replace(coacd, method="CoACD (the voxel boxes fit no better)")
    return boxes


def _badness(parts: ConvexParts) -> float:
    """How far beyond the tolerances a fit is: the worst of its figures over its tolerance."""
    return max(ratio for ratio, _ in parts.against_tolerances())


# -- CoACD, apart --------------------------------------------------------------------------------


def coacd_threshold(mesh: trimesh.Trimesh) -> float:
    """CoACD's concavity threshold for ``mesh`` (cells): ``COACD_DISTANCE`` in its units."""
    half = float(np.ptp(mesh.vertices, axis=0).max()) / 2.0
    return float(np.clip(COACD_DISTANCE / half, *COACD_THRESHOLDS))


def _coacd(mesh: trimesh.Trimesh) -> list[tuple[np.ndarray, np.ndarray]]:
    """CoACD's parts of ``mesh`` simplified (``SIMPLIFY_TOLERANCE``), at its threshold."""
    work = _simplified(mesh)
    settings = {**COACD_SETTINGS, "threshold": round(coacd_threshold(mesh), 6)}
    return _isolated(np.asarray(work.vertices, dtype=np.float64), np.asarray(work.faces, dtype=np.int64), settings)


def _simplified(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """``mesh`` simplified by manifold3d within ``SIMPLIFY_TOLERANCE``; itself where manifold3d
    does not take it as a solid, gives back something that is not closed, or saves too few faces
    (``SIMPLIFY_GAIN``)."""
    import manifold3d

    solid = manifold3d.Manifold(
        manifold3d.Mesh(
            vert_properties=np.ascontiguousarray(mesh.vertices, dtype=np.float32),
            tri_verts=np.ascontiguousarray(mesh.faces, dtype=np.uint32),
        )
    )
    if solid.status() != manifold3d.Error.NoError:
        return mesh
    out = solid.simplify(SIMPLIFY_TOLERANCE).to_mesh()
    vertices = np.asarray(out.vert_properties[:, :3], dtype=np.float64)
    simple = trimesh.Trimesh(vertices, np.asarray(out.tri_verts), process=False)  # as manifold3d welds it
    if len(simple.faces) == 0 or len(simple.faces) > SIMPLIFY_GAIN * len(mesh.faces) or not simple.is_watertight:
        return mesh
    return simple


def _isolated(v: np.ndarray, f: np.ndarray, settings: dict) -> list[tuple[np.ndarray, np.ndarray]]:
    """CoACD's parts, worked out in a child process. CoACD stops its process with a failed C
    assertion on some inputs (slivers of a fraction of a micrometre), and on others (a LEGO
    brick's studs) searches for many minutes; the child is stopped by the kernel once it has
    used ``COACD_CPU_SECONDS`` of CPU, so that the same mesh gets the same answer on a busy
    machine as on a quiet one."""
    import multiprocessing
    import queue

    context = multiprocessing.get_context("spawn")
    results = context.Queue()
    child = context.Process(
        target=_run_coacd, args=(v, f, settings, COACD_CPU_SECONDS, COACD_THREADS, results), daemon=True
    )
    child.start()
    parts, ended = None, False
    deadline = time.monotonic() + COACD_WALL_SECONDS
    try:
        while parts is None and time.monotonic() < deadline:
            try:
                parts = results.get(timeout=0.25)
            except queue.Empty:
                if not child.is_alive() and results.empty():
                    ended = True
                    break
    finally:
        child.join(timeout=1.0)
        if child.is_alive():
            child.kill()
            child.join()
    if parts is None:
        if ended and child.exitcode == -signal.SIGXCPU:
            raise DecompositionFailed(f"CoACD used up its {COACD_CPU_SECONDS:g} s of CPU")
        if ended:
            raise DecompositionFailed(f"CoACD stopped its process (exit code {child.exitcode})")
        raise DecompositionFailed(f"CoACD did not finish in {COACD_WALL_SECONDS:g} s")
    if not parts:
        raise DecompositionFailed("CoACD gave no parts")
    return parts


def _run_coacd(v: np.ndarray, f: np.ndarray, settings: dict, cpu_seconds: float, threads: int | None, results) -> None:
    """In the child process: at most ``cpu_seconds`` of CPU (then SIGXCPU ends it), then
    CoACD's decomposition, put on ``results``."""
    import resource

    soft = max(1, int(np.ceil(cpu_seconds)))
    _, hard = resource.getrlimit(resource.RLIMIT_CPU)
    hard = soft + 2 if hard == resource.RLIM_INFINITY else min(hard, soft + 2)
    resource.setrlimit(resource.RLIMIT_CPU, (min(soft, hard), hard))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))  # SIGXCPU and a failed assertion dump no core
    if threads is not None:
        os.environ["OMP_NUM_THREADS"] = str(threads)  # read by OpenMP when coacd loads
    quiet = os.open(os.devnull, os.O_WRONLY)  # a failed assertion is reported by its exit code
    os.dup2(quiet, 1)
    os.dup2(quiet, 2)
    import coacd

    coacd.set_log_level("error")
    out = coacd.run_coacd(coacd.Mesh(v, f), **settings)
    results.put([(np.asarray(pv, dtype=np.float64), np.asarray(pf, dtype=np.int64)) for pv, pf in out])


# -- the check ------------------------------------------------------------------------------------


def _checked(
    mesh: trimesh.Trimesh,
    parts: list[tuple[np.ndarray, np.ndarray]],
    method: str,
    excess: float = 0.0,
    given: bool = False,
) -> ConvexParts:
    """``parts`` measured against ``mesh`` (cells) as MuJoCo collides them: the union of their hulls."""
    union = _union(parts)
    difference = abs(union.volume - mesh.volume)
    on_mesh, _ = trimesh.sample.sample_surface(mesh, CHECK_POINTS, seed=0)
    _, to_parts, _ = trimesh.proximity.closest_point(union, on_mesh)
    on_parts, _ = trimesh.sample.sample_surface(union, CHECK_POINTS, seed=0)
    closest, to_mesh, triangle = trimesh.proximity.closest_point(mesh, on_parts)
    proud = to_mesh[_outside(mesh, on_parts, closest, triangle)]
    return ConvexParts(
        parts=parts,
        convex=False,
        volume_error=float(difference / mesh.volume),
        surface_distance=float(to_parts.max()),
        hull_excess=excess,
        cached=False,
        given=given,
        proud_distance=float(proud.max()) if len(proud) else 0.0,
        volume_layer=float(difference / mesh.area),
        method=method,
    )


def _union(parts: list[tuple[np.ndarray, np.ndarray]]) -> trimesh.Trimesh:
    """The surface of the union of the parts' hulls (manifold3d): overlapping parts (the fallback's
    boxes overlap, CoACD's touch) neither count twice in its volume nor hide the surface that
    collides. Where manifold3d fails, every hull's surface, and their volumes summed."""
    import manifold3d

    try:
        hulls = [manifold3d.Manifold.hull_points(np.ascontiguousarray(v, dtype=np.float64)) for v, _ in parts]
        out = manifold3d.Manifold.batch_boolean(hulls, manifold3d.OpType.Add).to_mesh()
        vertices = np.asarray(out.vert_properties[:, :3], dtype=np.float64)
        union = trimesh.Trimesh(vertices, np.asarray(out.tri_verts), process=False)  # as manifold3d welds it
        if len(union.faces) and union.is_watertight:
            return union
    except Exception:  # a degenerate part: the plain concatenation below measures it
        pass
    hulls = [trimesh.Trimesh(v, f).convex_hull for v, f in parts]
    offsets = np.cumsum([0] + [len(h.vertices) for h in hulls[:-1]])
    faces = np.concatenate([h.faces + o for h, o in zip(hulls, offsets, strict=True)])
    return trimesh.Trimesh(np.concatenate([h.vertices for h in hulls]), faces, process=False)


ON_EDGE = 1e-7
"""Barycentric coordinate below which a closest point is taken to lie on a triangle's edge."""


def _outside(mesh: trimesh.Trimesh, points: np.ndarray, closest: np.ndarray, triangle: np.ndarray) -> np.ndarray:
    """Whether each point lies outside the (closed, outward-wound) mesh. Where its closest point
    is inside a face, the side of that face it is on; where it is on an edge or a corner, a ray
    test (``mesh.contains``): the sum of the faces' normals there (a pseudo-normal) is exact on a
    mesh that does not cross itself, but took a point 0.1 cells inside the duck for outside, at a
    fold where two faces almost meet back to back."""
    bary = trimesh.triangles.points_to_barycentric(mesh.triangles[triangle], closest)
    out = np.einsum("ij,ij->i", points - closest, mesh.face_normals[triangle]) > 0
    unsure = (bary < ON_EDGE).any(axis=1) & (np.linalg.norm(points - closest, axis=1) > 0)
    if unsure.any():
        out[unsure] = ~mesh.contains(points[unsure])
    return out


# -- the cache --------------------------------------------------------------------------------------

FIGURES = ("volume_error", "surface_distance", "proud_distance", "volume_layer", "method")
"""What the cache keeps beside the parts, so that a cached run reports what the first did."""


def _read_cache(path: Path) -> ConvexParts | None:
    if not path.is_file():
        return None
    try:
        with np.load(path) as z:
            n = int(z["n"])
            parts = [(z[f"v{i}"], z[f"f{i}"]) for i in range(n)]
            figures = json.loads(str(z["figures"]))
        return ConvexParts(parts, False, hull_excess=0.0, cached=True, **{k: figures[k] for k in FIGURES})
    except Exception as e:  # a truncated or foreign file: decompose again
        why = f"{path.name}: unreadable cached decomposition ({type(e).__name__}); computing it again"
        warnings.warn(why, stacklevel=2)
        return None


def _write_cache(path: Path, parts: ConvexParts) -> None:
    arrays = {"n": np.array(len(parts.parts))}
    for i, (v, f) in enumerate(parts.parts):
        arrays[f"v{i}"], arrays[f"f{i}"] = v, f
    arrays["figures"] = np.array(json.dumps({k: getattr(parts, k) for k in FIGURES}))
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    atomic_write(path, buffer.getvalue())
