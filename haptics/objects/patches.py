"""Curved objects: any mesh that is not made of unit cells, its surface cut into patches.

A patch plays the part a unit square plays on a box: a location with an id and a name, about
one cell of area, so that the metrics (hit map, ``P_max``, ``D_geodesic``) mean the same thing.
The patches are geodesic Voronoi cells on the mesh's face graph: seeds by farthest-point
sampling (from the face nearest the RL-start corner, so the cut is deterministic), refined by
a few Lloyd steps. Two patches are neighbours when they share a mesh edge; the geodesic
distance between two patches is the shortest path on that graph weighted by centroid
distances, in cells (docs/model.md section 1).

Everything here is in cells, with the object spanning ``[0, X] x [0, Y] x [0, Z]`` like a box.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph
import trimesh

from haptics.objects.box import FACES, BadObject
from haptics.objects.convex import ConvexParts, convex_parts, given_parts
from haptics.objects.primitives import Primitive, fit_primitive

MAX_EDGE = 0.25
"""Longest mesh edge, in cells, kept for cutting patches (longer ones are subdivided): about 32
faces per patch of one cell."""
MAX_PATCH_FACES = 300_000
"""Most faces after subdivision (the cut would be slow): a large object's edges are kept longer,
up to ``LONGEST_EDGE``, to stay under it."""
LONGEST_EDGE = 0.5
"""Longest edge, in cells, that subdivision may keep on a large object (8 faces per patch)."""
LLOYD_STEPS = 3
SHARP_ANGLE = np.radians(30.0)
"""Edges whose faces meet at more than this are sharp (normals are not smoothed across them)."""
SYMMETRY_TOLERANCE = 0.02
"""Surface distance, in cells, within which a rotated object counts as itself."""


@dataclasses.dataclass(frozen=True)
class Symmetry:
    """What the patches' symmetry orbits account for (printed by ``mesh-info``)."""

    mesh_rotations: int
    """Axis-aligned proper rotations that map the mesh onto itself."""
    kept: int
    """Of those, the ones that also map patches onto patches (used for the orbits)."""
    sphere: bool
    """The mesh is a sphere: every rotation maps it onto itself."""


