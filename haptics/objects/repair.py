"""Repairing meshes as users have them, in named steps, each with how far it moved the surface.

The steps, in the order they run (each only where it is needed):

lossless (every level, ``--repair none`` included): they change no point of the surface
  ``merge vertices``      weld vertices that coincide, whatever their texture coordinates and
                          normals (texture seams split a closed surface into open patches)
  ``drop faces``          degenerate (zero-area) and duplicate triangles, unused vertices
  ``fix winding``         neighbouring faces wound the same way, normals outwards
``safe`` adds the repairs that stay close to the file (trimesh, pymeshfix, manifold3d)
  ``fill holes``          small holes closed by trimesh, larger ones by pymeshfix (a scan's)
  ``union parts``         closed pieces that overlap or touch become one solid (manifold3d)
  ``decimate``            more faces than the object's budget (``FACES_PER_CELL`` per square
                          cell of surface) are cut to it by manifold3d's simplification (a solid
                          stays a solid), else by quadric decimation (fast-simplification)
``full`` (the default) adds the last resorts (``haptics.objects.remesh``)
  ``remesh``              what stays open (a single-walled shell, a scan with large holes) is
                          replaced by the watertight boundary of the surface thickened by
                          ``REMESH_THICKNESS`` (a manifold3d level set on a grid well below a cell)
  ``remesh whole``        the pieces of one object that do not join as they are (shells a few
                          millimetres apart, crossing or nested shells) become one solid
  ``fill cavities``       inner shells of a solid (walls of cavities the hand cannot reach) go

Before any of it, the file's pieces are grouped into objects (``haptics.objects.pieces``):
pieces that touch, overlap, nest or lie within ``JOIN_GAP`` of each other are one object; a file
of several objects is a scene, from which ``piece`` chooses one (default 1, the largest) and the
rest is left out, saying so (``choose piece``). No object is refused for its topology.

Every step that changes geometry reports its deviation: the largest distance, in cells, from
the repaired surface to the file's (measured on sampled points), and the volume change where
both are closed. A step whose deviation exceeds ``MAX_DEVIATION`` is refused with that figure,
and the next level's step is tried.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from haptics.objects.box import BadObject
from haptics.objects.formats import plural
from haptics.objects.pieces import JOIN_GAP, Piece, describe_left_out, objects
from haptics.objects.remesh import REMESH_STEP, outwards, thickened, whole

LEVELS = ("none", "safe", "full")
"""``--repair`` levels: lossless steps only; plus the close repairs; plus the remesh."""
DEFAULT_LEVEL = "full"
MAX_DEVIATION = 0.2
"""Largest distance, in cells (1 cm), a repair may move the surface from the file's."""
FACES_PER_CELL = 300
"""Face budget per square cell of surface: triangles of about a tenth of a cell (5 mm) across."""
FACE_BUDGET = (2_000, 40_000)
"""The face budget's floor and ceiling, whatever the area."""
TOUCH_GAP = 0.02
"""Closed pieces nearer each other than this many cells (1 mm) are taken to touch."""
MESHFIX_FACES = 50_000
"""pymeshfix mends pieces of at most this many faces (on large self-intersecting ones it can
take minutes); larger open pieces go to the remesh."""
SAMPLES = 20_000
"""Points sampled on the repaired surface to measure its deviation."""


class RepairRefused(BadObject):
    """A repair would move the surface further than allowed, or the mesh needs a repair the
    chosen level does not do; the message names the file, the defect and the deviation."""


@dataclasses.dataclass(frozen=True)
class Step:
    """One repair step that changed the mesh."""

    name: str
    detail: str
    deviation: float = 0.0
    """Largest distance, in cells, from the repaired surface to the file's (0 for a lossless step)."""
    volume_change: float | None = None
    """Relative volume change, where the surface was closed before and after."""

    def describe(self) -> str:
        moved = f", within {self.deviation:.3f} cells" if self.deviation > 0 else ""
        volume = f", volume {100 * self.volume_change:+.1f} %" if self.volume_change is not None else ""
        return f"{self.name}: {self.detail}{moved}{volume}"

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass
class Repaired:
    """The repaired mesh and what was done."""

    mesh: trimesh.Trimesh
    """Watertight, consistently wound outwards, one piece; in the file's units."""
    steps: list[Step]
    pieces: int = 1
    """Separate objects the file held (one was kept when more)."""

    @property
    def deviation(self) -> float:
        return max((s.deviation for s in self.steps), default=0.0)


