"""User meshes as objects: read (``haptics.objects.formats``), repaired where needed
(``haptics.objects.repair``), scaled to cells and, for meshes made of unit cells, read as cells.

A mesh whose faces are axis-aligned and whose vertices lie on a grid is a polycube (a box,
an L, a T, stairs, an open box...): its cells are found by ray parity at every cell centre
and checked against the mesh (volume and area must match exactly), and it becomes a
``haptics.objects.polycube.Polycube`` (or a ``Box`` when the cells fill their bounding box), so
the rules, the physics (one box geom per cell: exact, no convex hull) and every command work on
it. Any other mesh (a sphere, a cylinder, a scan) is a curved object,
``haptics.objects.patches.PatchedMesh``: its surface is cut into patches of about one cell, and
the physical hand explores it live (``haptics.physics.surface``), colliding with its convex parts
(``haptics.objects.convex``).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import trimesh

from haptics.objects.box import BadObject, Box
from haptics.objects.formats import SUFFIXES, BadMesh, read_geometry
from haptics.objects.patches import PatchedMesh
from haptics.objects.pieces import JOIN_GAP, MIN_LENGTH, MIN_THICKNESS
from haptics.objects.polycube import Polycube
from haptics.objects.repair import DEFAULT_LEVEL, Step, check_level, lossless
from haptics.objects.repair import repair as repair_mesh
from haptics.objects.units import CELL_METRES, Scale, choose_units, given_scale

MESH_SUFFIXES = SUFFIXES
GRID_TOLERANCE = 1e-6
"""Vertices within this many cells of a grid point count as on it."""


class NotCells(BadMesh):
    """The mesh is not made of unit cells (it is read as a curved object instead)."""


def is_mesh_path(spec: str) -> bool:
    return Path(spec).suffix.lower() in MESH_SUFFIXES or Path(spec).is_file()


@dataclasses.dataclass
class MeshRead:
    """A mesh file read, repaired and made an object, with what was done to it."""

    path: Path
    file: trimesh.Trimesh
    """The file's surface (vertices welded, nothing moved), in its units: what repair is measured against."""
    mesh: trimesh.Trimesh
    """The surface the object is made of (repaired), in the file's units."""
    watertight: str
    """``yes`` (as read) or ``repaired``."""
    cells_per_unit: float
    scale_from: str
    """How ``cells_per_unit`` was chosen and why (``metres``, ``cm: in metres it would be 10.3 m...``,
    ``own grid...``, ``fitted...``, ``--units cm``, ``--scale``)."""
    obj: Box | PatchedMesh
    steps: list[Step]
    """The repair steps that changed something (``haptics.objects.repair``)."""
    source: str
    """What the file held (``mesh``, ``scene of N mesh nodes``, ``MJCF model: ...``)."""
    pieces: int = 1
    """Separate objects in the file (one was chosen, ``--piece``, default the largest, when more)."""
    given_parts: bool = False
    """The collision parts are the file's (an MJCF model's collision geoms)."""

    @property
    def deviation(self) -> float:
        """Largest distance, in cells, a repair moved the surface from the file's."""
        return max((s.deviation for s in self.steps), default=0.0)

    def file_in_cells(self) -> trimesh.Trimesh:
        """The file's surface in the object's frame (cells), for pictures of what repair changed."""
        out = self.file.copy()
        out.apply_scale(self.cells_per_unit)
        out.apply_translation(-self.mesh.bounds[0] * self.cells_per_unit)
        return out


MAX_CELLS = 2_000
"""Most cells an object may have (the reference rules enumerate every hand state)."""


def _on_grid(vertices: np.ndarray, scale: float) -> bool:
    v = (vertices - vertices.min(axis=0)) * scale
    return bool(np.abs(v - np.round(v)).max() <= GRID_TOLERANCE * max(1.0, float(v.max())) * 10)


