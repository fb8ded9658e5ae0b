"""Box objects: their unit-square locations, adjacency, geodesic distances and symmetries.

Geometry is kept in *doubled* integer coordinates: the box spans ``[0, 2X] x [0, 2Y] x [0, 2Z]``,
so every square centre, edge midpoint and half-cell offset is an exact integer. A unit vector
``d`` is a half-cell step in these coordinates and ``2 * d`` a whole cell.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

Vec = tuple[int, int, int]

FACES: tuple[str, ...] = ("+x", "-x", "+y", "-y", "+z", "-z")
"""Face names, by outward normal, in location-id order."""


class BadObject(ValueError):
    """An object that cannot be used: an unknown name, a zero or negative size, a broken mesh."""


def add(a: Vec, b: Vec, scale: int = 1) -> Vec:
    """``a + scale * b``, componentwise."""
    return (a[0] + scale * b[0], a[1] + scale * b[1], a[2] + scale * b[2])


def neg(a: Vec) -> Vec:
    return (-a[0], -a[1], -a[2])


def cross(a: Vec, b: Vec) -> Vec:
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def unit(axis: int, sign: int) -> Vec:
    v = [0, 0, 0]
    v[axis] = sign
    return (v[0], v[1], v[2])


def axis_of(v: Vec) -> int:
    """The axis (0, 1, 2) of an axis-aligned vector."""
    return next(i for i in range(3) if v[i] != 0)


def face_normal(face: str) -> Vec:
    """The outward unit normal of a face name such as ``"+z"``."""
    if face not in FACES:
        raise ValueError(f"unknown face {face!r}; faces are {', '.join(FACES)}")
    return unit("xyz".index(face[1]), 1 if face[0] == "+" else -1)


def face_name(normal: Vec) -> str:
    """The face name of an axis-aligned unit vector, e.g. ``(0, 0, -1) -> "-z"``."""
    axis = axis_of(normal)
    return ("+" if normal[axis] > 0 else "-") + "xyz"[axis]


@dataclasses.dataclass(frozen=True)
class Location:
    """One unit square of the surface: the label the metrics use."""

    id: int
    """Index in ``Box.locations``: faces in ``FACES`` order, then ``u``, then ``v``."""
    face: str
    """Outward normal of the face it lies on, e.g. ``"+z"``."""
    u: int
    """Cell index along the face's first tangent axis (x before y before z)."""
    v: int
    """Cell index along the face's second tangent axis."""
    centre: Vec
    """Centre of the square in doubled coordinates."""
    w: int | None = None
    """For objects with several planes per face direction (polycubes): the plane, in cells."""

    @property
    def name(self) -> str:
        if self.w is None:
            return f"({self.face}, {self.u}, {self.v})"
        return f"({self.face}@{self.w}, {self.u}, {self.v})"