def ignore_trimesh_arithmetic() -> None:
    """Filter out (in the current ``warnings`` context) trimesh's numpy warnings on the degenerate
    meshes repair passes through (the centre of mass of a zero volume): not the user's to act on."""
    warnings.filterwarnings("ignore", category=RuntimeWarning, module="trimesh")


def check_level(level: str) -> str:
    if level not in LEVELS:
        raise RepairRefused(f"unknown repair level {level!r}; use one of {', '.join(LEVELS)}")
    return level


def lossless(
    vertices: np.ndarray, faces: np.ndarray, doubled: str = "texture seams"
) -> tuple[trimesh.Trimesh, list[Step]]:
    """The steps that move no point of the surface: weld, drop bad faces, fix winding.
    ``doubled`` says why the file's vertices come doubled (the welding step's label)."""
    steps = []
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    n = len(mesh.vertices)
    welded = mesh.copy()
    welded.merge_vertices(merge_tex=True, merge_norm=True)
    # Welding closes texture seams; it must not weld closed bodies that touch (a scene's boxes
    # side by side) into one surface whose shared edges have four faces.
    if not (mesh.is_watertight and not welded.is_watertight):
        mesh = welded
    if len(mesh.vertices) < n:
        steps.append(Step("merge vertices", f"{n - len(mesh.vertices)} duplicate vertices welded ({doubled})"))
    n = len(mesh.faces)
    mesh.update_faces(mesh.nondegenerate_faces(height=1e-12 * max(float(mesh.scale), 1e-12)))
    degenerate = n - len(mesh.faces)
    n = len(mesh.faces)
    mesh.update_faces(mesh.unique_faces())
    duplicate = n - len(mesh.faces)
    mesh.remove_unreferenced_vertices()
    if degenerate or duplicate:
        steps.append(Step("drop faces", f"{degenerate} degenerate and {duplicate} duplicate faces"))
    if len(mesh.faces) == 0:
        raise BadObject("the mesh has no face of non-zero area")
    if not mesh.is_winding_consistent or (mesh.is_watertight and mesh.volume < 0):
        before = mesh.faces.copy()
        trimesh.repair.fix_normals(mesh, multibody=True)
        flipped = int((before != mesh.faces).any(axis=1).sum())
        if flipped:
            steps.append(Step("fix winding", f"{flipped} faces turned to face outwards"))
    return mesh, steps


def repair(
    mesh: trimesh.Trimesh,
    steps: list[Step],
    cells_per_unit: float,
    level: str = DEFAULT_LEVEL,
    piece: int | None = None,
) -> Repaired:
    """``mesh`` (after ``lossless``) made one watertight solid, or ``RepairRefused``.

    ``piece`` (default 1: the largest by the volume of its hull of those large and thick enough
    for the hand) chooses one of several separate objects; the others are left out (a ``choose
    piece`` step says what)."""
    check_level(level)
    components = mesh.split(only_watertight=False, repair=False)
    found = objects(components, cells_per_unit)
    pieces = len(found)
    chosen = 1 if piece is None else piece
    if not 1 <= chosen <= pieces:
        held = f"{pieces} separate objects (1 to {pieces})" if pieces > 1 else "one object"
        raise RepairRefused(f"--piece {chosen}: the file holds {held}")
    mine = found[chosen - 1]
    if pieces > 1:
        left = describe_left_out([p for i, p in enumerate(found) if i != chosen - 1], cells_per_unit)
        steps.append(
            Step(
                "choose piece", f"object {chosen} of {pieces} (1 = the largest for the hand); {left}; --piece K chooses"
            )
        )
    reference = _Reference(mine.mesh, cells_per_unit)
    solid = _one_solid(mine, reference, level, steps)
    solid = _decimate(solid, reference, level, steps)
    if solid.volume < 0:
        solid.invert()
    return Repaired(solid, _combined(steps), pieces)


