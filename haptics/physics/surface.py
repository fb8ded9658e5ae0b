"""The physical hand on curved objects (``haptics.objects.patches.PatchedMesh``).

The hand, its sensors and its ten actions are those of the boxes (``haptics.physics.hands``);
what changes is how a slide or a turn is run. The hand does not know the object: the controller
(``SurfaceHands``) uses only the hand's senses (the palm's tactile skin, its joints, its servo
errors) and its own commands. A slide or a turn runs in a copy of the scene whose palm servo is
compliant (``scene.Compliance``), and a slide is corrected along the way from what the palm
feels: the pad follows the surface it presses on. Bendings and pivots are the boxes' stiff
quarter turns.

The mesh is used only to build the scene, to label the square under the hand for observers
(``SurfaceIndex``: nearest points on the mesh) and, when the experimenter puts a hand down
(``SurfaceHands.pose_at``), to stand the flat pad where it first touches what MuJoCo collides
(``PadRest``: the object's convex parts under the pad's square).

As on boxes, whether an action was possible, what was felt and where the hand is are read from
the sensors and contacts after the motion.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import trimesh
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from haptics.objects.patches import SHARP_ANGLE, PatchedMesh
from haptics.physics.hands import CONTACT_TOLERANCE, PhysicalHands, PhysicsConfig
from haptics.physics.motion import Pose, quat_matrices
from haptics.physics.placement import Placement
from haptics.physics.scene import compliant
from haptics.rules import actions as act

WALK_CUTS = 5
"""A one-cell translation is cut into this many equal stretches; after each (and at the early
check) the controller reads its skin and re-plans the rest."""
BLEND_STEPS = 10
"""Physics steps over which a re-planned correction of the pad's height and tilt is blended in."""
ROLL_RADIUS = 2.0
"""Radius of curvature, in cells, the centre-of-pressure servo assumes: the pad rolls by the
pressure's offset from its centre over this (it converges on any surface flatter than half it)."""
FLAT_SPREAD = 0.1
"""Spread of the pressure, in cells, beyond which the pad lies on a face (it presses at several
points far apart) and the centre-of-pressure servo leaves it as it is."""
MAX_ROLL = 0.35
"""Most the pad rolls at one correction, in radians (20 degrees)."""
SKIN_STEPS = 8
"""Physics steps over which the skin's readings are averaged at a correction (a flat pad on a
faceted surface chatters: its touch comes and goes from step to step)."""
TRANSLATIONS = {act.FORWARD: (0, 1.0), act.BACK: (0, -1.0), act.LEFT: (1, 1.0), act.RIGHT: (1, -1.0)}
"""Each translation's axis in the hand's frame (0 heading, 1 left) and sign."""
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