def _cell_scale(path: Path, vertices: np.ndarray, real: Scale) -> Scale:
    """The scale at which an axis-aligned mesh is read as unit cells: its real size (metres, or
    the unit ``real`` chose) when the vertices lie on the 5 cm grid and the object stays within
    ``MAX_CELLS``; else the mesh's own grid when it is drawn in whole file units (a mesh drawn in
    cells); else ``NotCells`` (it is read as a curved object at its real size)."""
    extent = vertices.max(axis=0) - vertices.min(axis=0)
    readings = [Scale(1.0 / CELL_METRES, "metres, on the 5 cm grid", "m")]
    if real.unit not in (None, "m"):
        readings.append(dataclasses.replace(real, how=f"{real.how}; on the 5 cm grid"))
    for reading in readings:
        cells = np.prod(np.maximum(np.round(extent * reading.cells_per_unit), 1))
        if _on_grid(vertices, reading.cells_per_unit) and cells <= MAX_CELLS:
            return reading
    own = _grid_scale(path, vertices)
    spacing = 1.0 / own
    whole = spacing >= 1.0 - 1e-9 and abs(spacing - round(spacing)) <= 1e-6 * spacing
    if whole and np.prod(extent * own) <= MAX_CELLS:
        return Scale(own, f"own grid: drawn in cells of {spacing:g} file units")
    raise NotCells(f"{path}: not made of unit cells at its size, in metres or in its own units")


def _grid_scale(path: Path, vertices: np.ndarray) -> float:
    """Cells per file unit: the largest grid spacing every vertex lies on, relative to the minimum."""
    rel = vertices - vertices.min(axis=0)
    tolerance = 1e-5 * max(float(rel.max()), 1e-12)  # float32 files carry noise of about 1e-7
    values = np.unique(rel.ravel())
    steps = np.diff(values)
    steps = steps[steps > tolerance]
    if steps.size == 0:
        raise BadMesh(f"{path}: the mesh is flat (no extent)")
    spacing = float(steps.min())
    return 1.0 / spacing


def _cells(path: Path, mesh, scale: float) -> set[tuple[int, int, int]]:
    """The unit cells of a mesh scaled by ``scale``, or an error if it is not made of cells."""
    v = (mesh.vertices - mesh.vertices.min(axis=0)) * scale
    extent = v.max(axis=0)
    if (extent < 1.0 - 1e-6).any():  # thinner than a cell: a curved object, if a large enough one
        raise NotCells(f"{path}: {shown_size(extent)} cells at {scale:g} cells per unit: thinner than a cell")
    if np.prod(np.round(extent)) > 50 * MAX_CELLS:
        raise BadMesh(f"{path}: {shown_size(extent)} cells at {scale:g} cells per unit: too large; give --scale")
    if not _on_grid(mesh.vertices, scale):
        raise NotCells(f"{path}: not made of unit cells at {scale:g} cells per unit (vertices off the grid)")
    v = np.round(v)
    normals = mesh.face_normals
    axis_aligned = np.isclose(np.abs(normals).max(axis=1), 1.0, atol=1e-6)
    if not axis_aligned.all():
        raise NotCells(f"{path}: {int((~axis_aligned).sum())} faces are not axis-aligned")
    size = v.max(axis=0).astype(int)
    # Ray parity along +z from every cell centre: count the horizontal faces above it.
    tri = v[mesh.faces]
    horizontal = np.abs(normals[:, 2]) > 0.5
    tri = tri[horizontal]
    ii, jj = np.meshgrid(np.arange(size[0]), np.arange(size[1]), indexing="ij")
    # Off the centre by unequal small amounts: the centre itself lies on the diagonal that
    # splits a square into two triangles.
    px, py = ii.ravel() + 0.5123, jj.ravel() + 0.4871
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]

    def edge(p, q, x, y):  # sign of the 2D cross product: which side of p->q the point lies
        return (q[:, None, 0] - p[:, None, 0]) * (y[None] - p[:, None, 1]) - (q[:, None, 1] - p[:, None, 1]) * (
            x[None] - p[:, None, 0]
        )

    e1, e2, e3 = edge(a, b, px, py), edge(b, c, px, py), edge(c, a, px, py)
    covers = ((e1 > 0) & (e2 > 0) & (e3 > 0)) | ((e1 < 0) & (e2 < 0) & (e3 < 0))  # [faces, columns]
    heights = a[:, 2]
    cells = set()
    for column in range(len(px)):
        zs = np.sort(heights[covers[:, column]])
        for k in range(size[2]):
            if (zs > k + 0.5).sum() % 2 == 1:
                cells.add((int(ii.ravel()[column]), int(jj.ravel()[column]), k))
    if not cells:
        raise BadMesh(f"{path}: no unit cell lies inside the mesh")
    if len(cells) > MAX_CELLS:
        raise BadMesh(f"{path}: {len(cells)} cells, more than the {MAX_CELLS} allowed; give a smaller --scale")
    if not np.isclose(abs(mesh.volume) * scale**3, len(cells), rtol=1e-6):
        volume = abs(mesh.volume) * scale**3
        raise NotCells(f"{path}: not made of unit cells (volume {volume:.3f} cells, {len(cells)} cell centres inside)")
    return cells


