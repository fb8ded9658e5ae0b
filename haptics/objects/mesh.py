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
from haptics.objects.polycube import Polycube
from haptics.objects.repair import DEFAULT_LEVEL, Step, check_level, lossless
from haptics.objects.repair import repair as repair_mesh

MESH_SUFFIXES = SUFFIXES
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
CELL_METRES = 0.05
"""One cell in metres (``haptics.physics.scene.SceneConfig.cell``): the hand's pads are 4.5 cm."""
GRID_TOLERANCE = 1e-6
"""Vertices within this many cells of a grid point count as on it."""


class NotCells(BadMesh):
    """The mesh is not made of unit cells (it is read as a curved object instead)."""


CURVED_DEFAULT_CELLS = 4.0
"""Largest extent, in cells, of a curved mesh whose file units are not metres of a sensible size."""
CURVED_METRES = (1.0, 20.0)
"""A curved mesh is read in metres when its largest extent is this many cells (5 cm to 1 m)."""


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
    """How ``cells_per_unit`` was chosen (``metres``, ``--units cm``, ``--scale``, ``own grid``, ``fitted``)."""
    obj: Box | PatchedMesh
    steps: list[Step]
    """The repair steps that changed something (``haptics.objects.repair``)."""
    source: str
    """What the file held (``mesh``, ``scene of N mesh nodes``, ``MJCF model: ...``)."""
    pieces: int = 1
    """Separate objects in the file (one was chosen with ``--piece`` when more)."""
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


def _default_scale(path: Path, vertices: np.ndarray) -> float:
    """Metres (a cell is 5 cm, the hand's size) when the vertices lie on that grid and the
    object stays small; otherwise the mesh's own grid (a mesh drawn in cells, say)."""
    metres = 1.0 / CELL_METRES
    extent = (vertices.max(axis=0) - vertices.min(axis=0)) * metres
    if _on_grid(vertices, metres) and np.prod(np.maximum(np.round(extent), 1)) <= MAX_CELLS:
        return metres
    own = _grid_scale(path, vertices)
    if np.prod((vertices.max(axis=0) - vertices.min(axis=0)) * own) > MAX_CELLS:
        raise NotCells(
            f"{path}: not made of unit cells (its vertices lie on no grid of at most {MAX_CELLS} cells, "
            "in metres or in its own units)"
        )
    return own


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
    if (extent < 1.0 - 1e-6).any():
        shown = " x ".join(f"{e:.3g}" for e in extent)
        raise BadMesh(f"{path}: too small for the hand: {shown} cells at {scale:g} cells per unit (at least 1 each)")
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

    ``scale`` is cells per file unit; ``units`` (``m``, ``cm``, ``mm``) converts through the
    5 cm cell; neither: metres when the vertices lie on the 5 cm grid (a cell the size of the
    hand) or a curved object's size is plausible in metres, else the largest grid the vertices
    lie on is one cell (a mesh drawn in cells). ``repair`` is a level of
    ``haptics.objects.repair.LEVELS``; ``piece`` chooses one of several separate objects.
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
    geometry = read_geometry(path)
    try:
        mesh, steps = lossless(geometry.vertices, geometry.faces)
    except BadObject as e:
        raise BadMesh(f"{path}: {e}") from e
    file = mesh.copy()
    watertight = "yes" if mesh.is_watertight and mesh.is_winding_consistent else "repaired"
    whole = geometry.parts is None and len(mesh.split(only_watertight=False, repair=False)) == 1
    found = _as_cells(path, mesh, scale, units) if whole else None
    if found is not None:
        cells_per_unit, how, obj = found
        return MeshRead(path, file, mesh, watertight, cells_per_unit, how, obj, steps, geometry.source)
    cells_per_unit, how = _curved_scale(path, mesh, scale, units)
    try:
        repaired = repair_mesh(mesh, steps, cells_per_unit, repair, piece)
    except BadObject as e:
        raise BadMesh(f"{path}: {e}") from e
    solid = repaired.mesh
    if how in ("metres", "fitted") and repaired.pieces > 1:
        cells_per_unit, how = _curved_scale(path, solid, scale, units)  # the chosen piece's own size
    found = _as_cells(path, solid, scale, units) if geometry.parts is None else None
    if found is not None:
        cells_per_unit, how, obj = found
    else:
        obj = _curved(path, solid, cells_per_unit, geometry.parts)
    return MeshRead(
        path,
        file,
        solid,
        watertight,
        cells_per_unit,
        how,
        obj,
        repaired.steps,
        geometry.source,
        repaired.pieces,
        geometry.parts is not None,
    )