def _one_solid(mine: Piece, reference: _Reference, level: str, steps: list[Step]) -> trimesh.Trimesh:
    """The pieces of one object as one watertight solid: as they are, closed and joined piece by
    piece where that works, else (``full``) remeshed as a whole; cavities filled."""
    parts = list(mine.parts)
    if len(parts) == 1 and _solid(parts[0]):
        return _without_cavities(parts[0], steps)
    if level == "none":
        if not all(_solid(p) for p in parts):
            raise RepairRefused(
                f"the mesh is not watertight ({_open_edges(mine.mesh)} open edges); --repair none does not close it"
            )
        raise RepairRefused(f"the mesh is in {len(parts)} pieces; --repair none does not join them")
    tried = list(steps)
    try:
        closed = [
            p if p.is_watertight and p.is_winding_consistent else _close(p, reference, level, tried) for p in parts
        ]
        solids = _union(closed, reference, tried) if len(closed) > 1 else closed
        if len(solids) == 1:
            steps[:] = tried
            return _without_cavities(solids[0], steps)
        why = f"joined piece by piece, {len(parts)} pieces stay {len(solids)} solids"
    except RepairRefused as e:
        why = str(e)
    if level != "full":
        raise RepairRefused(f"{why}; --repair full remeshes the object as one solid")
    solid = whole(parts, reference.scale)
    d = _within("the remesh of the whole object", solid, reference)
    described = f"{len(parts)} pieces" if len(parts) > 1 else "its surface"
    steps.append(
        Step(
            "remesh whole",
            f"{described} rebuilt as one watertight solid ({why}; {len(solid.faces)} faces, "
            f"a {REMESH_STEP:g}-cell grid, gaps up to {JOIN_GAP:g} cells closed)",
            d,
        )
    )
    return solid


def _solid(mesh: trimesh.Trimesh) -> bool:
    return bool(mesh.is_watertight and mesh.is_winding_consistent)


def _without_cavities(solid: trimesh.Trimesh, steps: list[Step]) -> trimesh.Trimesh:
    """``solid`` without the inner shells of cavities (one surface the hand can reach)."""
    shells = solid.split(only_watertight=False, repair=False)
    if len(shells) == 1:
        return solid
    outer = max(shells, key=lambda s: abs(s.volume))
    steps.append(Step("fill cavities", f"{plural(len(shells) - 1, 'inner shell')} dropped (cavities no hand reaches)"))
    return outwards(outer)


def _combined(steps: list[Step]) -> list[Step]:
    """A step done piece by piece (filling, remeshing), reported once: how many pieces, the
    largest deviation."""
    out: list[Step] = []
    counts: dict[str, int] = {}
    for step in steps:
        if step.name not in ("fill holes", "remesh") or step.name not in counts:
            counts[step.name] = 1
            out.append(step)
            continue
        counts[step.name] += 1
        i = next(k for k, s in enumerate(out) if s.name == step.name)
        first = out[i].detail.split(" pieces; the first: ")[-1]
        detail = f"{counts[step.name]} pieces; the first: {first}"
        out[i] = Step(step.name, detail, max(out[i].deviation, step.deviation))
    return out


# -- deviation ----------------------------------------------------------------------------------


class _Reference:
    """The file's surface, for measuring how far a repaired surface lies from it (in cells)."""

    def __init__(self, mesh: trimesh.Trimesh, cells_per_unit: float):
        self.mesh = mesh
        self.scale = cells_per_unit
        self._tree: cKDTree | None = None  # built at the first measurement: a clean file needs none

    def deviation(self, result: trimesh.Trimesh) -> float:
        """Largest distance, in cells, from ``result``'s surface to the file's."""
        if self._tree is None:
            area = float(self.mesh.area) * self.scale**2
            n = int(np.clip(area * 4000, 20_000, 400_000))  # about 0.016 cells apart
            samples, _ = trimesh.sample.sample_surface(self.mesh, n, seed=0)
            self._tree = cKDTree(np.concatenate([samples, self.mesh.vertices]))
        points, _ = trimesh.sample.sample_surface(result, SAMPLES, seed=1)
        points = np.concatenate([points, result.vertices])
        far, _ = self._tree.query(points)
        worst = np.argsort(far)[-64:]  # the sampled distances overestimate: refine the worst exactly
        _, exact, _ = trimesh.proximity.closest_point(self.mesh, points[worst])
        return float(exact.max() * self.scale)


def _volume_change(before: trimesh.Trimesh, after: trimesh.Trimesh) -> float | None:
    if not (before.is_watertight and after.is_watertight) or abs(before.volume) < 1e-18:
        return None
    return float(abs(after.volume) / abs(before.volume) - 1.0)


def _open_edges(mesh: trimesh.Trimesh) -> int:
    edges = mesh.edges_sorted
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return int((counts == 1).sum())