def shown_size(extent) -> str:
    return " x ".join(f"{e:.3g}" for e in extent)


def load_object(
    path: str | Path,
    scale: float | None = None,
    units: str | None = None,
    repair: str = DEFAULT_LEVEL,
    piece: int | None = None,
) -> Box | PatchedMesh:
    """The object a mesh file describes, in cells.

    ``scale`` is cells per file unit; ``units`` (``m``, ``cm``, ``mm``, ``in``) converts through
    the 5 cm cell; neither: the object's real size, in the unit that makes it plausible
    (``choose_units``: metres first), read as unit cells where its vertices lie on the 5 cm grid
    at that size, or on its own grid where it is drawn in whole file units (a mesh drawn in
    cells); fitted to the hand where no unit makes its size plausible. ``repair`` is a level of
    ``haptics.objects.repair.LEVELS``; ``piece`` chooses one of several separate objects
    (default the largest).
    """
    return read_mesh(Path(path), scale, units, repair, piece).obj


def read_mesh(
    path: Path,
    scale: float | None = None,
    units: str | None = None,
    repair: str = DEFAULT_LEVEL,
    piece: int | None = None,
) -> MeshRead:
    """The file read, repaired and checked once, with everything ``mesh-info`` reports."""
    check_level(repair)
    given = given_scale(scale, units) if scale is not None or units is not None else None
    geometry = read_geometry(path)
    try:
        mesh, steps = lossless(geometry.vertices, geometry.faces, _seams(path))
    except BadObject as e:
        raise BadMesh(f"{path}: {e}") from e
    file = mesh.copy()
    watertight = "yes" if mesh.is_watertight and mesh.is_winding_consistent else "repaired"
    real = given or choose_units(path, float(mesh.extents.max()), geometry.model)
    whole = geometry.parts is None and len(mesh.split(only_watertight=False, repair=False)) == 1
    found = _as_cells(path, mesh, given, real) if whole else None
    if found is not None:
        chosen, obj = found
        return MeshRead(path, file, mesh, watertight, chosen.cells_per_unit, chosen.how, obj, steps, geometry.source)
    parts = geometry.parts
    try:
        repaired = repair_mesh(mesh, steps, real.cells_per_unit, repair, piece)
        unusable = _unusable(repaired, parts, real.cells_per_unit, piece)
    except BadObject as e:
        if geometry.fallback is None:
            raise BadMesh(f"{path}: {e}") from e
        repaired, unusable = None, str(e)
    if unusable and geometry.fallback is not None:
        # A model is one body: where its visual surface cannot be made one object, the union of
        # its collision geoms (what it collides as) is the surface.
        mesh, steps = lossless(*geometry.fallback, _seams(path))
        steps.insert(
            0, Step("collision surface", f"the visual mesh is unusable ({unusable}): the collision geoms' union")
        )
        try:
            collision = repair_mesh(mesh, steps, real.cells_per_unit, repair, piece)
        except BadObject as again:
            if repaired is None:
                raise BadMesh(f"{path}: {unusable}; its collision geoms neither: {again}") from again
        else:
            if repaired is None or collision.pieces == 1:
                repaired, file, watertight = collision, mesh.copy(), "repaired"
    solid = repaired.mesh
    if real.unit is None and given is None and repaired.pieces > 1:
        real = choose_units(path, float(solid.extents.max()), geometry.model)  # fitted: the chosen piece's own size
    if parts is not None and repaired.pieces > 1:
        parts = _parts_near(parts, solid, real.cells_per_unit)
    found = _as_cells(path, solid, given, real) if geometry.parts is None else None
    if found is not None:
        real, obj = found
    else:
        obj = _curved(path, solid, real.cells_per_unit, parts)
    return MeshRead(
        path,
        file,
        solid,
        watertight,
        real.cells_per_unit,
        real.how,
        obj,
        repaired.steps,
        geometry.source,
        repaired.pieces,
        parts is not None,
    )


