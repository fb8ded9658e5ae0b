"""Polycubes: objects made of unit cells glued face to face (an L, a T, stairs, an open box...)."""

from __future__ import annotations

import itertools

import numpy as np

from haptics.objects.box import FACES, BadObject, Box, Location, Vec

BOX_SEARCH_BUDGET = 20_000
"""Boxes tried in the search for a polycube's fewest boxes (``Polycube.boxes``)."""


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

    def boxes(self, budget: int = BOX_SEARCH_BUDGET) -> list[tuple[Vec, Vec]]:
        """The fewest boxes of cells that partition the cells exactly, each ``(low, high)``
        (``high`` exclusive), in a fixed order.

        A search: the lowest cell not yet covered is the low corner of its box, so the boxes
        starting there are tried (the largest first) and the search goes on from each. Exact
        within ``budget`` boxes tried; beyond it, the best partition found (the first found is
        the greedy one: the largest box at each lowest cell)."""
        cells = self.cells
        best: list[list[tuple[Vec, Vec]]] = []
        tried = 0

        def starting_at(low: Vec, free: frozenset) -> list[tuple[Vec, Vec]]:
            out = []
            x0, y0, z0 = low
            x1 = x0
            while (x1, y0, z0) in free:
                x1 += 1
            for x in range(x1, x0, -1):
                y1 = y0
                while all((i, y1, z0) in free for i in range(x0, x)):
                    y1 += 1
                for y in range(y1, y0, -1):
                    z1 = z0
                    while all((i, j, z1) in free for i in range(x0, x) for j in range(y0, y)):
                        z1 += 1
                    for z in range(z1, z0, -1):
                        out.append((low, (x, y, z)))
            return sorted(out, key=lambda b: -np.prod(np.subtract(b[1], b[0])))

        def search(free: frozenset, chosen: list[tuple[Vec, Vec]]) -> None:
            nonlocal tried
            if not free:
                if not best or len(chosen) < len(best[0]):
                    best[:] = [list(chosen)]
                return
            if best and (len(chosen) + 1 >= len(best[0]) or tried >= budget):
                return
            low = min(free)
            for box in starting_at(low, free):
                tried += 1
                (x0, y0, z0), (x1, y1, z1) = box
                inner = {(i, j, k) for i in range(x0, x1) for j in range(y0, y1) for k in range(z0, z1)}
                search(free - inner, [*chosen, box])

        search(frozenset(cells), [])
        return best[0]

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