def _within(name: str, result: trimesh.Trimesh, reference: _Reference) -> float:
    d = reference.deviation(result)
    if d > MAX_DEVIATION:
        raise RepairRefused(
            f"{name} would move the surface {d:.3f} cells from the file's (more than the {MAX_DEVIATION} allowed)"
        )
    return d


# -- the steps ----------------------------------------------------------------------------------


def _close(piece: trimesh.Trimesh, reference: _Reference, level: str, steps: list[Step]) -> trimesh.Trimesh:
    """An open piece closed: small holes by trimesh, larger by pymeshfix, else (``full``) remeshed."""
    holes = _open_edges(piece)
    tried = []
    filled = piece.copy()
    trimesh.repair.fill_holes(filled)
    if filled.is_watertight and filled.is_winding_consistent:
        d = reference.deviation(filled)
        if d <= MAX_DEVIATION:
            steps.append(Step("fill holes", f"{holes} open edges closed (trimesh)", d))
            return outwards(filled)
        tried.append(f"filling its holes moves the surface {d:.3f} cells")
    fixed = _meshfix(piece) if len(piece.faces) <= MESHFIX_FACES else None
    if fixed is not None:
        d = reference.deviation(fixed)
        if d <= MAX_DEVIATION:
            steps.append(Step("fill holes", f"{holes} open edges closed (pymeshfix)", d))
            return fixed
        tried.append(f"pymeshfix's fill moves it {d:.3f} cells")
    if level != "full":
        why = "; ".join(tried) or "its holes cannot be filled"
        raise RepairRefused(
            f"not watertight ({holes} open edges): {why} (at most {MAX_DEVIATION} allowed); --repair full remeshes it"
        )
    remeshed = thickened(piece, reference.scale)
    d = reference.deviation(remeshed)
    if d > MAX_DEVIATION:
        raise RepairRefused(
            f"not watertight ({holes} open edges), and the watertight remesh moves the surface {d:.3f} cells "
            f"(more than the {MAX_DEVIATION} allowed)"
        )
    steps.append(
        Step("remesh", f"{holes} open edges: rebuilt watertight around the surface ({len(remeshed.faces)} faces)", d)
    )
    return remeshed


def _meshfix(piece: trimesh.Trimesh) -> trimesh.Trimesh | None:
    import pymeshfix

    try:
        fix = pymeshfix.MeshFix(np.asarray(piece.vertices), np.asarray(piece.faces))
        fix.repair()
        out = trimesh.Trimesh(np.asarray(fix.points), np.asarray(fix.faces), process=True)
    except Exception:  # MeshFix gives up on some inputs; the remesh is the next resort
        return None
    if len(out.faces) == 0 or not out.is_watertight or not out.is_winding_consistent:
        return None
    return outwards(out)


def _to_manifold(mesh: trimesh.Trimesh):
    import manifold3d

    m = manifold3d.Manifold(
        manifold3d.Mesh(
            vert_properties=np.ascontiguousarray(mesh.vertices, dtype=np.float32),
            tri_verts=np.ascontiguousarray(mesh.faces, dtype=np.uint32),
        )
    )
    return m


def _from_manifold(m) -> trimesh.Trimesh:
    out = m.to_mesh()
    return trimesh.Trimesh(
        np.asarray(out.vert_properties[:, :3], dtype=np.float64), np.asarray(out.tri_verts), process=False
    )  # not merged: manifold3d keeps apart the vertices where a solid touches itself, and merging them breaks it


def _union(solids: list[trimesh.Trimesh], reference: _Reference, steps: list[Step]) -> list[trimesh.Trimesh]:
    """Closed pieces joined where they overlap or touch; the separate objects that remain."""
    import manifold3d

    parts = [_to_manifold(s) for s in solids]
    bad = [i for i, m in enumerate(parts) if m.status() != manifold3d.Error.NoError]
    if bad:
        raise RepairRefused(f"{len(bad)} of its {len(solids)} closed pieces are not solids manifold3d can join")
    joined = manifold3d.Manifold.batch_boolean(parts, manifold3d.OpType.Add)
    out = [m for m in (_from_manifold(m) for m in joined.decompose()) if len(m.faces)]
    how = ""
    if len(out) > 1 or not all(
        m.is_watertight and m.is_winding_consistent for m in out
    ):  # welded: touching along an edge is open
        # Pieces made to touch (a teddy's or a duck's convex parts) leave gaps of a fraction of a
        # millimetre: pieces within TOUCH_GAP of each other are one object.
        grown = [_to_manifold(_inflated(s, TOUCH_GAP / reference.scale)) for s in solids]
        joined = manifold3d.Manifold.batch_boolean(grown, manifold3d.OpType.Add)
        out = [m for m in (_from_manifold(m) for m in joined.decompose()) if len(m.faces)]
        how = f" (taking pieces within {TOUCH_GAP} cells to touch)"
    if len(out) < len(solids):
        merged = trimesh.util.concatenate(out)
        d = _within("joining the pieces", merged, reference)
        volume = sum(abs(s.volume) for s in solids)
        change = float(sum(abs(m.volume) for m in out) / volume - 1.0) if volume > 0 else None
        steps.append(Step("union parts", f"{len(solids)} closed pieces joined into {len(out)}{how}", d, change))
        return out
    return solids


