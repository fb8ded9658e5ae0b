"""The palm/finger hand on curved objects (``haptics.objects.patches.PatchedMesh``).

The hand and its controller are those of every object (``haptics.physics.touch.TouchHands``):
they never read the object. The mesh is used only to build the scene, to label the square under
the hand for observers (``SurfaceIndex``: nearest points on the mesh) and, when the experimenter
puts a hand down (``SurfaceHands.pose_at``), to stand the flat pad where it first touches what
MuJoCo collides (``PadRest``: the object's convex parts under the pad's square).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from haptics.objects.patches import PatchedMesh
from haptics.physics.hands import CONTACT_TOLERANCE, PhysicsConfig
from haptics.physics.motion import Pose
from haptics.physics.placement import Placement
from haptics.physics.touch import TouchHands

MAX_LIFT = 0.25
"""Highest a pad is lifted above its foot to rest on the object, in cells: more, and the surface
rises so steeply round the foot (a crevice, a fold) that the pad does not rest there: the
placement is refused."""
MAX_DROP = 0.1
"""Lowest a pad is lowered below its foot (where the convex parts lie inside the mesh), in cells;
surfaces lower than this under the pad are another sheet of the object, not its support."""
MERGE = 1e-8
"""trimesh's ``tol.merge``: squared distances this close are a tie between two triangles."""
MAX_WIDTH = 256
"""Most nearest triangles searched at once per point (beyond, a point is searched alone)."""
HEADINGS = 4
"""Headings (quarter turns from the object's x axis) a palm is put down at, per spot, when
patches are tried in turn (``SurfaceHands.rest_at``)."""
SPOTS = 5
"""Points of a patch tried in turn (``SurfaceHands.spots``): its middle and four spread over it."""
TIE = 1e-16
"""Squared distances (m^2) that differ less than this are equal: the nearest triangle of a point on
an edge does not depend on the float noise in the point."""