class Box:
    """An ``X x Y x Z`` box of unit cells, spanning ``[0, X] x [0, Y] x [0, Z]``."""

    def __init__(self, size: Sequence[int]):
        size = tuple(int(s) for s in size)
        if len(size) != 3 or any(s < 1 for s in size):
            raise BadObject(f"box size must be three positive integers, got {size}")
        self.size: tuple[int, int, int] = (size[0], size[1], size[2])
        self.doubled: Vec = (2 * size[0], 2 * size[1], 2 * size[2])
        locations = []
        for face in FACES:
            axis = "xyz".index(face[1])
            plane = self.doubled[axis] if face[0] == "+" else 0
            a, b = [i for i in range(3) if i != axis]
            for u in range(self.size[a]):
                for v in range(self.size[b]):
                    c = [0, 0, 0]
                    c[axis], c[a], c[b] = plane, 2 * u + 1, 2 * v + 1
                    locations.append(Location(len(locations), face, u, v, (c[0], c[1], c[2])))
        self.locations: tuple[Location, ...] = tuple(locations)
        self._by_centre = {loc.centre: loc.id for loc in self.locations}

    def __repr__(self) -> str:
        return f"Box({self.size[0]}x{self.size[1]}x{self.size[2]})"

    @property
    def name(self) -> str:
        return "x".join(str(s) for s in self.size)

    @property
    def names(self) -> tuple[str, ...]:
        """Each location's readable name, by id."""
        return tuple(loc.name for loc in self.locations)

    @property
    def n_locations(self) -> int:
        return len(self.locations)

    def plane(self, normal: Vec) -> int:
        """Doubled coordinate, along the normal's axis, of the face with that outward normal."""
        axis = axis_of(normal)
        return self.doubled[axis] if normal[axis] > 0 else 0

    def on_face(self, normal: Vec, point: Vec) -> bool:
        """Whether ``point`` (doubled) is a square centre on the face with outward ``normal``."""
        loc = self._by_centre.get(point)
        return loc is not None and self.locations[loc].face == face_name(normal)

    def location_at(self, point: Vec) -> int | None:
        """The id of the square centred at ``point`` (doubled), or None."""
        return self._by_centre.get(point)

    def solid(self, cell: Vec) -> bool:
        """Whether unit cell ``cell`` (integer cell indices) belongs to the object."""
        return all(0 <= cell[i] < self.size[i] for i in range(3))

    def boxes(self) -> list[tuple[Vec, Vec]]:
        """The object as boxes of cells that partition it, each ``(low, high)`` in cell indices
        (``high`` exclusive): a box is one."""
        return [((0, 0, 0), tuple(self.size))]

    def inside(self, point: Vec) -> bool:
        """Whether ``point`` (doubled) lies in the object's interior or on a face between two of
        its cells: no hand segment can be centred there. Surface squares and air are not."""
        ranges = [[(c - 1) // 2] if c % 2 else [c // 2 - 1, c // 2] for c in point]
        return all(self.solid((i, j, k)) for i in ranges[0] for j in ranges[1] for k in ranges[2])

    @property
    def start_centre(self) -> Vec:
        """The RL start square: on +z, at the smallest x, then y (then the highest)."""
        top = [loc for loc in self.locations if loc.face == "+z"]
        best = min(top, key=lambda loc: (loc.centre[0], loc.centre[1], -loc.centre[2]))
        return best.centre

    @property
    def goal_centre(self) -> Vec:
        """The RL goal square: on -z, at the largest x, then y (then the lowest)."""
        bottom = [loc for loc in self.locations if loc.face == "-z"]
        best = max(bottom, key=lambda loc: (loc.centre[0], loc.centre[1], -loc.centre[2]))
        return best.centre

    def neighbours(self, location: int) -> list[int]:
        """The four edge-adjacent squares: up a concave edge, on across the plane, or down
        over a convex edge, whichever the surface does at each edge."""
        loc = self.locations[location]
        n = face_normal(loc.face)
        normal_axis = "xyz".index(loc.face[1])
        out = []
        for axis, sign in itertools.product(range(3), (1, -1)):
            if axis == normal_axis:
                continue
            d = unit(axis, sign)
            for point, normal in (
                (add(add(loc.centre, d), n), neg(d)),
                (add(loc.centre, d, 2), n),
                (add(add(loc.centre, d), neg(n)), d),
            ):
                if self.on_face(normal, point):
                    out.append(self._by_centre[point])
                    break
        return sorted(out)

    def geodesic(self) -> np.ndarray:
        """Shortest hop counts between all pairs of squares (BFS on the adjacency graph)."""
        p = self.n_locations
        rows, cols = [], []
        for i in range(p):
            for j in self.neighbours(i):
                rows.append(i)
                cols.append(j)
        graph = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(p, p))
        return shortest_path(graph, method="D", unweighted=True).astype(np.int64)

    def rotations(self) -> list[np.ndarray]:
        """The proper rotations (3x3 integer matrices) that map the box onto itself."""
        out = []
        for perm in itertools.permutations(range(3)):
            for signs in itertools.product((1, -1), repeat=3):
                m = np.zeros((3, 3), dtype=np.int64)
                for row, (col, s) in enumerate(zip(perm, signs, strict=True)):
                    m[row, col] = s
                if round(np.linalg.det(m)) != 1:
                    continue
                if all(self.size[row] == self.size[perm[row]] for row in range(3)):
                    out.append(m)
        return out

    def location_permutation(self, rotation: np.ndarray) -> np.ndarray:
        """``perm[i]`` = the square that square ``i`` is carried to by ``rotation``."""
        centre = np.array(self.size)  # the box centre, doubled
        perm = np.empty(self.n_locations, dtype=np.int64)
        for loc in self.locations:
            image = rotation @ (np.array(loc.centre) - centre) + centre
            perm[loc.id] = self._by_centre[(int(image[0]), int(image[1]), int(image[2]))]
        return perm

    def symmetry_orbits(self, landmarks: Sequence[int] = ()) -> np.ndarray:
        """Orbit label of each square under the rotations that fix every landmark square.

        Each landmark has an input bit of its own, so a symmetry must fix each one, not just
        the set. Squares of one orbit cannot be told apart from egocentric input alone.
        """
        fixed = [int(x) for x in landmarks]
        perms = [self.location_permutation(r) for r in self.rotations()]
        perms = [q for q in perms if all(q[x] == x for x in fixed)]
        labels = np.full(self.n_locations, -1, dtype=np.int64)
        for i in range(self.n_locations):
            if labels[i] < 0:
                labels[[q[i] for q in perms]] = labels.max() + 1
        return labels