def _inflated(mesh: trimesh.Trimesh, distance: float) -> trimesh.Trimesh:
    """``mesh`` with every vertex moved ``distance`` outwards along its normal."""
    return trimesh.Trimesh(mesh.vertices + mesh.vertex_normals * distance, mesh.faces, process=False)


def face_budget(area_cells: float) -> int:
    lo, hi = FACE_BUDGET
    return int(np.clip(FACES_PER_CELL * area_cells, lo, hi))


def _decimate(solid: trimesh.Trimesh, reference: _Reference, level: str, steps: list[Step]) -> trimesh.Trimesh:
    budget = face_budget(float(solid.area) * reference.scale**2)
    if len(solid.faces) <= budget:
        return solid
    if level == "none":
        raise RepairRefused(
            f"{len(solid.faces)} faces, more than the {budget} this object's surface needs; "
            "--repair none does not decimate"
        )
    n = len(solid.faces)
    out = _simplified(solid, budget, reference.scale)
    if out is None:  # the budget is for speed: a surface that will not simplify is kept as it is
        return solid
    out = outwards(out)
    d = _within(f"decimating {n} faces to {budget}", out, reference)
    short = "" if len(out.faces) <= 1.2 * budget else f" (its budget, {budget}, is not reached within the tolerances)"
    steps.append(Step("decimate", f"{n} faces cut to {len(out.faces)}{short}", d, _volume_change(solid, out)))
    return out


SIMPLIFY_TOLERANCES = (0.0025, 0.005, 0.01, 0.02, 0.04)
"""Cells: manifold3d's simplification collapses edges that move the surface less than this."""


PINCHED = 0.001
"""Largest share of the volume that slivers pinched off by simplification may hold (they are dropped)."""


def _main_piece(mesh: trimesh.Trimesh) -> trimesh.Trimesh | None:
    """A simplified solid, without slivers pinched off a thin part (under ``PINCHED`` of its
    volume); None if it is not closed or fell apart into pieces of weight."""
    if not _solid(mesh):
        return None
    pieces = mesh.split(only_watertight=False, repair=False)
    if len(pieces) == 1:
        return mesh
    main = max(pieces, key=lambda p: abs(p.volume))
    if abs(main.volume) < (1 - PINCHED) * abs(mesh.volume):
        return None
    return main


def _simplified(solid: trimesh.Trimesh, budget: int, scale: float) -> trimesh.Trimesh | None:
    """``solid`` cut to at most ``budget`` faces, still closed: manifold3d's simplification
    (which keeps a solid a solid) at growing tolerances, else quadric decimation; where neither
    reaches the budget closed, the fewest faces manifold3d reached (None: it reached nothing)."""
    import fast_simplification
    import manifold3d

    m = _to_manifold(solid)
    best = None
    if m.status() == manifold3d.Error.NoError:
        for tolerance in SIMPLIFY_TOLERANCES:
            out = _main_piece(outwards(_from_manifold(m.simplify(tolerance / scale))))
            if out is None:
                break  # it fell apart: larger tolerances would cut more
            if len(out.faces) <= budget:
                return out
            best = out
    v, f = fast_simplification.simplify(
        np.asarray(solid.vertices, dtype=np.float64), np.asarray(solid.faces, dtype=np.int64), target_count=budget
    )
    out = trimesh.Trimesh(v, f, process=True)
    out.update_faces(out.nondegenerate_faces())
    out.remove_unreferenced_vertices()
    closed = out.is_watertight and out.is_winding_consistent
    if closed and len(out.faces) <= 1.2 * budget and len(out.split(only_watertight=False, repair=False)) == 1:
        return out
    return best
