"""Which pieces of a mesh file make one object: pieces that touch, overlap, nest or lie a few
millimetres apart are one object; pieces further apart are separate objects.

A file's surface often comes in several pieces: a scan in shells, a CAD export of parts that
touch, a game asset whose handle is a separate shell pushed into its body, a football of
panels, a model's pieces a millimetre apart. None of that makes two objects. Only pieces that
stand apart by more than ``JOIN_GAP`` (and are not inside one another) are separate objects: a
scene, from which one object is chosen (the largest by default).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from haptics.objects.formats import plural

JOIN_GAP = 0.1
"""Pieces within this many cells (5 mm) of each other are one object: a gap the 4.5 cm pad feels
as a crease, not a gap between two objects (a dog skull's teeth in their sockets, a book's pages
inside its cover). Further apart they are separate objects."""
SAMPLES_PER_GAP = 2.0
"""Surface samples per ``JOIN_GAP`` along the surface: the distance between two pieces is
measured on samples, so it is overestimated by at most the spacing (``JOIN_GAP / 2``)."""
MAX_SAMPLES = 60_000
"""Most samples of one piece (a large piece is sampled more sparsely; its vertices always count)."""
MIN_LENGTH = 0.4
"""Shortest largest extent, in cells (2 cm), of an object the hand explores: below it the 4.5 cm
pad covers the whole object from any side. Above it, whether the palm can rest on it is the
physics' to say (``haptics.physics.surface.SurfaceHands.rest_at``)."""
MIN_THICKNESS = 0.1
"""Thinnest extent, in cells (5 mm), of an object the hand explores: a domino or a plate is
explored, a sheet (a tablecloth) is not."""


@dataclasses.dataclass(frozen=True)
class Piece:
    """One object of a file: its pieces, and how large it is."""

    parts: tuple[trimesh.Trimesh, ...]
    hull_volume: float
    """Volume of the convex hull of its pieces, in file units cubed: how the objects are ranked."""
    extent: tuple[float, float, float]
    """Its bounding box, in file units."""

    @property
    def mesh(self) -> trimesh.Trimesh:
        return self.parts[0] if len(self.parts) == 1 else trimesh.util.concatenate(list(self.parts))


def objects(components: list[trimesh.Trimesh], cells_per_unit: float) -> list[Piece]:
    """The separate objects ``components`` (connected pieces of one file) make: those large and
    thick enough for the hand (``explorable``) first, each group largest first."""
    if len(components) == 1:
        return [_piece(components)]
    gap = JOIN_GAP / cells_per_unit
    parent = list(range(len(components)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    lo = np.array([c.bounds[0] for c in components]) - gap
    hi = np.array([c.bounds[1] for c in components]) + gap
    samples = [_samples(c, gap) for c in components]
    trees: dict[int, cKDTree] = {}
    # Pairs whose boxes, grown by the gap, overlap: the only ones that can be that near.
    near = np.all((lo[:, None] <= hi[None]) & (lo[None] <= hi[:, None]), axis=-1)
    for i, j in zip(*np.nonzero(np.triu(near, 1)), strict=True):
        i, j = int(i), int(j)
        if find(i) == find(j):
            continue
        if _near(i, j, samples, trees, gap) or _inside(components, samples, i, j):
            parent[find(j)] = find(i)
    groups: dict[int, list[trimesh.Trimesh]] = {}
    for i, c in enumerate(components):
        groups.setdefault(find(i), []).append(c)
    found = [_piece(g) for g in groups.values()]
    return sorted(found, key=lambda p: (not explorable(p.extent, cells_per_unit), -p.hull_volume))


def explorable(extent, cells_per_unit: float) -> bool:
    """Whether an object of ``extent`` (file units) is large and thick enough for the hand."""
    cells = np.asarray(extent) * cells_per_unit
    return bool(cells.max() >= MIN_LENGTH and cells.min() >= MIN_THICKNESS)


def _piece(parts: list[trimesh.Trimesh]) -> Piece:
    vertices = np.concatenate([p.vertices for p in parts])
    try:
        hull = trimesh.convex.convex_hull(vertices).volume
    except Exception:  # flat (qhull refuses): no volume at all
        hull = 0.0
    extent = vertices.max(axis=0) - vertices.min(axis=0)
    return Piece(tuple(parts), float(hull), tuple(float(e) for e in extent))


def _samples(mesh: trimesh.Trimesh, gap: float) -> np.ndarray:
    spacing = gap / SAMPLES_PER_GAP
    n = int(np.clip(mesh.area / spacing**2, 0, MAX_SAMPLES))
    points = [mesh.vertices]
    if n > 0:
        points.append(trimesh.sample.sample_surface(mesh, n, seed=0)[0])
    return np.concatenate(points)


def _near(i: int, j: int, samples: list[np.ndarray], trees: dict[int, cKDTree], gap: float) -> bool:
    """Whether pieces ``i`` and ``j`` come within ``gap`` (plus the samples' spacing)."""
    if i not in trees:
        trees[i] = cKDTree(samples[i])
    d, _ = trees[i].query(samples[j], distance_upper_bound=gap * (1 + 1 / SAMPLES_PER_GAP))
    return bool(np.isfinite(d).any())


def _inside(components: list[trimesh.Trimesh], samples: list[np.ndarray], i: int, j: int) -> bool:
    """Whether one piece lies inside the other, closed one (an inner shell, a liner)."""
    for outer, inner in ((i, j), (j, i)):
        o = components[outer]
        if not (o.is_watertight and o.is_winding_consistent):
            continue
        b = components[inner].bounds
        if (b[0] >= o.bounds[0]).all() and (b[1] <= o.bounds[1]).all() and o.contains(samples[inner][:1]).all():
            return True
    return False


def describe_left_out(left: list[Piece], cells_per_unit: float) -> str:
    """What choosing one object leaves out: how many, and the largest's size in cm."""
    if not left:
        return ""
    cm = 5.0 * cells_per_unit  # cells per unit -> cm per unit: a cell is 5 cm
    largest = max(left, key=lambda p: p.hull_volume)
    size = " x ".join(f"{e * cm:.3g}" for e in largest.extent)
    noun = plural(len(left), "other object")
    return f"{noun} left out ({'' if len(left) == 1 else 'the largest '}{size} cm)"
