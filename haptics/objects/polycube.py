"""Polycubes: objects made of unit cells glued face to face (an L, a T, stairs, an open box...)."""

from __future__ import annotations

import itertools

import numpy as np

from haptics.objects.box import FACES, BadObject, Box, Location, Vec


class Polycube(Box):
    """An object made of unit cells glued face to face (an L, a T, stairs, an open box...).

    Its locations are the cell faces not shared with another cell; squares meet flat, over
    convex edges and at concave edges. ``cells`` are integer cell indices, shifted so that the
    smallest index on each axis is 0; the object must be connected through faces.
    """

    def __init__(self, cells, name: str | None = None):
        cells = {tuple(int(c) for c in cell) for cell in cells}
        if not cells or any(len(c) != 3 for c in cells):
            raise BadObject("a polycube needs at least one cell of three integer indices")
        low = np.min(np.array(sorted(cells)), axis=0)
        self.cells: frozenset[Vec] = frozenset(
            (int(c[0] - low[0]), int(c[1] - low[1]), int(c[2] - low[2])) for c in cells
        )
        if not _face_connected(self.cells):
            raise BadObject("the cells are not connected face to face: they make more than one object")
        top = np.max(np.array(sorted(self.cells)), axis=0) + 1
        self.size = (int(top[0]), int(top[1]), int(top[2]))
        self.doubled = (2 * self.size[0], 2 * self.size[1], 2 * self.size[2])
        self._name = name
        locations = []
        for face in FACES:
            axis, sign = "xyz".index(face[1]), 1 if face[0] == "+" else -1
            a, b = [i for i in range(3) if i != axis]
            exposed = []
            for cell in self.cells:
                beyond = list(cell)
                beyond[axis] += sign
                if tuple(beyond) in self.cells:
                    continue
                plane = cell[axis] + (1 if sign > 0 else 0)
                exposed.append((plane, cell[a], cell[b]))
            for plane, u, v in sorted(exposed, key=lambda e: (e[1], e[2], e[0])):
                c = [0, 0, 0]
                c[axis], c[a], c[b] = 2 * plane, 2 * u + 1, 2 * v + 1
                locations.append(Location(len(locations), face, u, v, (c[0], c[1], c[2]), w=plane))
        self.locations = tuple(locations)
        self._by_centre = {loc.centre: loc.id for loc in self.locations}

    def __repr__(self) -> str:
        return f"Polycube({self.name}, {len(self.cells)} cells)"

    @property
    def name(self) -> str:
        return self._name or f"polycube-{len(self.cells)}"

    @property
    def is_box(self) -> bool:
        return len(self.cells) == self.size[0] * self.size[1] * self.size[2]

    def solid(self, cell: Vec) -> bool:
        return cell in self.cells

    def rotations(self) -> list[np.ndarray]:
        """The proper rotations (about the bounding box's centre) that map the cells onto themselves."""
        centre = np.array(self.size)  # the bounding box's centre, doubled
        doubled = 2 * np.array(sorted(self.cells)) + 1  # cell centres, doubled
        out = []
        for m in Box(self.size).rotations():
            image = (doubled - centre) @ m.T + centre
            if {(int(c[0]), int(c[1]), int(c[2])) for c in (image - 1) // 2} == self.cells:
                out.append(m)
        return out


def _face_connected(cells: frozenset) -> bool:
    todo, seen = [next(iter(cells))], set()
    while todo:
        c = todo.pop()
        if c in seen:
            continue
        seen.add(c)
        for axis, sign in itertools.product(range(3), (1, -1)):
            n = list(c)
            n[axis] += sign
            if tuple(n) in cells and tuple(n) not in seen:
                todo.append(tuple(n))
    return len(seen) == len(cells)