class PatchedMesh:
    """A curved object: a watertight mesh (in cells) and its surface patches."""

    def __init__(
        self,
        mesh: trimesh.Trimesh,
        name: str = "mesh",
        parts: list[tuple[np.ndarray, np.ndarray]] | None = None,
        cells_per_unit: float | None = None,
    ):
        """``mesh`` in cells; ``parts``: the convex parts it collides as, in the same frame, when
        the file gives them (an MJCF model's collision geoms); None: worked out when needed.
        ``cells_per_unit``: the scale its file was read at, for messages that suggest another."""
        self.cells_per_unit = cells_per_unit
        mesh = mesh.copy()
        offset = -mesh.bounds[0]
        mesh.apply_translation(offset)
        if parts is not None:
            self._parts = given_parts(mesh, [(np.asarray(v) + offset, np.asarray(f)) for v, f in parts])
        self.raw = mesh
        """The mesh as read (in cells): what MuJoCo collides and draws."""
        self._name = name
        extent = mesh.extents
        self.size = tuple(float(e) for e in extent)
        fine = _subdivided(mesh, name)
        self.mesh = fine
        """The mesh the patches are cut on: the same surface, edges of at most ``MAX_EDGE``."""
        self.smooth = trimesh.graph.smooth_shade(fine, angle=SHARP_ANGLE)
        """The same faces with normals averaged across smooth edges only (for the controller)."""
        n = max(2, round(float(fine.area)))
        self.face_patch = _cut(fine, n, start=self.corner_point(top=True))
        self.n_locations = n
        areas = fine.area_faces
        self.centroids = np.zeros((n, 3))
        self.normals = np.zeros((n, 3))
        self.areas = np.zeros(n)
        np.add.at(self.centroids, self.face_patch, fine.triangles_center * areas[:, None])
        np.add.at(self.normals, self.face_patch, fine.face_normals * areas[:, None])
        np.add.at(self.areas, self.face_patch, areas)
        self.centroids /= self.areas[:, None]
        self.normals /= np.linalg.norm(self.normals, axis=1, keepdims=True)
        self.centres, _, _ = trimesh.proximity.closest_point(fine, self.centroids)
        """A point on the surface at each patch's middle (where a hand is placed)."""
        pairs = self.face_patch[fine.face_adjacency]
        pairs = np.unique(np.sort(pairs[pairs[:, 0] != pairs[:, 1]], axis=1), axis=0)
        self.adjacent = pairs
        """``[e, 2]`` neighbouring patch pairs, each once."""
        self.faces_of = [FACES[_dominant(v)] for v in self.normals]
        """The box face each patch's normal is nearest (for names and colours only)."""
        self.start = self.patch_at(self.corner_point(top=True))
        """The RL start patch: under the corner of the top at the smallest x and y."""
        self.goal = self.patch_at(np.array(self.size) - self.centres[self.start])
        """The RL goal: under the start's point reflection through the object's centre."""

    def __repr__(self) -> str:
        return f"PatchedMesh({self._name!r}, {self.n_locations} patches)"

    @property
    def name(self) -> str:
        return self._name

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f"patch {i} ({f})" for i, f in enumerate(self.faces_of))

    def corner_point(self, top: bool) -> np.ndarray:
        corner = np.array([0.0, 0.0, self.size[2] if top else 0.0])
        point, _, _ = trimesh.proximity.closest_point(self.raw, corner[None])
        return point[0]

    def patch_at(self, point: np.ndarray) -> int:
        """The patch under the surface point nearest ``point`` (cells)."""
        return int(self.patches_at(np.asarray(point, dtype=np.float64)[None])[0])

    def patches_at(self, points: np.ndarray) -> np.ndarray:
        _, _, tri = trimesh.proximity.closest_point(self.mesh, points)
        return self.face_patch[tri]

    def neighbours(self, location: int) -> list[int]:
        a = self.adjacent
        return sorted(set(a[a[:, 0] == location, 1].tolist()) | set(a[a[:, 1] == location, 0].tolist()))

    def geodesic(self) -> np.ndarray:
        """``[p, p]`` shortest paths on the patch graph weighted by centroid distances (cells)."""
        if not hasattr(self, "_geodesic"):
            a = self.adjacent
            w = np.linalg.norm(self.centroids[a[:, 0]] - self.centroids[a[:, 1]], axis=1)
            g = scipy.sparse.coo_matrix((w, (a[:, 0], a[:, 1])), shape=(self.n_locations,) * 2)
            self._geodesic = scipy.sparse.csgraph.dijkstra(g.tocsr(), directed=False)
        return self._geodesic

    def collision_parts(self) -> ConvexParts:
        """The convex parts of the mesh, worked out (or read from the cache) once per object:
        every scene built for it (one per landmark set) collides with the same parts."""
        if not hasattr(self, "_parts"):
            self._parts = convex_parts(self.raw)
        return self._parts

    def collision_primitives(self) -> list[Primitive | None]:
        """For each of ``collision_parts()``, the box, sphere or capsule it is within
        ``PRIMITIVE_TOLERANCE``, or None; once per object. The scene collides spheres and capsules
        as those primitives (boxes too with ``SceneConfig.box_geoms``), the rest as meshes."""
        if not hasattr(self, "_primitives"):
            self._primitives = [fit_primitive(v) for v, _ in self.collision_parts().parts]
        return self._primitives

    # -- symmetry ----------------------------------------------------------------------------

    def symmetry(self) -> Symmetry:
        if not hasattr(self, "_symmetry"):
            self._symmetry, self._permutations = self._find_symmetry()
        return self._symmetry

    def _find_symmetry(self) -> tuple[Symmetry, list[np.ndarray]]:
        fine = self.mesh
        centre = fine.center_mass
        radii = np.linalg.norm(fine.vertices - centre, axis=1)
        sphere = bool(radii.std() <= SYMMETRY_TOLERANCE * 0.5 and fine.is_convex)
        inertia = fine.moment_inertia
        step = max(1, len(fine.vertices) // 400)
        probe = fine.vertices[::step]
        found, perms = 0, []
        for rot in _axis_rotations():
            if np.abs(rot @ inertia @ rot.T - inertia).max() > 1e-6 * np.abs(inertia).max():
                continue
            moved = (probe - centre) @ rot.T + centre
            _, dist, _ = trimesh.proximity.closest_point(fine, moved)
            if dist.max() > SYMMETRY_TOLERANCE:
                continue
            found += 1
            image = (self.centroids - centre) @ rot.T + centre
            d = np.linalg.norm(image[:, None] - self.centroids[None], axis=2)
            perm = d.argmin(axis=1)
            if d.min(axis=1).max() <= 0.25 and len(set(perm.tolist())) == self.n_locations:
                perms.append(perm)
        return Symmetry(mesh_rotations=found, kept=len(perms), sphere=sphere), perms

    def symmetry_orbits(self, landmarks: Sequence[int] = ()) -> np.ndarray:
        """Orbit label of each patch under the symmetries that fix every landmark patch.

        Each landmark has an input bit of its own, so a symmetry must fix each one, not just
        the set (as on boxes). The symmetries are the axis-aligned rotations that map both the
        mesh and its patches onto themselves; a sphere without landmarks is one orbit (every
        rotation maps it onto itself, whatever the cut). Continuous symmetries that remain
        (a cylinder's turn about its axis; a sphere's about the axis through one landmark) are
        not counted, so there the ceiling is an upper bound.
        """
        sym = self.symmetry()
        p = self.n_locations
        if sym.sphere and len(landmarks) == 0:
            return np.zeros(p, dtype=np.int64)
        fixed = [int(x) for x in landmarks]
        labels = np.arange(p)
        for perm in self._permutations:
            if any(perm[j] != j for j in fixed):
                continue
            for i in range(p):
                a, b = labels[i], labels[perm[i]]
                if a != b:
                    labels[labels == max(a, b)] = min(a, b)
        _, out = np.unique(labels, return_inverse=True)
        return out.astype(np.int64)


def _dominant(v: np.ndarray) -> int:
    axis = int(np.argmax(np.abs(v)))
    return 2 * axis + (0 if v[axis] > 0 else 1)


def _axis_rotations() -> list[np.ndarray]:
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            m = np.zeros((3, 3))
            m[range(3), perm] = signs
            if np.isclose(np.linalg.det(m), 1.0):
                out.append(m)
    return out


def _subdivided(mesh: trimesh.Trimesh, name: str) -> trimesh.Trimesh:
    edge = MAX_EDGE
    while True:
        if mesh.edges_unique_length.max() <= edge:
            return mesh
        v, f = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=edge, max_iter=20)
        if len(f) <= MAX_PATCH_FACES:
            break
        if edge >= LONGEST_EDGE:
            raise BadObject(f"{name}: {len(f)} faces once cut to {edge:g} cells; give a smaller --scale")
        edge = min(edge * 1.25, LONGEST_EDGE)
    # Not merged: subdivision shares each midpoint already, and merging would join the vertices a
    # solid keeps apart where it touches itself (manifold3d's), breaking its faces' adjacency.
    return trimesh.Trimesh(v, f, process=False)


