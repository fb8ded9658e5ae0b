"""The fallback decomposition: a solid's voxels merged greedily into boxes. Always convex parts,
deterministic, numpy only (``haptics.objects.convex`` uses it where CoACD fails or fits poorly)."""

from __future__ import annotations

import numpy as np
import trimesh

MAX_BOXES = 1000
"""Most boxes the fallback gives (each is a mesh geom): no finer voxels are tried past it, and a
larger object gets coarser ones. The bunny's 329 boxes cost a MuJoCo action 1.13 times CoACD's
151 parts, its 551 boxes 1.38 times."""
VOXELS_PER_BOX = 12
"""About how many of the voxels its surface cuts the fallback covers with each box (the bunny 8.6,
the torus 15.5): a large object's voxels start as coarse as ``MAX_BOXES`` asks, not finer."""
MAX_VOXELS = 4_000_000
"""Most voxels in the fallback's grid (16 MB of its int32 counts); a larger object gets coarser voxels."""


def voxel_boxes(mesh: trimesh.Trimesh, pitch: float) -> tuple[list[tuple[np.ndarray, np.ndarray]], float]:
    """``(parts, pitch)``: the solid (``mesh``, closed and wound outwards, in cells) as voxels of
    ``pitch`` (coarser when that would give more than ``MAX_BOXES``), merged into boxes: always
    convex parts, deterministic, numpy only. A mesh thinner than a voxel everywhere is its hull."""
    grid = float(np.prod(mesh.extents) / MAX_VOXELS) ** (1 / 3)
    pitch = max(pitch, grid, float(np.sqrt(mesh.area / (MAX_BOXES * VOXELS_PER_BOX))))
    while True:
        solid, origin = _voxels(mesh, pitch)
        boxes = _cover(solid)
        if len(boxes) <= MAX_BOXES:
            break
        pitch *= max(1.1, np.sqrt(len(boxes) / MAX_BOXES))  # boxes go as the area over the pitch squared
    parts = []
    for lo, hi in boxes:
        box = trimesh.creation.box(bounds=(origin + (lo - 0.5) * pitch, origin + (hi - 0.5) * pitch))
        parts.append((np.asarray(box.vertices, dtype=np.float64), np.asarray(box.faces, dtype=np.int64)))
    if not parts:
        hull = mesh.convex_hull
        parts = [(np.asarray(hull.vertices, dtype=np.float64), np.asarray(hull.faces, dtype=np.int64))]
    return parts, pitch


def _voxels(mesh: trimesh.Trimesh, pitch: float) -> tuple[np.ndarray, np.ndarray]:
    """``(solid [nx, ny, nz] bool, centre of voxel 0)``: which voxel centres lie inside the mesh,
    by the winding number along each column of centres (+1 through a face facing down, -1 up)."""
    n = np.maximum(1, np.ceil(mesh.extents / pitch).astype(int))
    origin = mesh.bounds[0] + (mesh.extents - (n - 1) * pitch) / 2
    # columns moved off the grid by an irrational fraction of a voxel: none runs along an edge
    ox, oy = origin[:2] + pitch * 1e-4 * np.sqrt([2.0, 3.0])
    tri = mesh.triangles
    up = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[:, 2]
    tri, up = tri[up != 0], up[up != 0]
    x, y = tri[:, :, 0], tri[:, :, 1]
    i0 = np.ceil((x.min(axis=1) - ox) / pitch).astype(int).clip(0, n[0])
    i1 = np.floor((x.max(axis=1) - ox) / pitch).astype(int).clip(-1, n[0] - 1)
    j0 = np.ceil((y.min(axis=1) - oy) / pitch).astype(int).clip(0, n[1])
    j1 = np.floor((y.max(axis=1) - oy) / pitch).astype(int).clip(-1, n[1] - 1)
    ni, nj = np.maximum(0, i1 - i0 + 1), np.maximum(0, j1 - j0 + 1)
    count = ni * nj
    t = np.repeat(np.arange(len(tri)), count)  # every (triangle, column in its box) pair
    k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    ci, cj = i0[t] + k // nj[t], j0[t] + k % nj[t]
    px, py = ox + ci * pitch, oy + cj * pitch
    a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]

    def side(p, q):  # twice the signed area of (p, q, column)
        return (q[:, 0] - p[:, 0]) * (py - p[:, 1]) - (q[:, 1] - p[:, 1]) * (px - p[:, 0])

    wa, wb, wc = side(b, c), side(c, a), side(a, b)
    total = wa + wb + wc
    hit = (((wa >= 0) & (wb >= 0) & (wc >= 0)) | ((wa <= 0) & (wb <= 0) & (wc <= 0))) & (total != 0)
    z = (wa * a[:, 2] + wb * b[:, 2] + wc * c[:, 2])[hit] / total[hit]
    step = np.where(up[t[hit]] < 0, 1, -1)
    delta = np.zeros((n[0], n[1], n[2] + 1), dtype=np.int32)
    np.add.at(delta, (ci[hit], cj[hit], np.searchsorted(origin[2] + np.arange(n[2]) * pitch, z)), step)
    return np.cumsum(delta, axis=2)[:, :, : n[2]] > 0, origin


GROWTH_ORDERS = ((0, 1, 2), (1, 2, 0), (2, 0, 1))
"""Axis orders a box is grown in from its first voxel (the one covering most new voxels is kept):
overlapping boxes grown through solid voxels already covered, 0.5 to 0.7 times as many as
disjoint ones (the torus: 347 instead of 663)."""


def _cover(solid: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(low, high)`` voxel index ranges of boxes of solid voxels that cover ``solid``: greedily,
    from the first voxel not yet covered, each grown as far as the solid goes."""
    left = solid.copy()
    flat = left.reshape(-1)
    boxes, start = [], 0
    while True:
        start += int(flat[start:].argmax())  # the first voxel left (argmax stops at it)
        if not flat[start]:
            return boxes
        seed = np.array(np.unravel_index(start, solid.shape))
        grown = [_grow(solid, seed, order) for order in GROWTH_ORDERS]
        gains = [left[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]].sum() for lo, hi in grown]
        lo, hi = grown[int(np.argmax(gains))]
        left[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = False
        boxes.append((lo, hi))


def _grow(solid: np.ndarray, seed: np.ndarray, order: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = seed.copy(), seed + 1
    for axis in order:
        while hi[axis] < solid.shape[axis]:
            face = [slice(lo[i], hi[i]) for i in range(3)]
            face[axis] = slice(hi[axis], hi[axis] + 1)
            if not solid[tuple(face)].all():
                break
            hi[axis] += 1
    return lo, hi