MODEL_MISMATCH = 0.2
"""Cells (1 cm): a model's visual surface whose box lies further than this from its collision
geoms' is not the surface the hand feels (LIBERO's bigger milk carton: a visual 14 cm tall, boxes
22 cm)."""


def _unusable(repaired, parts, cells_per_unit: float, piece: int | None) -> str:
    """Why a model's repaired visual surface cannot be its surface (its collision geoms' union will
    be), or ""."""
    if repaired.pieces > 1 and piece is None:
        return f"it is {repaired.pieces} separate objects"
    if parts is None:
        return ""
    lo = np.min([np.asarray(v).min(axis=0) for v, _ in parts], axis=0)
    hi = np.max([np.asarray(v).max(axis=0) for v, _ in parts], axis=0)
    off = max(np.abs(lo - repaired.mesh.bounds[0]).max(), np.abs(hi - repaired.mesh.bounds[1]).max())
    if off * cells_per_unit > MODEL_MISMATCH:
        return f"its box lies up to {5 * off * cells_per_unit:.3g} cm from its collision geoms'"
    return ""


def _seams(path: Path) -> str:
    """Why a file's vertices come doubled (the welding step's label)."""
    suffix = path.suffix.lower()
    if suffix == ".stl":
        return "an STL file repeats each triangle's corners"
    if suffix in (".obj", ".glb", ".gltf", ".ply", ".off"):
        return "texture seams and split normals"
    return "the model's meshes meet at shared corners"


def _parts_near(parts, solid: trimesh.Trimesh, cells_per_unit: float):
    """The given collision parts that belong to the chosen object (within ``JOIN_GAP`` of its box)."""
    gap = JOIN_GAP / cells_per_unit
    lo, hi = solid.bounds[0] - gap, solid.bounds[1] + gap
    kept = [
        (v, f) for v, f in parts if (np.asarray(v).min(axis=0) <= hi).all() and (np.asarray(v).max(axis=0) >= lo).all()
    ]
    return kept or None


def _as_cells(path: Path, mesh, given: Scale | None, real: Scale):
    """``(scale, Box or Polycube)`` if the closed mesh is made of unit cells, else None."""
    if not (mesh.is_watertight and mesh.is_winding_consistent):
        return None
    if not np.isclose(np.abs(mesh.face_normals).max(axis=1), 1.0, atol=1e-6).all():
        return None
    try:
        chosen = given or _cell_scale(path, mesh.vertices, real)
        cube = Polycube(_cells(path, mesh, chosen.cells_per_unit), name=path.stem)
    except NotCells:
        return None  # axis-aligned but off the grid: a curved object after all
    if not np.isclose(mesh.area * chosen.cells_per_unit**2, cube.n_locations, rtol=1e-6):
        raise BadMesh(f"{path}: the surface does not match its cells (internal or doubled faces?)")
    return chosen, Box(cube.size) if cube.is_box else cube


MAX_PATCHES = 4_000
"""Most patches (cells of area) a curved object may have."""


def _curved(path: Path, mesh, cells_per_unit: float, parts) -> PatchedMesh:
    """The ``PatchedMesh`` of a repaired mesh that is not made of unit cells."""
    scaled = mesh.copy()
    scaled.apply_scale(cells_per_unit)
    if scaled.extents.max() < MIN_LENGTH or scaled.extents.min() < MIN_THICKNESS:
        cm = " x ".join(f"{5 * e:.3g}" for e in scaled.extents)
        times = max(MIN_LENGTH / scaled.extents.max(), MIN_THICKNESS / scaled.extents.min())
        raise BadMesh(
            f"{path}: too small for the hand: {cm} cm at {cells_per_unit:g} cells per unit (at least "
            f"{5 * MIN_LENGTH:g} cm long and {5 * MIN_THICKNESS:g} cm thick, the palm's pad being 4.5 cm): "
            f"--scale {cells_per_unit * times * 1.01:.3g} or more would make it large enough"
        )
    if scaled.area > MAX_PATCHES:
        raise BadMesh(f"{path}: {scaled.area:.0f} cells of surface, more than {MAX_PATCHES}; give a smaller --scale")
    given = None if parts is None else [(np.asarray(v) * cells_per_unit, np.asarray(f)) for v, f in parts]
    try:
        return PatchedMesh(scaled, name=path.stem, parts=given, cells_per_unit=cells_per_unit)
    except BadObject as e:
        raise BadMesh(f"{path}: {e}") from e
