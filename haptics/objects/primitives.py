"""Convex parts that are boxes, spheres or capsules, recognised so that they can collide as
MuJoCo's primitives: a primitive geom costs a fraction of a mesh geom's narrow phase, and a sphere
or capsule is round where its mesh is faceted (the scene takes spheres and capsules; boxes only
with ``SceneConfig.box_geoms``, docs/decisions.md).

A part is taken as a primitive only when the two surfaces lie within ``PRIMITIVE_TOLERANCE`` of
each other both ways: a box's 8 corners and the part's within that of each other; a sphere's or
capsule's surface with the part's corners and points sampled on the part's hull that close to it,
and points sampled on it that close to the hull.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import trimesh

PRIMITIVE_TOLERANCE = 0.01
"""Cells (0.5 mm): how far apart a part's surface and its primitive's may lie, either way; the
layer ``haptics.objects.convex`` calls one the hand cannot feel (``MAX_VOLUME_LAYER``)."""
CHECK_POINTS = 400
"""Points sampled (seed 0) on each surface for the check both ways."""
KINDS = ("box", "sphere", "capsule")
"""What is tried, in turn: the first that fits is taken (a box's 8 corners lie on a sphere too)."""


@dataclasses.dataclass(frozen=True)
class Primitive:
    """A MuJoCo primitive geom, in the part's units: ``kind`` is ``box`` (``size``: half extents),
    ``sphere`` (``[radius]``) or ``capsule`` (``[radius, half length]`` along its local z)."""

    kind: str
    pos: np.ndarray
    """Centre, ``[3]``."""
    rotation: np.ndarray
    """``[3, 3]``: the columns are the geom's local axes."""
    size: np.ndarray
    error: float
    """The larger of the two surfaces' distances from each other (sampled), in the part's units."""

    @property
    def quat(self) -> np.ndarray:
        """The rotation as MuJoCo's ``wxyz`` quaternion."""
        transform = np.eye(4)
        transform[:3, :3] = self.rotation
        return trimesh.transformations.quaternion_from_matrix(transform)

    def scaled(self, factor: float) -> Primitive:
        """The same primitive with lengths times ``factor`` (cells to metres)."""
        return dataclasses.replace(self, pos=self.pos * factor, size=self.size * factor, error=self.error * factor)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance of ``points [n, 3]`` from the surface (negative inside)."""
        local = (points - self.pos) @ self.rotation
        if self.kind == "sphere":
            return np.linalg.norm(local, axis=1) - self.size[0]
        if self.kind == "capsule":
            r, half = self.size
            axis = np.zeros_like(local)
            axis[:, 2] = np.clip(local[:, 2], -half, half)
            return np.linalg.norm(local - axis, axis=1) - r
        q = np.abs(local) - self.size
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        return outside + np.minimum(q.max(axis=1), 0.0)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """About ``n`` points on the surface, spread by area, in the part's frame."""
        if self.kind == "box":
            mesh = trimesh.creation.box(extents=2 * self.size)
            local = _on_surface(mesh, n, rng)
        elif self.kind == "sphere":
            v = rng.normal(size=(n, 3))
            local = self.size[0] * v / np.linalg.norm(v, axis=1, keepdims=True)
        else:
            r, half = self.size
            mesh = trimesh.creation.capsule(height=2 * half, radius=r, count=[24, 24])
            local = _on_surface(mesh, n, rng)
            axis = np.zeros_like(local)
            axis[:, 2] = np.clip(local[:, 2], -half, half)
            radial = local - axis
            local = axis + r * radial / np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-12)
        return local @ self.rotation.T + self.pos


def fit_primitive(vertices: np.ndarray, tolerance: float = PRIMITIVE_TOLERANCE) -> Primitive | None:
    """The primitive the convex part with ``vertices [v, 3]`` is, within ``tolerance`` both ways,
    or None (a part of a scan is seldom one). A box is recognised by its 8 corners (the two
    corner sets within ``tolerance`` of each other: exact, the hulls are no further apart); a
    sphere or a capsule by the part's corners on its surface, then by points sampled on both
    surfaces."""
    points = np.unique(np.asarray(vertices, dtype=np.float64), axis=0)
    if len(points) < 4:
        return None
    for kind in KINDS:
        if kind == "box":
            box = _box(points, tolerance)
            if box is not None:
                return box
            continue
        guess = _GUESSES[kind](points)
        if guess is None or np.abs(guess.distance(points)).max() > tolerance:
            continue  # the cheap test first: the part's corners on the guess's surface
        try:
            hull = trimesh.convex.convex_hull(points)
        except Exception:  # flat or degenerate points: no solid to fit
            return None
        if hull.volume <= 0.0:
            return None
        error = _separation(hull, guess)
        if error <= tolerance:
            return dataclasses.replace(guess, error=error)
    return None