def _cut(mesh: trimesh.Trimesh, n: int, start: np.ndarray) -> np.ndarray:
    """Each face's patch: geodesic Voronoi cells of farthest-point seeds."""
    centres = mesh.triangles_center
    a = mesh.face_adjacency
    w = np.linalg.norm(centres[a[:, 0]] - centres[a[:, 1]], axis=1)
    pairs = scipy.sparse.coo_matrix((w, (a[:, 0], a[:, 1])), shape=(len(centres),) * 2)
    graph = (pairs + pairs.T).tocsr()  # both ways: searched as directed, it is not transposed at every search
    if scipy.sparse.csgraph.connected_components(graph, directed=True, connection="weak")[0] != 1:
        raise BadObject("the mesh's surface is in more than one piece")
    seeds = [int(np.linalg.norm(centres - start, axis=1).argmin())]
    nearest = scipy.sparse.csgraph.dijkstra(graph, directed=True, indices=seeds[0])
    while len(seeds) < n:
        seeds.append(int(nearest.argmax()))
        # Only faces nearer the new seed than to every earlier one change: none lies further
        # from it than the current largest distance, so the search stops there.
        reach = scipy.sparse.csgraph.dijkstra(graph, directed=True, indices=seeds[-1], limit=float(nearest.max()))
        nearest = np.minimum(nearest, reach)
    areas = mesh.area_faces
    for _ in range(LLOYD_STEPS + 1):
        _, _, sources = scipy.sparse.csgraph.dijkstra(
            graph, directed=True, indices=seeds, min_only=True, return_predecessors=True
        )
        label = np.searchsorted(np.sort(seeds), sources)
        order = np.argsort(seeds)
        label = order[label]  # patch i is the cell of seeds[i]
        new = []
        for i in range(n):
            mine = np.flatnonzero(label == i)
            mean = (centres[mine] * areas[mine, None]).sum(axis=0) / areas[mine].sum()
            new.append(int(mine[np.linalg.norm(centres[mine] - mean, axis=1).argmin()]))
        if new == seeds:
            break
        seeds = new
    return label.astype(np.int64)
