"""Watertight remeshing: a surface rebuilt as the boundary of a solid, by a level set (manifold3d)
of a field sampled on a grid well below a cell.

Two uses, both last resorts of ``haptics.objects.repair``:

``thickened``  one open piece (a single-walled mug, a scan with large holes) becomes the solid
               around its surface, ``REMESH_THICKNESS`` thick on each side;
``whole``      the pieces of one object (``haptics.objects.pieces``) that will not join as they
               are (shells a few millimetres apart, pieces that cross, nested shells) become one
               solid: the union of the closed pieces' insides and the open pieces' thickened
               surfaces, with the gaps between them up to ``haptics.objects.pieces.JOIN_GAP``
               closed (a morphological closing); cavities inside it are filled.
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy import ndimage
from scipy.spatial import cKDTree

from haptics.objects.box import BadObject
from haptics.objects.pieces import JOIN_GAP

REMESH_STEP = 0.06
"""Grid step of the watertight remesh, in cells (3 mm)."""
REMESH_THICKNESS = 0.06
"""Half the thickness, in cells, of the solid the remesh wraps around an open surface."""
REMESH_MAX_POINTS = 4_000_000
"""Most grid points a remesh evaluates (the step grows on large objects to stay under it)."""
SIGN_BAND = 2.0
"""Grid steps from a closed surface within which inside and outside are told by the nearest
surface point's normal; further away, by a flood fill from the grid's border (both exact there)."""


class RemeshFailed(BadObject):
    """The level set found no surface (the mesh is thinner than its grid)."""


class _Grid:
    """A regular grid over a padded box, its step grown until it has at most ``REMESH_MAX_POINTS``."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray, step: float, pad: float):
        lo, hi = lo - pad, hi + pad
        n = np.ceil((hi - lo) / step).astype(int) + 1
        while np.prod(n) > REMESH_MAX_POINTS:
            step *= 1.25
            n = np.ceil((hi - lo) / step).astype(int) + 1
        self.lo, self.step, self.n = lo, step, n
        self.hi = lo + step * (n - 1)

    def points(self) -> np.ndarray:
        axes = [self.lo[i] + self.step * np.arange(self.n[i]) for i in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)

    def surface(self, field: np.ndarray) -> trimesh.Trimesh:
        """The level set ``field = 0`` (positive inside), trilinearly interpolated, outwards."""
        import manifold3d

        inv = 1.0 / self.step
        x0, y0, z0 = (float(c) for c in self.lo)
        nx, ny, nz = (int(k) for k in self.n)
        flat = field.reshape(-1).tolist()  # a list: indexing it is several times faster than an array
        sy, sx = nz, ny * nz

        def sdf(x: float, y: float, z: float) -> float:
            # manifold3d asks for points within the grid's bounds: only the last cell needs clamping
            u, v, w = (x - x0) * inv, (y - y0) * inv, (z - z0) * inv
            i, j, k = int(u), int(v), int(w)
            if i > nx - 2:
                i = nx - 2
            if j > ny - 2:
                j = ny - 2
            if k > nz - 2:
                k = nz - 2
            a, b, c = u - i, v - j, w - k
            o = i * sx + j * sy + k
            c00 = flat[o] + (flat[o + sx] - flat[o]) * a
            c10 = flat[o + sy] + (flat[o + sx + sy] - flat[o + sy]) * a
            c01 = flat[o + 1] + (flat[o + sx + 1] - flat[o + 1]) * a
            c11 = flat[o + sy + 1] + (flat[o + sx + sy + 1] - flat[o + sy + 1]) * a
            return (c00 + (c10 - c00) * b) + ((c01 + (c11 - c01) * b) - (c00 + (c10 - c00) * b)) * c

        bounds = [*self.lo.tolist(), *self.hi.tolist()]
        m = manifold3d.Manifold.level_set(sdf, bounds, self.step, 0.0)
        out = m.to_mesh()
        mesh = trimesh.Trimesh(
            np.asarray(out.vert_properties[:, :3], dtype=np.float64), np.asarray(out.tri_verts), process=False
        )  # not merged: manifold3d keeps apart the vertices where the surface touches itself
        if len(mesh.faces) == 0:
            raise RemeshFailed("the remesh found no surface (the mesh is thinner than its grid)")
        return mesh