def _as_cells(path: Path, mesh, scale: float | None, units: str | None):
    """``(cells per unit, how, Box or Polycube)`` if the closed mesh is made of unit cells, else None."""
    if not (mesh.is_watertight and mesh.is_winding_consistent):
        return None
    if not np.isclose(np.abs(mesh.face_normals).max(axis=1), 1.0, atol=1e-6).all():
        return None
    try:
        cells_per_unit, how = _scale(path, mesh, scale, units)
        cube = Polycube(_cells(path, mesh, cells_per_unit), name=path.stem)
    except NotCells:
        return None  # axis-aligned but off the grid: a curved object after all
    if not np.isclose(mesh.area * cells_per_unit**2, cube.n_locations, rtol=1e-6):
        raise BadMesh(f"{path}: the surface does not match its cells (internal or doubled faces?)")
    return cells_per_unit, how, Box(cube.size) if cube.is_box else cube


MAX_PATCHES = 2_000
"""Most patches (cells of area) a curved object may have."""
MIN_THICKNESS = 0.2
"""Thinnest extent, in cells (1 cm), of a curved object: a plate or a tray is explored, a sheet is not."""


def _curved_scale(path: Path, mesh, scale: float | None, units: str | None) -> tuple[float, str]:
    """Cells per file unit of a curved mesh: metres when its size is plausible in metres."""
    if scale is None and units is None:
        largest = float(mesh.extents.max())
        if largest <= 0:
            raise BadMesh(f"{path}: the mesh is flat (no extent)")
        lo, hi = CURVED_METRES
        if lo <= largest / CELL_METRES <= hi:
            return 1.0 / CELL_METRES, "metres"
        return CURVED_DEFAULT_CELLS / largest, "fitted"
    return _given_scale(scale, units)


def _curved(path: Path, mesh, cells_per_unit: float, parts) -> PatchedMesh:
    """The ``PatchedMesh`` of a repaired mesh that is not made of unit cells."""
    scaled = mesh.copy()
    scaled.apply_scale(cells_per_unit)
    if scaled.extents.max() < 1.0 - 1e-6 or scaled.extents.min() < MIN_THICKNESS:
        raise BadMesh(
            f"{path}: too small for the hand: {shown_size(scaled.extents)} cells at {cells_per_unit:g} cells per unit "
            f"(at least 1 cell long and {MIN_THICKNESS} thick; one cell is the 5 cm palm): give --scale or --units"
        )
    if scaled.area > MAX_PATCHES:
        raise BadMesh(f"{path}: {scaled.area:.0f} cells of surface, more than {MAX_PATCHES}; give a smaller --scale")
    given = None if parts is None else [(np.asarray(v) * cells_per_unit, np.asarray(f)) for v, f in parts]
    try:
        return PatchedMesh(scaled, name=path.stem, parts=given)
    except BadObject as e:
        raise BadMesh(f"{path}: {e}") from e


def _given_scale(scale: float | None, units: str | None) -> tuple[float, str]:
    if scale is not None and units is not None:
        raise BadMesh("give --scale or --units, not both")
    if units is not None:
        if units not in UNITS:
            raise BadMesh(f"unknown units {units!r}; use one of {', '.join(UNITS)}")
        return UNITS[units] / CELL_METRES, f"--units {units}"
    if not scale > 0:
        raise BadMesh(f"--scale must be positive, got {scale}")
    return float(scale), "--scale"


def _scale(path: Path, mesh, scale: float | None, units: str | None) -> tuple[float, str]:
    if scale is not None or units is not None:
        return _given_scale(scale, units)
    found = _default_scale(path, mesh.vertices)
    return found, "metres" if np.isclose(found, 1.0 / CELL_METRES) else "own grid"