class SurfaceHands(PhysicalHands):
    """A batch of physical hands on a curved object; hand ``b`` with landmark patches ``landmarks[b]``.

    The controller steers by touch alone (hybrid force/motion control). A slide or a turn with
    the palm touching runs with the compliant palm servo (``scene.Compliance``: a near-constant
    press along the pad's normal; the tilt soft in turns and in the hold). A slide starts as the
    boxes' straight slide in the palm's plane; after each of ``WALK_CUTS`` stretches of it (and
    at the early check) the controller reads the palm's tactile skin (the contact sensor
    ``palm_contact``: its strongest contacts' normal forces, points and normals) and its joints,
    moves its servos' reference onto the palm's pose, rolls the pad towards where the pressure is
    concentrated (a centre-of-pressure servo) and commands the rest of the slide along the turned
    heading. Where it feels nothing, or a normal turned further than a sharp edge
    (``SHARP_ANGLE``), it goes on straight in the plane it was in, out over the edge, as on a
    box. The object's mesh is never read while acting: it labels the square under the hand for
    observers (``_square_at``) and, when the experimenter puts a hand down (``pose_at``), where
    the pad rests."""

    def __init__(
        self,
        obj: PatchedMesh,
        landmarks: Sequence[Sequence[int]],
        config: PhysicsConfig | None = None,
        placement: Placement | None = None,
        threads: int | None = None,
    ):
        super().__init__(obj, landmarks, config, placement, threads)
        self._controller()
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

    def _controller(self) -> None:
        """The controller's scenes and timing: what it needs besides the hands (and nothing of the mesh)."""
        soft = self.config.scene.compliance
        sliding = {id(m): compliant(m, soft, tilt=False) for m in self.models}
        lying = {id(m): compliant(m, soft) for m in self.models}
        self._sliding = [sliding[id(m)] for m in self.models]
        """Each hand's scene with the palm servo soft along the normal: its slides run in it."""
        self._lying = [lying[id(m)] for m in self.models]
        """... and soft in tilt too: the hold after a slide runs in it."""
        self._deeper = soft.press - self.config.motion.press  # how much deeper a translation's servo presses
        progress = self._traj[act.FORWARD].pos[:, 0] / self.cell  # min-jerk progress per step, 0 -> 1
        self._progress = progress
        n_move = int(np.searchsorted(progress, 1.0)) + 1  # steps of the move; a hold follows
        self._walk_cuts = sorted(
            {int(np.searchsorted(progress, j / WALK_CUTS)) for j in range(1, WALK_CUTS)} | {n_move}
        )
        self._walking = np.zeros(0, bool)
        self._dt = self.config.scene.timestep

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

    def _square_at(self, point: np.ndarray) -> int | None:
        _, dist, tri = self._index.closest(np.asarray(point, dtype=np.float64)[None])
        return int(self._face_patch[tri[0]]) if dist[0] < CONTACT_TOLERANCE else None

    # -- the controller: the hand's own commands and senses ----------------------------------------

    def _cuts(self) -> list[int]:
        return [self._n_early, *self._walk_cuts]

    def _plan(self, rows: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[Pose]]:
        ctrl, targets, _ = super()._plan(rows, actions)
        ends = []
        for b, a in zip(rows, actions, strict=True):  # the boxes' poses round to quarter turns; these do not
            pose, t = self.poses[b], self._traj[a]
            rot = _orthonormal(pose.rot @ t.end_rot)
            ends.append(Pose(pose.pos + pose.rot @ t.end_pos, rot, pose.hinge + t.end_hinge))
        # With the palm touching, a translation follows the surface and a turn presses on it with
        # the compliant servo; a palm in the air, a bend and a pivot move with the stiff one.
        self._rows = np.asarray(rows)
        touching = self.contacts[rows, 0].astype(bool)
        self._walking = np.isin(actions, list(TRANSLATIONS)) & touching
        self._turning = np.isin(actions, [act.ROTATE_CW, act.ROTATE_CCW]) & touching
        self._pressing = self._walking | self._turning
        if self._pressing.any():
            ctrl[self._pressing, :, 2] -= self._deeper  # the soft normal servo's preload
            targets[self._pressing, :, 2] -= self._deeper
        return ctrl, targets, ends

    def _models(self, rows: np.ndarray, acts: np.ndarray, step: int) -> list:
        # A slide holds the pad's tilt and lets it go for the hold, to lie down; a turn lets it go.
        at = np.searchsorted(self._rows, rows)
        hold = step >= self._walk_cuts[-1]
        return [
            (self._lying if turning or hold else self._sliding)[b] if walking or turning else self.models[b]
            for b, walking, turning in zip(rows, self._walking[at], self._turning[at], strict=True)
        ]

    def sensed_surface(self, sensed: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What the palm's skin reads over sensor rows ``sensed`` ``[k, t, nsensordata]``: the mean
        normal force ``[k]`` (N), the force-weighted contact point ``[k, 3]``, the unit normal of
        the surface pressing on it ``[k, 3]`` (world frame; zeros where nothing touches) and how
        far the pressure spreads about that point ``[k]`` (m, the force-weighted deviation)."""
        slots = self.skin(sensed)
        force = np.clip(slots[:, :, 1], 0.0, None)  # the normal component, in the contact frame
        total = force.sum(axis=1)
        safe = np.where(total > 0, total, 1.0)
        point = (force[:, :, None] * slots[:, :, 4:7]).sum(axis=1) / safe[:, None]
        spread = np.sqrt((force * ((slots[:, :, 4:7] - point[:, None]) ** 2).sum(axis=2)).sum(axis=1) / safe)
        normal = -(force[:, :, None] * slots[:, :, 7:10]).sum(axis=1)  # the skin's normals point into the object
        length = np.linalg.norm(normal, axis=1)
        normal = normal / np.where(length > 0, length, 1.0)[:, None]
        return total / sensed.shape[1], point, normal, spread

    def _palm(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The palm's positions ``[k, 3]`` and rotation matrices ``[k, 3, 3]`` in the world, as its
        joints read them in physics ``states`` ``[k, nstate]`` (proprioception; a state vector is
        time, then the joints' positions)."""
        q = states[:, 1 + self._root : 1 + self._root + 7]
        return q[:, :3].copy(), quat_matrices(q[:, 3:])

    def _steer(
        self, live: np.ndarray, rows: np.ndarray, acts: np.ndarray, step: int, sensed: np.ndarray, state: np.ndarray
    ) -> None:
        mc = self.config.motion
        walking = self._walking[live]
        if not walking.any() or step >= self.n_steps:
            return
        force, point, normal, spread = self.sensed_surface(sensed[walking, -SKIN_STEPS:])
        ctrl, targets = self._ctrl_now, self._targets_now
        later = np.arange(step, self.n_steps)
        along = (self._progress[later] - self._progress[step - 1]) * self.cell
        blend = np.minimum(1.0, (later - step + 1) / BLEND_STEPS)[:, None]
        site, palm = self._palm(state[walking])
        n = palm[:, :, 2]
        # Nothing felt, or a sharp edge under the pad: straight on, in the plane it was in.
        felt = (force > mc.touch_threshold) & (np.einsum("kj,kj->k", normal, n) >= np.cos(SHARP_ANGLE))
        if not felt.any():
            return
        idx = live[walking][felt]
        site, palm, n, c, spread = site[felt], palm[felt], n[felt], point[felt], spread[felt]
        # Centre-of-pressure servo: where the pressure is concentrated (a point or a ridge of a
        # curved surface, not a face the pad lies on) the surface falls away from the side it is
        # not on: roll the pad about the contact, away from it, by the offset over ROLL_RADIUS.
        offset = c - site
        offset -= n * np.einsum("kj,kj->k", offset, n)[:, None]
        offset[spread >= FLAT_SPREAD * self.cell] = 0.0
        axis = np.cross(offset, n)
        size = np.linalg.norm(axis, axis=1)
        angle = np.minimum(np.linalg.norm(offset, axis=1) / (ROLL_RADIUS * self.cell), MAX_ROLL)
        roll = _rotvec_matrix(axis * np.where(size > 1e-12, angle / np.where(size > 1e-12, size, 1.0), 0.0)[:, None])
        goal = roll @ palm
        centre = c + np.einsum("kij,kj->ki", roll, site - c)
        # Where the servos aimed at the step before, in the world.
        anchor = quat_matrices(ctrl[idx, step - 1, 10:14])
        was = ctrl[idx, step - 1, 7:10] + np.einsum("kij,kj->ki", anchor, targets[idx, step - 1, 0:3])
        was_rot = anchor @ _rotvec_matrix(targets[idx, step - 1, 3:6])
        # How far the palm trails its command along the surface: kept, so that a stuck palm still
        # reads as blocked.
        lag = was - site
        lag -= n * np.einsum("kj,kj->k", lag, n)[:, None]
        # The servos' reference moves onto the felt surface: their soft axes are its normal and tilt.
        ref = centre + lag
        slide = np.zeros((len(idx), len(later), 3))
        for j, a in enumerate(acts[idx]):
            axis_j, sign = TRANSLATIONS[int(a)]
            slide[j, :, axis_j] = along * sign
        slide[:, :, 2] = -(mc.press + self._deeper)
        was_here = np.einsum("kji,kj->ki", goal, was - ref)[:, None]
        rel_pos = was_here + blend[None] * (slide[:, :1] - was_here) + (slide - slide[:, :1])
        turn = _matrix_rotvec(np.swapaxes(goal, 1, 2) @ was_rot)[:, None]
        rel_rot = (1.0 - blend[None]) * turn
        vel = np.diff(np.concatenate([was_here, rel_pos], axis=1), axis=1) / self._dt
        angvel = np.diff(np.concatenate([turn, rel_rot], axis=1), axis=1) / self._dt
        ctrl[idx, step:, 0:3] = rel_pos + self._ff[0:3] * vel
        ctrl[idx, step:, 3:6] = rel_rot + self._ff[3:6] * angvel
        ctrl[idx, step:, 7:10] = ref[:, None]
        ctrl[idx, step:, 10:14] = _matrix_quat(goal)[:, None]
        targets[idx, step:, 0:3] = rel_pos
        targets[idx, step:, 3:6] = rel_rot

    def _pose_after(self, b: int, planned: Pose, i: int | None) -> Pose:
        """After a placement, a slide or a turn (the compliant servo's motions), where the palm is,
        as its joints read it: the pad rests on the surface there, so the next action, which presses
        ``press`` below its start, starts from there. After a bend or a pivot, the plan, as on a box."""
        if i is not None and not self._pressing[i]:
            return planned
        site, palm = self._palm(self.state[b][None])
        return Pose(self.placement.to_object(site[0]), self.placement.rot.T @ palm[0], planned.hinge)

    def _errors(self, sensors: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per step, the palm's tracking error ``[..., 3]`` in position and ``[...]`` in turn,
        leaving out what is compliant: the press along the commanded normal and the tilt."""
        pose = sensors[..., self._pose_index]
        shape = targets.shape[:-1]
        normals = _rotvec_matrix(targets[..., 3:6].reshape(-1, 3))[:, :, 2].reshape(*shape, 3)
        e_pos = pose[..., 0:3] - targets[..., 0:3]
        e_pos -= normals * (e_pos * normals).sum(axis=-1, keepdims=True)
        e_turn = ((pose[..., 3:6] - targets[..., 3:6]) * normals).sum(axis=-1)
        return e_pos, e_turn

    def _settling(self, b: int) -> tuple:
        # Put down, the pad lies down on the surface under the compliant servo's preload.
        return self._lying[b], self.config.scene.compliance.press

    def _settled_error(self, d, pose: Pose, press: float) -> np.ndarray:
        held = np.zeros((1, 7))
        held[0, 2] = -press
        e_pos, _ = self._errors(d.sensordata[None], held)
        # The pad may lie down a little where it was put (the tilt is soft), not tip into a groove.
        tilt = np.linalg.norm(d.sensordata[self._pose_index][3:6])
        hinge = abs(float(d.sensordata[self._hinge_index]) - pose.hinge)
        return np.array([np.linalg.norm(e_pos[0]) / self.cell, tilt, hinge])

    def _pose_errors(self, idx: np.ndarray, sensors: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        e_pos, e_rot = super()._pose_errors(idx, sensors, targets)
        pressing = self._pressing[idx]
        if pressing.any():  # the compliant servo: only the error in the plane and the turn count
            e_pos[pressing], turn = self._errors(sensors[pressing], targets[pressing])
            e_rot[pressing] = np.abs(turn)
        return e_pos, e_rot


def _rotvec_matrix(v: np.ndarray) -> np.ndarray:
    """Rotation matrices ``[k, 3, 3]`` of rotation vectors ``[k, 3]`` (Rodrigues' formula)."""
    angle = np.linalg.norm(v, axis=1)
    safe = np.where(angle > 1e-12, angle, 1.0)
    k = v / safe[:, None]
    cross = np.zeros((len(v), 3, 3))
    cross[:, 0, 1], cross[:, 0, 2], cross[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    cross[:, 1, 0], cross[:, 2, 0], cross[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    sin, cos = np.sin(angle)[:, None, None], (1 - np.cos(angle))[:, None, None]
    out = np.eye(3) + sin * cross + cos * (cross @ cross)
    out[angle <= 1e-12] = np.eye(3)
    return out


def _matrix_rotvec(m: np.ndarray) -> np.ndarray:
    """Rotation vectors ``[k, 3]`` of rotation matrices ``[k, 3, 3]`` (through scipy near a half turn)."""
    skew = np.stack([m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]], axis=1) / 2
    angle = np.arccos(np.clip((np.trace(m, axis1=1, axis2=2) - 1) / 2, -1.0, 1.0))
    sin = np.sin(angle)
    out = skew * np.where(sin > 1e-9, angle / np.where(sin > 1e-9, sin, 1.0), 1.0)[:, None]
    wide = angle > 3.0
    if wide.any():
        out[wide] = Rotation.from_matrix(m[wide]).as_rotvec()
    return out


def _matrix_quat(m: np.ndarray) -> np.ndarray:
    """Unit quaternions ``[k, 4]`` (w, x, y, z) of rotation matrices ``[k, 3, 3]``."""
    out = np.zeros((len(m), 4))
    for j, r in enumerate(m):
        mujoco.mju_mat2Quat(out[j], np.ascontiguousarray(r).ravel())
    return out


def _orthonormal(rot: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(rot)
    return u @ vt