def _distances(pieces: list[trimesh.Trimesh], points: np.ndarray, spacing: float, band: float):
    """Distance from each point to the pieces' surfaces (dense samples and vertices), the nearest
    sample and the outward normal of its face; beyond ``band``, the distance is ``band`` (the
    field is needed exactly only near the surface) and the sample and normal are zero."""
    samples, normals = [], []
    for p in pieces:
        count = int(np.clip(p.area / spacing**2, 2_000, 2_000_000 // max(1, len(pieces))))
        s, faces = trimesh.sample.sample_surface(p, count, seed=2)
        samples += [s, p.vertices]
        normals += [p.face_normals[faces], p.vertex_normals]
    samples, normals = np.concatenate(samples), np.concatenate(normals)
    dist, index = cKDTree(samples).query(points, distance_upper_bound=band, workers=-1)
    far = ~np.isfinite(dist)
    index[far] = 0
    nearest, normal = samples[index], normals[index]
    nearest[far], normal[far], dist[far] = 0.0, 0.0, band
    return dist, normal, nearest


def thickened(piece: trimesh.Trimesh, cells_per_unit: float) -> trimesh.Trimesh:
    """The boundary of ``piece``'s surface thickened by ``REMESH_THICKNESS``: always watertight."""
    t = REMESH_THICKNESS / cells_per_unit
    grid = _Grid(*piece.bounds, REMESH_STEP / cells_per_unit, 3 * t)
    dist, _, _ = _distances([piece], grid.points(), grid.step / 3, band=2 * t + 2 * grid.step)
    out = grid.surface(t - dist)
    shells = out.split(only_watertight=False, repair=False)
    if len(shells) > 1:  # the thickened shell of a closed-but-broken surface has an inner wall too
        out = max(shells, key=lambda p: p.area)
    return outwards(out)


def whole(pieces: list[trimesh.Trimesh], cells_per_unit: float) -> trimesh.Trimesh:
    """``pieces`` of one object made one watertight solid (see the module's docstring)."""
    t = REMESH_THICKNESS / cells_per_unit
    closing = JOIN_GAP / 2 / cells_per_unit
    lo = np.min([p.bounds[0] for p in pieces], axis=0)
    hi = np.max([p.bounds[1] for p in pieces], axis=0)
    grid = _Grid(lo, hi, REMESH_STEP / cells_per_unit, 2 * closing + 3 * t + 3 * REMESH_STEP / cells_per_unit)
    points = grid.points()
    spacing = grid.step / 3
    band = 2 * closing + 2 * t + SIGN_BAND * grid.step + 2 * grid.step  # beyond it, only the sign matters
    field = np.full(len(points), -band)
    closed = [p for p in pieces if p.is_watertight and p.is_winding_consistent]
    open_ = [p for p in pieces if not (p.is_watertight and p.is_winding_consistent)]
    if closed:
        dist, normal, nearest = _distances(closed, points, spacing, band)
        close = dist < SIGN_BAND * grid.step
        inside = ~_outside(~close, grid.n)  # far from the surfaces: not reachable from the border
        near = np.einsum("ij,ij->i", nearest - points, normal) > 0  # the surface lies outwards of the point
        inside = np.where(close, near, inside)
        field = np.where(inside, dist, -dist)
    if open_:
        dist, _, _ = _distances(open_, points, spacing, band)
        field = np.maximum(field, t - dist)
    field = np.maximum(field, _closed(field, grid, closing))
    out = grid.surface(field)
    shells = out.split(only_watertight=False, repair=False)
    if len(shells) > 1:  # what stays apart after closing, and the walls of cavities: the largest solid
        out = max(shells, key=lambda s: abs(s.volume) if s.is_watertight else 0.0)
    return outwards(out)


def _outside(free: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Grid points of ``free`` connected to the grid's border through ``free`` points."""
    free = free.reshape(n)
    labels, _ = ndimage.label(free)
    faces = (labels[0], labels[-1], labels[:, 0], labels[:, -1], labels[:, :, 0], labels[:, :, -1])
    border = np.unique(np.concatenate([f.ravel() for f in faces]))
    border = border[border > 0]
    return np.isin(labels, border).ravel()


def _closed(field: np.ndarray, grid: _Grid, radius: float) -> np.ndarray:
    """The field of the solid ``field > 0`` closed by ``radius`` (grown, then shrunk back), on the
    grid's resolution; one step shy, so that where the closing adds nothing the exact field wins."""
    grown = (field > -radius).reshape(grid.n)
    inside = ndimage.distance_transform_edt(grown) * grid.step
    outside = ndimage.distance_transform_edt(~grown) * grid.step
    signed = np.where(grown, inside, -outside)
    return (signed - radius - grid.step).ravel()


def outwards(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """``mesh`` with its faces wound alike, facing outwards."""
    trimesh.repair.fix_normals(mesh)
    if mesh.volume < 0:
        mesh.invert()
    return mesh