def _separation(hull: trimesh.Trimesh, guess: Primitive) -> float:
    """The larger sampled distance: from the hull's surface to the guess's, and back."""
    rng = np.random.default_rng(0)
    on_hull = _on_surface(hull, CHECK_POINTS, rng)
    there = float(np.abs(guess.distance(on_hull)).max())
    on_guess = guess.sample(CHECK_POINTS, rng)
    _, back, _ = trimesh.proximity.closest_point(hull, on_guess)
    return max(there, float(np.max(back)))


def _on_surface(mesh: trimesh.Trimesh, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points on ``mesh``'s faces, spread by area (a seeded stand-in for trimesh's sampler)."""
    area = np.asarray(mesh.area_faces)
    face = rng.choice(len(area), size=n, p=area / area.sum())
    a, b = rng.random((2, n, 1))
    flip = (a + b) > 1.0
    a, b = np.where(flip, 1.0 - a, a), np.where(flip, 1.0 - b, b)
    tri = np.asarray(mesh.triangles)[face]
    return tri[:, 0] + a * (tri[:, 1] - tri[:, 0]) + b * (tri[:, 2] - tri[:, 0])


def _sphere(p: np.ndarray) -> Primitive | None:
    """The sphere through the corners ``p`` by least squares (``|p|^2 = 2 c.p + r^2 - |c|^2``)."""
    a = np.column_stack([2 * p, np.ones(len(p))])
    solution, *_ = np.linalg.lstsq(a, (p**2).sum(axis=1), rcond=None)
    centre = solution[:3]
    radius = float(np.linalg.norm(p - centre, axis=1).mean())
    return Primitive("sphere", centre, np.eye(3), np.array([radius]), 0.0)


def _capsule(p: np.ndarray) -> Primitive | None:
    """A capsule along the corners' longest principal axis, its radius their largest distance
    from that axis (a capsule's end caps hold corners nearer the axis)."""
    centre = p.mean(axis=0)
    _, _, axes = np.linalg.svd(p - centre, full_matrices=False)
    axis = axes[0]
    along = (p - centre) @ axis
    mid = (along.max() + along.min()) / 2
    centre = centre + mid * axis
    along = along - mid
    radius = float(np.linalg.norm((p - centre) - np.outer(along, axis), axis=1).max())
    half = float(np.abs(along).max()) - radius
    if half <= 0.0:
        return None  # as long as it is wide: a sphere or nothing
    return Primitive("capsule", centre, _frame(axis), np.array([radius, half]), 0.0)


def _box(p: np.ndarray, tolerance: float) -> Primitive | None:
    """The box whose 8 corners the corners ``p`` are, each within ``tolerance`` of one of the
    other set (trimesh's smallest oriented bounding box gives its frame), or None."""
    if len(p) != 8:
        return None
    low, high = p.min(axis=0), p.max(axis=0)
    frames = [((low + high) / 2, np.eye(3), (high - low) / 2)]  # axis-aligned first (voxel boxes): cheap
    for centre, rotation, half in frames:
        if (half <= 0).any():
            return None
        signs = np.array(list(np.ndindex(2, 2, 2)), dtype=np.float64) * 2 - 1
        corners = (signs * half) @ rotation.T + centre
        apart = np.linalg.norm(p[:, None] - corners[None], axis=2)
        error = float(max(apart.min(axis=0).max(), apart.min(axis=1).max()))
        if error <= tolerance:
            return Primitive("box", centre, rotation, half, error)
        if len(frames) == 1:  # turned: trimesh's smallest oriented bounding box gives the frame
            to_origin, extents = trimesh.bounds.oriented_bounds(p)
            from_origin = np.linalg.inv(to_origin)
            turned = from_origin[:3, :3].copy()
            if np.linalg.det(turned) < 0:
                turned[:, 2] *= -1.0  # a box is its own mirror image: keep the frame right-handed
            frames.append((from_origin[:3, 3].copy(), turned, np.asarray(extents, dtype=np.float64) / 2))
    return None


def _frame(z: np.ndarray) -> np.ndarray:
    """A right-handed rotation whose third column is the unit vector ``z``."""
    z = z / np.linalg.norm(z)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


_GUESSES = {"sphere": _sphere, "capsule": _capsule}