class SurfaceIndex:
    """Nearest points on a triangle mesh for many points at once (what
    ``trimesh.proximity.closest_point`` answers, with the same tie-break, several times faster):
    a k-d tree over the triangles' centres gives each point its nearest triangles, which hold
    its nearest point unless a triangle further off could (then twice as many are searched)."""

    WIDTHS = (8, 12, 16, 24, 32, 48, 64)
    """Nearest triangles first searched: the fewest that suffice for nearly every point near the
    surface (chosen per mesh; any choice gives the same answers, only sooner or later)."""

    def __init__(self, mesh: trimesh.Trimesh):
        self.triangles = np.ascontiguousarray(mesh.triangles, dtype=np.float64)
        self.face_normals = np.ascontiguousarray(mesh.face_normals, dtype=np.float64)
        self.faces = np.asarray(mesh.faces)
        self.vertex_normals = np.ascontiguousarray(mesh.vertex_normals, dtype=np.float64)
        self.centres = self.triangles.mean(axis=1)
        self.radius = np.linalg.norm(self.triangles - self.centres[:, None], axis=2).max(axis=1)
        self._rmax = float(self.radius.max())
        self._centres = cKDTree(self.centres)
        probe = self.centres[:: max(1, len(self.centres) // 500)]
        self._width = self.WIDTHS[-1]
        for width in self.WIDTHS:
            if width >= len(self.centres):
                break
            reach, tri = self._centres.query(probe, k=width)
            close, _ = closest_on_triangles(self.triangles[tri], probe[:, None])
            nearest = np.sqrt(((probe[:, None] - close) ** 2).sum(axis=2).min(axis=1))
            if (reach[:, -1] <= nearest + self._rmax).mean() < 0.01:
                self._width = width
                break

    def closest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Nearest surface points ``[k, 3]``, their distances ``[k]`` and triangles ``[k]``."""
        close, dist, tri, _ = self.nearest(points)
        return close, dist, tri

    def nearest(self, points: np.ndarray, width: int | None = None) -> tuple[np.ndarray, ...]:
        """``closest`` and the barycentric coordinates ``[k, 3]`` of each point in its triangle;
        ``width`` nearest triangles searched first (default: the mesh's)."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        k, n = len(points), len(self.centres)
        width = min(width or self._width, n)
        reach, near = self._centres.query(points, k=width)
        reach, near = reach.reshape(k, width), near.reshape(k, width)
        close, dist, tri, bary = self._among(points, near)
        # Exact unless a triangle further off could hold a nearer point: its centre lies within
        # the nearest distance found plus its radius. Then those points look twice as far.
        again = np.flatnonzero((reach[:, -1] <= dist + self._rmax) & (width < n))
        if again.size and 2 * width <= MAX_WIDTH:
            close[again], dist[again], tri[again], bary[again] = self.nearest(points[again], 2 * width)
        elif again.size:  # near a mesh of large triangles: each point against all that can reach it
            for i in again:
                found = self._centres.query_ball_point(points[i], dist[i] + self._rmax + 1e-12)
                near_i = np.asarray(found, dtype=np.int64)[None]
                close[i], dist[i], tri[i], bary[i] = (x[0] for x in self._among(points[i][None], near_i))
        return close, dist, tri, bary

    def _among(self, points: np.ndarray, near: np.ndarray) -> tuple[np.ndarray, ...]:
        """``nearest`` of ``points`` ``[k, 3]`` among the triangles ``near`` ``[k, w]`` of each."""
        c, (s, t) = closest_on_triangles(self.triangles[near], points[:, None])
        d2 = ((points[:, None] - c) ** 2).sum(axis=2)
        pick = self._pick(points, near, c, d2)
        rows = np.arange(len(points))
        s, t = s[rows, pick], t[rows, pick]
        return c[rows, pick], np.sqrt(d2[rows, pick]), near[rows, pick], np.stack([1.0 - s - t, s, t], axis=1)

    def _pick(self, points: np.ndarray, tri: np.ndarray, close: np.ndarray, d2: np.ndarray) -> np.ndarray:
        """Per point, the column of its nearest triangle among ``tri`` ``[k, w]``."""
        # Nearest first; within 10 nm (float noise: a point on an edge), the lowest triangle.
        key = np.floor(d2 / TIE)
        least = key.min(axis=1, keepdims=True)
        big = np.iinfo(np.int64).max
        pick = np.where(key == least, tri, big).argmin(axis=1)
        if tri.shape[1] < 2:
            return pick
        # trimesh's tie-break: of two triangles equally near a point off the surface, the one
        # whose normal points at it (the point's side of an edge or a corner).
        rows = np.arange(len(tri))
        rest = d2.copy()
        rest[rows, pick] = np.inf
        second = rest.argmin(axis=1)
        d2f, d2s = d2[rows, pick], rest[rows, second]
        tie = np.flatnonzero((d2s - d2f < MERGE) & (d2f > MERGE))
        if tie.size:
            f, s = pick[tie], second[tie]
            dot_f = (self.face_normals[tri[tie, f]] * (points[tie] - close[tie, f])).sum(axis=1) / np.sqrt(d2f[tie])
            dot_s = (self.face_normals[tri[tie, s]] * (points[tie] - close[tie, s])).sum(axis=1) / np.sqrt(d2s[tie])
            pick[tie] = np.where(dot_s > dot_f, s, f)
        return pick

    def normals_at(self, tri: np.ndarray, bary: np.ndarray) -> np.ndarray:
        """Unit normals ``[k, 3]`` interpolated from the vertex normals of triangles ``tri`` at
        barycentric coordinates ``bary``."""
        normals = (self.vertex_normals[self.faces[tri]] * bary[:, :, None]).sum(axis=1)
        return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def closest_on_triangles(triangles: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """The point of each triangle ``[..., 3, 3]`` nearest each of ``points`` ``[..., 3]`` (broadcast),
    and its coordinates ``(s, t)``: the point is ``a + s (b - a) + t (c - a)``. Ericson's
    ``ClosestPtPointTriangle`` (as ``trimesh.triangles.closest_point``), every region at once."""
    a, b, c = triangles[..., 0, :], triangles[..., 1, :], triangles[..., 2, :]
    ab, ac = b - a, c - a
    ap, bp, cp = points - a, points - b, points - c
    d1, d2 = (ab * ap).sum(axis=-1), (ac * ap).sum(axis=-1)
    d3, d4 = (ab * bp).sum(axis=-1), (ac * bp).sum(axis=-1)
    d5, d6 = (ab * cp).sum(axis=-1), (ac * cp).sum(axis=-1)
    vc, vb, va = d1 * d4 - d3 * d2, d5 * d2 - d1 * d6, d3 * d6 - d5 * d4
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = 1.0 / (va + vb + vc)
        s, t = vb * denom, vc * denom  # inside the face
        # the regions from the last checked to the first, so that the first that holds wins
        on = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)  # edge BC
        u = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        s, t = np.where(on, 1.0 - u, s), np.where(on, u, t)
        on = (vb <= 0) & (d2 >= 0) & (d6 <= 0)  # edge AC
        s, t = np.where(on, 0.0, s), np.where(on, d2 / (d2 - d6), t)
        on = (d6 >= 0) & (d5 <= d6)  # vertex C
        s, t = np.where(on, 0.0, s), np.where(on, 1.0, t)
        on = (vc <= 0) & (d1 >= 0) & (d3 <= 0)  # edge AB
        s, t = np.where(on, d1 / (d1 - d3), s), np.where(on, 0.0, t)
        on = (d3 >= 0) & (d4 <= d3)  # vertex B
        s, t = np.where(on, 1.0, s), np.where(on, 0.0, t)
        on = (d1 <= 0) & (d2 <= 0)  # vertex A
        s, t = np.where(on, 0.0, s), np.where(on, 0.0, t)
    return a + ab * s[..., None] + ac * t[..., None], (s, t)


class PadRest:
    """The height at which a flat square pad, lowered along its normal over a foot, first touches
    a set of convex parts: the largest height of the parts within the pad's footprint, computed
    exactly. A part whose highest corner along the normal lies over the footprint (and within
    reach) rests the pad on that corner; any other near the foot is clipped to the footprint's
    prism, triangle by triangle (the corners of each clipped triangle)."""

    def __init__(self, parts: Sequence[tuple[np.ndarray, np.ndarray]], half: float, up: float, down: float):
        tris, owner, corners = [], [], []
        for j, (v, f) in enumerate(parts):
            hull = trimesh.Trimesh(v, f, process=False).convex_hull  # what MuJoCo collides
            corners.append(np.asarray(hull.vertices, dtype=np.float64))
            # Large faces cut into pieces no longer than the pad's half (the same surface), so
            # that a query near the pad need not look far for a triangle that could reach it.
            v, f = trimesh.remesh.subdivide_to_size(hull.vertices, hull.faces, max_edge=half, max_iter=30)
            tris.append(np.asarray(v)[np.asarray(f)])
            owner.append(np.full(len(f), j))
        self.triangles = np.ascontiguousarray(np.concatenate(tris), dtype=np.float64)
        self.owner = np.concatenate(owner)
        """The part each triangle belongs to."""
        self.half, self.up, self.down = float(half), float(up), float(down)
        self.centres = self.triangles.mean(axis=1)
        self.radius = np.linalg.norm(self.triangles - self.centres[:, None], axis=2).max(axis=1)
        self._reach = float(np.sqrt(2 * self.half**2 + max(self.up, self.down) ** 2))
        self._tree = cKDTree(self.centres)
        self._rmax = float(self.radius.max())
        width = max(len(c) for c in corners)  # corners padded with a part's first (the top is unchanged)
        self._corners = np.stack([np.concatenate([c, np.repeat(c[:1], width - len(c), axis=0)]) for c in corners])
        self._middle = np.stack([c.mean(axis=0) for c in corners])
        self._size = np.array([np.linalg.norm(c - m, axis=1).max() for c, m in zip(corners, self._middle, strict=True)])

    def heights(self, feet: np.ndarray, frames: np.ndarray) -> np.ndarray:
        """``[k]`` heights (metres, along each frame's third column) at which pads over ``feet``
        ``[k, 3]`` in ``frames`` ``[k, 3, 3]`` rest; at most ``up``; 0 where nothing lies under a pad
        within ``down``."""
        feet = np.asarray(feet, dtype=np.float64).reshape(-1, 3)
        k = len(feet)
        out = np.full(k, -np.inf)
        if k == 0:
            return np.zeros(0)
        # Parts near each foot, and the highest corner of each along the foot's normal.
        gap = np.linalg.norm(self._middle[None] - feet[:, None], axis=2)
        query, part = np.nonzero(gap <= self._size[None] + self._reach)
        rel = self._corners[part] - feet[query][:, None]
        height = np.einsum("mvj,mj->mv", rel, frames[query, :, 2])
        top = height.argmax(axis=1)
        rows = np.arange(len(part))
        peak, corner = height[rows, top], rel[rows, top]
        across = np.abs(np.einsum("mj,mjk->mk", corner, frames[query, :, :2]))
        # Over the footprint and within reach, the top corner is the part's highest point there.
        easy = (across <= self.half).all(axis=1) & (peak <= self.up)
        np.maximum.at(out, query[easy], np.where(peak[easy] >= -self.down, peak[easy], -np.inf))
        hard = np.zeros((k, len(self._middle)), bool)
        hard[query[~easy], part[~easy]] = True
        asked = np.flatnonzero(hard.any(axis=1))
        if asked.size:
            self._clipped(feet, frames, asked, hard, out)
        return np.where(np.isfinite(out), out, 0.0)

    def _clipped(self, feet, frames, asked, hard, out) -> None:
        """Heights of the parts ``hard[foot, part]`` under the feet ``asked``, triangle by triangle,
        folded into ``out``."""
        lists = self._tree.query_ball_point(feet[asked], self._reach + self._rmax)
        query = np.repeat(asked, [len(c) for c in lists])
        tri = np.concatenate([np.asarray(c, dtype=np.int64) for c in lists])
        keep = hard[query, self.owner[tri]]
        tri, query = tri[keep], query[keep]
        # Only triangles that may reach into the footprint's prism between -down and up matter.
        frame = frames[query]
        centre = np.einsum("nj,njk->nk", self.centres[tri] - feet[query], frame)
        r = self.radius[tri]
        near = (np.abs(centre[:, 0]) <= self.half + r) & (np.abs(centre[:, 1]) <= self.half + r)
        near &= (centre[:, 2] - r <= self.up) & (centre[:, 2] + r >= -self.down)
        tri, query, frame = tri[near], query[near], frame[near]
        if tri.size:
            local = (self.triangles[tri] - feet[query][:, None]) @ frame
            hi, lo = _clipped_range(local, self.half)
            # a piece wholly above ``up`` is an overhang; one reaching through it stops the pad at ``up``
            height = np.where(lo > self.up, -np.inf, np.minimum(hi, self.up))
            height[hi < -self.down] = -np.inf  # another sheet, far under the pad
            np.maximum.at(out, query, height)


def _clipped_range(local: np.ndarray, a: float) -> tuple[np.ndarray, np.ndarray]:
    """Largest and smallest height ``w`` of each triangle ``[n, 3, (u, v, w)]`` within the square
    ``|u|, |v| <= a`` (-inf and +inf where it does not reach into the square). ``w`` is linear on
    a triangle, so its extremes lie at the corners of the clipped polygon: the triangle's vertices
    in the square, its edges' crossings of the square's sides, the square's corners in it."""
    u, v, w = local[..., 0], local[..., 1], local[..., 2]
    inside = (np.abs(u) <= a) & (np.abs(v) <= a)
    hi, lo = w.max(axis=1), w.min(axis=1)
    cut = np.flatnonzero(~inside.all(axis=1))  # a triangle wholly in the square is its own piece
    if cut.size:
        hi[cut], lo[cut] = _cut_range(local[cut], inside[cut], a)
    return hi, lo


def _cut_range(local: np.ndarray, inside: np.ndarray, a: float) -> tuple[np.ndarray, np.ndarray]:
    """``_clipped_range`` of triangles that cross the square's sides (or lie outside it)."""
    n = len(local)
    u, v, w = local[..., 0], local[..., 1], local[..., 2]
    cands, oks = [w], [inside]
    nxt = np.roll(local, -1, axis=1)
    du, dv, dw = nxt[..., 0] - u, nxt[..., 1] - v, nxt[..., 2] - w
    with np.errstate(divide="ignore", invalid="ignore"):
        for along, across, d_along, d_across in ((u, v, du, dv), (v, u, dv, du)):
            for side in (-a, a):
                t = (side - along) / d_along
                cross = across + t * d_across
                cands.append(w + t * dw)
                oks.append((t >= 0) & (t <= 1) & (np.abs(cross) <= a))
        e1, e2 = local[:, 1] - local[:, 0], local[:, 2] - local[:, 0]
        det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        flat = np.abs(det) > 1e-18
        for cu in (-a, a):
            for cv in (-a, a):
                ru, rv = cu - local[:, 0, 0], cv - local[:, 0, 1]
                l1 = (ru * e2[:, 1] - rv * e2[:, 0]) / det
                l2 = (e1[:, 0] * rv - e1[:, 1] * ru) / det
                cands.append((local[:, 0, 2] + l1 * e1[:, 2] + l2 * e2[:, 2])[:, None])
                oks.append((flat & (l1 >= 0) & (l2 >= 0) & (l1 + l2 <= 1))[:, None])
    cand = np.concatenate([c.reshape(n, -1) for c in cands], axis=1)
    ok = np.concatenate([o.reshape(n, -1) for o in oks], axis=1)
    hi = np.where(ok, cand, -np.inf).max(axis=1)
    lo = np.where(ok, cand, np.inf).min(axis=1)
    return hi, lo


class SurfaceHands(TouchHands):
    """``TouchHands`` on a curved object: the object's mesh labels the square under the hand for
    observers (``_square_at``) and, when the experimenter puts a hand down (``pose_at``), says
    where the pad rests; it is never read while acting."""

    def __init__(
        self,
        obj: PatchedMesh,
        landmarks: Sequence[Sequence[int]],
        config: PhysicsConfig | None = None,
        placement: Placement | None = None,
        threads: int | None = None,
    ):
        super().__init__(obj, landmarks, config, placement, threads)
        smooth = obj.smooth.copy()
        smooth.apply_scale(self.cell)
        self._index = SurfaceIndex(smooth)
        """The mesh in metres, normals smoothed across smooth edges only: for placing hands and
        labelling what they touch, never for steering them."""
        self._face_patch = obj.face_patch
        parts = obj.collision_parts().parts
        self._rest = PadRest(
            [(v * self.cell, f) for v, f in parts],
            half=float(self.pad_half_sizes[0, 0]),
            up=MAX_LIFT * self.cell,
            down=MAX_DROP * self.cell,
        )
        """Where a pad put down rests on what MuJoCo collides (the parts, or the convex mesh)."""

    # -- the experimenter and observers: the mesh ------------------------------------------------

    def foot(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Nearest surface points ``[k, 3]`` to ``points`` (metres), their smoothed normals,
        their distances and their faces."""
        closest, dist, tri, bary = self._index.nearest(points)
        return closest, self._index.normals_at(tri, bary), dist, tri

    def pose_at(self, point: np.ndarray, angle: float) -> Pose:
        """A straight hand put down on the surface at ``point`` (metres), its heading ``angle``
        radians anticlockwise (seen from outside) from the object's x axis as seen on the surface;
        the palm at the height where it rests (``Pose.lift``)."""
        foot, normal, _, _ = self.foot(np.asarray(point, dtype=np.float64)[None])
        n = normal[0]
        ref = np.eye(3)[0] if abs(n[0]) < 0.9 else np.eye(3)[1]
        h = ref - n * (ref @ n)
        h /= np.linalg.norm(h)
        h = np.cos(angle) * h + np.sin(angle) * np.cross(n, h)
        rot = np.column_stack([h, np.cross(n, h), n])
        lift = float(self._rest.heights(foot, rot[None])[0])
        return Pose(pos=foot[0] + n * (self.pad_half + lift), rot=rot, hinge=0.0, lift=lift)

    def rests(self, pose: Pose) -> bool:
        """Whether a pad at ``pose`` (from ``pose_at``) rests on the surface: not lifted to the
        limit (``MAX_LIFT``: a crevice or a fold round its foot)."""
        return pose.lift < MAX_LIFT * self.cell * (1 - 1e-9)

    def put_down(self, b: int, point: np.ndarray, angle: float):
        """Hand ``b`` put down at ``point`` (cells, on the surface), heading ``angle``: its outcome
        where the palm rests there (it touches, settled within the servos' tracking limits, else
        every action would read as blocked from its first step, and it is not wedged in a crevice:
        ``rests``), else None. The one test of a resting palm, for a world's reset and ``mesh-info``."""
        pose = self.pose_at(np.asarray(point) * self.cell, angle)
        (placed,) = self.place_poses([pose], [b])
        return placed if placed.contacts[0] and self.rests(pose) and self.resting(b) else None

    def rest_at(self, b: int, patch: int, spots: int = SPOTS) -> tuple[np.ndarray, float] | None:
        """Where hand ``b`` rests on ``patch`` (``put_down``; the hand is left there): the first of
        its first ``spots`` points (``spots``: its middle first) and of ``HEADINGS`` quarter turns
        at which it does, or None."""
        for point in self.spots(patch)[:spots]:
            for k in range(HEADINGS):
                angle = 2 * np.pi * k / HEADINGS
                if self.put_down(b, point, angle) is not None:
                    return point, angle
        return None

    def first_rest(self, b: int, patches: Sequence[int]) -> tuple[np.ndarray, float] | None:
        """The first place on ``patches`` where hand ``b`` rests (``rest_at``), and its heading."""
        for patch in patches:
            found = self.rest_at(b, int(patch))
            if found is not None:
                return found
        return None

    def spots(self, patch: int) -> np.ndarray:
        """``[k, 3]`` points of ``patch`` (cells) to put a hand down at: its middle, then up to
        ``SPOTS - 1`` of its faces' centres, each the farthest from those before (a small object's
        few patches are more than their middles)."""
        obj = self.obj
        centres = obj.mesh.triangles_center[obj.face_patch == patch]
        chosen = [obj.centres[patch]]
        if len(centres):
            far = np.linalg.norm(centres - chosen[0], axis=1)
            while len(chosen) < min(SPOTS, len(centres) + 1):
                chosen.append(centres[int(far.argmax())])
                far = np.minimum(far, np.linalg.norm(centres - chosen[-1], axis=1))
        return np.array(chosen)

    def _square_at(self, point: np.ndarray) -> int | None:
        _, dist, tri = self._index.closest(np.asarray(point, dtype=np.float64)[None])
        return int(self._face_patch[tri[0]]) if dist[0] < CONTACT_TOLERANCE else None
