"""The physical hand on curved objects (``haptics.objects.patches.PatchedMesh``).

The hand, its servos, its sensors and its ten actions are those of the boxes
(``haptics.physics.hands``); what changes is how a translation is commanded. On a box every move is
a rigid quarter-cell-grid motion; on a curved surface the controller walks the palm's foot
one cell over the surface (in ten steps, each projected onto the mesh, the hand's frame
carried along by the turning normal), the way a compliant hand follows what it presses on.
A walk that meets a sharp edge (the normal turning more than 30 degrees in a tenth of a cell)
goes on straight, in the plane it was in, out over the edge: as on a box, the finger or the
palm then hangs in the air. Rotations, bendings and pivots are the boxes' quarter turns.

As on boxes, the controller only commands; whether an action was possible, what was felt
and where the hand is are read from the sensors and contacts after the motion.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation, Slerp

from haptics.objects.patches import SHARP_ANGLE, PatchedMesh
from haptics.physics.hands import CONTACT_TOLERANCE, PhysicalHands, PhysicsConfig
from haptics.physics.motion import Pose
from haptics.physics.placement import Placement
from haptics.rules import actions as act

WALK_STEPS = 10
"""Projected steps of a one-cell walk over the surface."""
TRANSLATIONS = {act.FORWARD: (0, 1.0), act.BACK: (0, -1.0), act.LEFT: (1, 1.0), act.RIGHT: (1, -1.0)}
"""Each translation's axis in the hand's frame (0 heading, 1 left) and sign."""


class SurfaceHands(PhysicalHands):
    """A batch of physical hands on a curved object; hand ``b`` with landmark patches ``landmarks[b]``."""

    def __init__(
        self,
        obj: PatchedMesh,
        landmarks: Sequence[Sequence[int]],
        config: PhysicsConfig | None = None,
        placement: Placement | None = None,
    ):
        super().__init__(obj, landmarks, config, placement)
        smooth = obj.smooth.copy()
        smooth.apply_scale(self.cell)
        self._surface = smooth
        """The mesh in metres, normals smoothed across smooth edges only (for walking)."""
        self._face_patch = obj.face_patch
        t = self._traj[act.FORWARD]
        self._progress = np.concatenate([[0.0], t.pos[:, 0] / self.cell])  # min-jerk progress, 0 -> 1
        self._dt = self.config.scene.timestep

    # -- the surface -------------------------------------------------------------------------

    def foot(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Nearest surface points ``[k, 3]`` to ``points`` (metres), their smoothed normals,
        their distances and their faces."""
        closest, dist, tri = trimesh.proximity.closest_point(self._surface, points)
        bary = trimesh.triangles.points_to_barycentric(self._surface.triangles[tri], closest)
        normals = (self._surface.vertex_normals[self._surface.faces[tri]] * bary[:, :, None]).sum(axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        return closest, normals, dist, tri

    def pose_at(self, point: np.ndarray, angle: float) -> Pose:
        """A straight hand resting on the surface at ``point`` (metres), its heading ``angle``
        radians anticlockwise (seen from outside) from the object's x axis as seen on the surface."""
        foot, normal, _, _ = self.foot(np.asarray(point, dtype=np.float64)[None])
        n = normal[0]
        ref = np.eye(3)[0] if abs(n[0]) < 0.9 else np.eye(3)[1]
        h = ref - n * (ref @ n)
        h /= np.linalg.norm(h)
        h = np.cos(angle) * h + np.sin(angle) * np.cross(n, h)
        rot = np.column_stack([h, np.cross(n, h), n])
        return Pose(pos=foot[0] + n * self.pad_half, rot=rot, hinge=0.0)

    def _square_at(self, point: np.ndarray) -> int | None:
        _, dist, tri = trimesh.proximity.closest_point(self._surface, np.asarray(point, dtype=np.float64)[None])
        return int(self._face_patch[tri[0]]) if dist[0] < CONTACT_TOLERANCE else None

    # -- planning ----------------------------------------------------------------------------

    def _walk(self, poses: list[Pose], moves: list[tuple[int, float]]) -> list[list[tuple[np.ndarray, np.ndarray]]]:
        """Each hand's waypoints ``(foot, frame)`` of a one-cell walk, all hands a step at a time."""
        step = self.cell / WALK_STEPS
        feet = np.stack([p.pos - p.rot[:, 2] * self.pad_half for p in poses])
        frames = np.stack([p.rot for p in poses])
        free = np.zeros(len(poses), bool)  # gone straight over an edge
        out = [[(feet[i].copy(), frames[i].copy())] for i in range(len(poses))]
        for _ in range(WALK_STEPS):
            d = np.stack([frames[i][:, axis] * sign for i, (axis, sign) in enumerate(moves)])
            ahead = feet + d * step
            foot, normal, dist, _ = self.foot(ahead)
            turn = np.arccos(np.clip((normal * frames[:, :, 2]).sum(axis=1), -1, 1))
            free |= (turn > SHARP_ANGLE) | (dist > 0.3 * step)
            for i in range(len(poses)):
                if free[i]:
                    feet[i] = ahead[i]
                else:
                    feet[i] = foot[i]
                    frames[i] = _carry(frames[i], normal[i])
                out[i].append((feet[i].copy(), frames[i].copy()))
        return out

    def _plan(self, rows: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[Pose]]:
        ctrl, targets, _ = super()._plan(rows, actions)
        ends = []
        for b, a in zip(rows, actions, strict=True):  # the boxes' poses round to quarter turns; these do not
            pose, t = self.poses[b], self._traj[a]
            rot = _orthonormal(pose.rot @ t.end_rot)
            ends.append(Pose(pose.pos + pose.rot @ t.end_pos, rot, pose.hinge + t.end_hinge))
        walking = [i for i, (b, a) in enumerate(zip(rows, actions, strict=True)) if a in TRANSLATIONS]
        walking = [i for i in walking if self.contacts[rows[i], 0]]  # a palm in the air moves rigidly
        if not walking:
            return ctrl, targets, ends
        targets = targets.copy()
        paths = self._walk([self.poses[rows[i]] for i in walking], [TRANSLATIONS[int(actions[i])] for i in walking])
        mc = self.config.motion
        for i, path in zip(walking, paths, strict=True):
            pose = self.poses[rows[i]]
            feet = np.stack([f for f, _ in path])
            frames = np.stack([r for _, r in path])
            u = self._progress * WALK_STEPS  # progress in waypoints, per physics step (and the start)
            k = np.minimum(np.floor(u).astype(int), WALK_STEPS - 1)
            frac = (u - k)[:, None]
            foot = feet[k] * (1 - frac) + feet[k + 1] * frac
            rots = Slerp(np.arange(WALK_STEPS + 1), Rotation.from_matrix(frames))(np.minimum(u, WALK_STEPS))
            mats = rots.as_matrix()
            normal = mats[:, :, 2]
            site = foot + normal * (self.pad_half - mc.press)
            rel_pos = (site - pose.pos) @ pose.rot  # in the anchor frame
            rel_rot = (Rotation.from_matrix(pose.rot).inv() * rots).as_rotvec()
            vel = np.gradient(rel_pos, self._dt, axis=0)
            angvel = np.gradient(rel_rot, self._dt, axis=0)
            ctrl[i, :, 0:3] = rel_pos[1:] + self._ff[0:3] * vel[1:]
            ctrl[i, :, 3:6] = rel_rot[1:] + self._ff[3:6] * angvel[1:]
            targets[i, :, 0:3] = rel_pos[1:]
            targets[i, :, 3:6] = rel_rot[1:]
            end = mats[-1]
            ends[i] = Pose(pos=feet[-1] + end[:, 2] * self.pad_half, rot=end, hinge=pose.hinge)
        return ctrl, targets, ends


def _carry(frame: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """``frame`` turned by the smallest rotation taking its normal (third column) to ``normal``."""
    axis = np.cross(frame[:, 2], normal)
    s = np.linalg.norm(axis)
    if s < 1e-12:
        return frame
    angle = np.arctan2(s, float(frame[:, 2] @ normal))
    return _orthonormal(Rotation.from_rotvec(axis / s * angle).as_matrix() @ frame)


def _orthonormal(rot: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(rot)
    return u @ vt
