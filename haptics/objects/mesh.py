"""User meshes as objects: import (STL, OBJ, PLY, GLB through trimesh), validate, scale to
cells and, for meshes made of unit cells, read the cells.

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

import warnings
from pathlib import Path

import numpy as np

from haptics.objects.box import BadObject, Box
from haptics.objects.patches import PatchedMesh
from haptics.objects.polycube import Polycube

MESH_SUFFIXES = (".stl", ".obj", ".ply", ".glb", ".gltf", ".off")
MAX_FACES = 200_000
"""More faces than this are refused (with the count): a unit-cell object needs far fewer."""
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
CELL_METRES = 0.05
"""One cell in metres (``haptics.physics.scene.SceneConfig.cell``): the hand's pads are 4.5 cm."""
GRID_TOLERANCE = 1e-6
"""Vertices within this many cells of a grid point count as on it."""


class BadMesh(BadObject):
    """A mesh file that cannot be made an object; the message names the file and the problem."""


class NotCells(BadMesh):
    """The mesh is not made of unit cells (it is read as a curved object instead)."""


CURVED_DEFAULT_CELLS = 4.0
"""Largest extent, in cells, of a curved mesh whose file units are not metres of a sensible size."""
CURVED_METRES = (1.0, 20.0)
"""A curved mesh is read in metres when its largest extent is this many cells (5 cm to 1 m)."""


def is_mesh_path(spec: str) -> bool:
    return Path(spec).suffix.lower() in MESH_SUFFIXES or Path(spec).is_file()


def _load(path: Path):
    import trimesh

    if not path.is_file():
        raise BadMesh(f"{path}: no such file")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise BadMesh(f"{path}: not a mesh file (expected one of {', '.join(MESH_SUFFIXES)})")
    try:
        mesh = trimesh.load(str(path), force="mesh", process=False)
    except Exception as e:  # trimesh raises many kinds of errors for files it cannot parse
        raise BadMesh(f"{path}: cannot read the mesh ({type(e).__name__}: {e})") from e
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0 or len(mesh.vertices) == 0:
        raise BadMesh(f"{path}: the mesh is empty (no faces)")
    return mesh


def _validate(path: Path, mesh) -> str:
    """Checks in the order a user would fix them; returns ``yes`` or ``repaired`` (watertight)."""
    import trimesh

    if not np.isfinite(mesh.vertices).all():
        bad = int((~np.isfinite(mesh.vertices)).any(axis=1).sum())
        raise BadMesh(f"{path}: {bad} vertices have NaN or infinite coordinates")
    if len(mesh.faces) > MAX_FACES:
        raise BadMesh(f"{path}: {len(mesh.faces)} faces, more than the {MAX_FACES} allowed; simplify it first")
    degenerate = int((mesh.area_faces <= 1e-12 * max(mesh.scale, 1e-12) ** 2).sum())
    if degenerate:
        raise BadMesh(f"{path}: {degenerate} degenerate faces (zero area)")
    mesh.merge_vertices()
    watertight = "yes"
    if not mesh.is_watertight:
        trimesh.repair.fill_holes(mesh)
        if not mesh.is_watertight:
            raise BadMesh(f"{path}: the mesh is not watertight (open edges that trimesh cannot close)")
        warnings.warn(f"{path}: the mesh was not watertight; holes were filled", stacklevel=3)
        watertight = "repaired"
    if not mesh.is_winding_consistent:
        raise BadMesh(f"{path}: inconsistent winding (neighbouring faces point opposite ways)")
    if mesh.volume < 0:
        mesh.invert()  # consistently wound inside out: turn it the right way
    return watertight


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


def load_object(path: str | Path, scale: float | None = None, units: str | None = None) -> Box | PatchedMesh:
    """The object a mesh file describes, in cells.

    ``scale`` is cells per file unit; ``units`` (``m``, ``cm``, ``mm``) converts through the
    5 cm cell; neither: metres when the vertices lie on the 5 cm grid (a cell the size of the
    hand), else the largest grid the vertices lie on is one cell (a mesh drawn in cells).
    """
    return read_mesh(Path(path), scale, units)[3]


def read_mesh(path: Path, scale: float | None, units: str | None):
    """``(mesh, watertight, cells per unit, object)``: the file read and checked once."""
    mesh = _load(path)
    watertight = _validate(path, mesh)
    if np.isclose(np.abs(mesh.face_normals).max(axis=1), 1.0, atol=1e-6).all():
        try:
            cells_per_unit = _scale(path, mesh, scale, units)
            cube = Polycube(_cells(path, mesh, cells_per_unit), name=path.stem)
        except NotCells:
            pass  # axis-aligned but off the grid: a curved object after all
        else:
            if not np.isclose(mesh.area * cells_per_unit**2, cube.n_locations, rtol=1e-6):
                raise BadMesh(f"{path}: the surface does not match its cells (internal or doubled faces?)")
            return mesh, watertight, cells_per_unit, Box(cube.size) if cube.is_box else cube
    return (mesh, watertight, *_curved(path, mesh, scale, units))


MAX_PATCHES = 2_000
"""Most patches (cells of area) a curved object may have."""


def _curved(path: Path, mesh, scale: float | None, units: str | None):
    """``(cells per unit, PatchedMesh)`` of a mesh that is not made of unit cells."""
    if scale is None and units is None:
        largest = float(mesh.extents.max())
        in_cells = largest / CELL_METRES
        lo, hi = CURVED_METRES
        cells_per_unit = 1.0 / CELL_METRES if lo <= in_cells <= hi else CURVED_DEFAULT_CELLS / largest
    else:
        cells_per_unit = _scale(path, mesh, scale, units)
    scaled = mesh.copy()
    scaled.apply_scale(cells_per_unit)
    if (scaled.extents < 1.0 - 1e-6).any():
        raise BadMesh(
            f"{path}: too small for the hand: {shown_size(scaled.extents)} cells at {cells_per_unit:g} cells per unit "
            "(at least 1 each; one cell is the 5 cm palm)"
        )
    if scaled.area > MAX_PATCHES:
        raise BadMesh(f"{path}: {scaled.area:.0f} cells of surface, more than {MAX_PATCHES}; give a smaller --scale")
    try:
        return cells_per_unit, PatchedMesh(scaled, name=path.stem)
    except BadObject as e:
        raise BadMesh(f"{path}: {e}") from e


def _scale(path: Path, mesh, scale: float | None, units: str | None) -> float:
    if scale is not None and units is not None:
        raise BadMesh("give --scale or --units, not both")
    if units is not None:
        if units not in UNITS:
            raise BadMesh(f"unknown units {units!r}; use one of {', '.join(UNITS)}")
        return UNITS[units] / CELL_METRES
    if scale is not None:
        if not scale > 0:
            raise BadMesh(f"--scale must be positive, got {scale}")
        return float(scale)
    return _default_scale(path, mesh.vertices)
