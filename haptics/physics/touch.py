"""The palm/finger hand's controller: it steers by touch alone, on any object (``TouchHands``).

The hand, its sensors and its ten actions are those of ``haptics.physics.hands``; the controller
uses only the hand's senses (the palm's tactile skin, its touch sensors, its joints, its servo
errors) and its own commands, never the object. On a face in the commanded plane it runs the
boxes' stiff open-loop motions. Once its skin feels a surface turned out of that plane, or the
pressure of a convex surface under the pad's centre, it follows the surface with hybrid
force/motion control: a compliant palm servo (``scene.Compliance``) presses along the felt
normal while a slide is re-planned, stretch by stretch, from what the palm feels. On a box or a
polycube it never feels such a surface and every motion is the boxes' own; on a curved object
(``haptics.physics.surface.SurfaceHands``, which adds the labels of a curved object's squares)
it follows the surface.

As on boxes, whether an action was possible, what was felt and where the hand is are read from
the sensors and contacts after the motion.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from haptics.objects.patches import SHARP_ANGLE
from haptics.physics.hands import STATE, PhysicalHands, PhysicsConfig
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
CENTRED = 0.4
"""Distance from the pad's centre, in cells, within which concentrated pressure is a convex
surface under the pad (a flat pad rests on a sphere at its centre); further out, an edge or a
corner under its rim."""
COS_SHARP = np.cos(SHARP_ANGLE)
DEADBAND = np.radians(0.5)
"""How far the felt normal may turn from the commanded one for the skin to feel the commanded face."""


class TouchHands(PhysicalHands):
    """A batch of physical palm/finger hands on any object, steered by touch alone (hybrid
    force/motion control); hand ``b`` with landmark patches ``landmarks[b]``. On a box or a
    polycube the box's scene and labels (``PhysicalHands``); ``SurfaceHands`` labels a curved
    object's squares.

    Each hand keeps one thing it has learnt by touch since it was put down: whether the surface
    is curved. Its palm's tactile skin (the contact sensor ``palm_contact``: its strongest
    contacts' normal forces, points and normals) says so where it feels a surface turned out of
    the commanded plane (by more than ``DEADBAND``), or pressure concentrated within ``CENTRED``
    of the pad's centre (a flat pad on a convex surface feels its own plane's normal: the
    contact, not its normal, gives the surface away). Contacts turned more than a sharp edge's
    ``SHARP_ANGLE`` (a wall, the face beyond an edge) are not the surface under the pad, and
    pressure concentrated under the pad's rim is an edge or a corner: neither says curved. The
    skin is read after the first ``SKIN_STEPS`` of a placement's settle, at the end of every
    action, and at the early check of a stiff translation (0.06 s, a third of the way).

    - **Nothing curved felt yet**: every motion is the boxes' stiff open-loop one, and the pose
      after it is the plan (dead reckoning). A translation that feels a curved surface on the
      way turns compliant from there on.
    - **Curved**: a slide or a turn with the palm touching runs with the compliant palm servo
      (``scene.Compliance``: a near-constant press along the pad's normal; the tilt soft in
      turns and in the hold). After each stretch of a slide (and at the early check) the
      controller reads the skin and its joints, moves its servos' reference onto the palm's
      pose, rolls the pad towards where the pressure is concentrated (a centre-of-pressure
      servo) and commands the rest of the slide along the turned heading. Where it feels
      nothing, or a normal turned further than ``SHARP_ANGLE``, it goes on straight in the plane
      it was in. The next action starts from the palm's pose as its joints read it. A hand put
      down on a curved surface lies down on it with the compliant servo for the rest of its
      settle.

    Bends and pivots are the boxes' stiff quarter turns. The object is never read: on a box or a
    polycube the skin never feels a curved surface, and every motion is the boxes' own."""

    def __init__(
        self,
        obj,
        landmarks: Sequence[Sequence[int]],
        config: PhysicsConfig | None = None,
        placement: Placement | None = None,
        threads: int | None = None,
    ):
        super().__init__(obj, landmarks, config, placement, threads)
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
        self._translation = np.isin(np.arange(len(self._traj)), list(TRANSLATIONS))
        """Per action, whether it is a translation (a look-up: ``np.isin`` costs more)."""
        self._rotation = np.isin(np.arange(len(self._traj)), [act.ROTATE_CW, act.ROTATE_CCW])
        self._walking = np.zeros(0, bool)
        self._curved = np.zeros(len(self.models), bool)
        """Per hand, whether its skin has felt a curved surface since it was put down."""
        self._placed_soft = np.zeros(len(self.models), bool)
        """Per hand, whether it lay down with the compliant servo when it was last placed."""
        self._dt = self.config.scene.timestep

    def set_placement(self, placement: Placement) -> None:
        """``PhysicalHands.set_placement``, in the compliant scenes too (slides and holds on a
        curved surface run in them)."""
        super().set_placement(placement)
        for m in {id(mm): mm for mm in getattr(self, "_sliding", []) + getattr(self, "_lying", [])}.values():
            m.body_pos[self._object_body] = placement.pos
            m.body_quat[self._object_body] = placement.quat()

    def snapshot(self) -> dict[str, np.ndarray]:
        """``PhysicalHands.snapshot``, and what each hand has learnt by touch since it was put
        down: whether the surface is curved."""
        return {**super().snapshot(), "curved": self._curved.copy()}

    def restore(self, snapshot: dict[str, np.ndarray]) -> None:
        super().restore(snapshot)
        self._curved[...] = snapshot.get("curved", np.zeros_like(self._curved))  # older snapshots: felt no curve

    def _cuts(self, i: int, action: int) -> tuple[int, ...]:
        if self._walking[i]:  # a slide on a curved surface is corrected after every stretch
            return (self._n_early, *self._walk_cuts)
        return (self._n_early,)  # a stiff slide feels for a curve at the early check

    def _may_end_early(self, idx: np.ndarray) -> np.ndarray:
        """Stiff motions end their hold once settled; compliant ones (on a curved surface the pad
        lies down during the hold, and a flat pad on a faceted surface chatters) hold it all."""
        return ~self._pressing[idx]

    def feels_curve(
        self, sensed: np.ndarray, normals: np.ndarray, centres: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Whether the palm's skin, over sensor rows ``sensed`` ``[k, t, nsensordata]``, feels a
        surface ``[k]``, and whether that surface is other than a face in the plane of the
        commanded pad (normals ``[k, 3]``, centres ``[k, 3]``, world frame): its normal turned by
        more than ``DEADBAND``, or the pressure concentrated (spread under ``FLAT_SPREAD``) within
        ``CENTRED`` of the pad's centre, as a flat pad feels a convex surface. Pressure
        concentrated further out is an edge or a corner under the pad's rim; contacts turned more
        than ``SHARP_ANGLE`` (a wall, the face beyond an edge) are left out."""
        force, point, normal, spread = self.sensed_surface(sensed, facing=normals)
        touch = force > self.config.motion.touch_threshold
        turned = np.einsum("kj,kj->k", normal, normals) < np.cos(DEADBAND)
        offset = point - centres
        offset -= normals * np.einsum("kj,kj->k", offset, normals)[:, None]
        centred = np.linalg.norm(offset, axis=1) <= CENTRED * self.cell
        return touch, touch & (turned | ((spread < FLAT_SPREAD * self.cell) & centred))

    def _plan(self, rows: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[Pose]]:
        ctrl, targets, ends = super()._plan(rows, actions)
        curved = self._curved[rows]
        # On a curved surface, with the palm touching, a translation follows it and a turn presses
        # on it with the compliant servo. Otherwise (or with the palm in the air) every motion is
        # the stiff one, and a translation probes as it goes.
        self._rows = np.asarray(rows)
        touching = self.contacts[rows, 0].astype(bool)
        translation = self._translation[actions]
        self._walking = translation & touching & curved
        self._probing = translation & touching & ~curved
        self._turning = self._rotation[actions] & touching & curved
        self._pressing = self._walking | self._turning
        self._anchor_rot = np.stack([self.placement.rot @ self.poses[b].rot for b in rows])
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

    def sensed_surface(
        self, sensed: np.ndarray, facing: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What the palm's skin reads over sensor rows ``sensed`` ``[k, t, nsensordata]``: the mean
        normal force ``[k]`` (N), the force-weighted contact point ``[k, 3]``, the unit normal of
        the surface pressing on it ``[k, 3]`` (world frame; zeros where nothing touches) and how
        far the pressure spreads about that point ``[k]`` (m, the force-weighted deviation). With
        ``facing`` ``[k, 3]``, contacts whose normals turn more than ``SHARP_ANGLE`` from it count
        for nothing."""
        slots = self.skin(sensed)
        force = np.maximum(slots[:, :, 1], 0.0)  # the normal component, in the contact frame
        into = slots[:, :, 7:10]  # the skin's normals point into the object
        if facing is not None:
            force = np.where(np.einsum("ksj,kj->ks", into, facing) <= -COS_SHARP, force, 0.0)
        total = force.sum(axis=1)
        weight = force / np.where(total > 0, total, 1.0)[:, None]
        points = slots[:, :, 4:7]
        point = np.einsum("ks,ksj->kj", weight, points)
        off = points - point[:, None]
        spread = np.sqrt(np.einsum("ks,ksj,ksj->k", weight, off, off))
        normal = -np.einsum("ks,ksj->kj", weight, into)
        length = np.sqrt(np.einsum("kj,kj->k", normal, normal))
        normal /= np.where(length > 0, length, 1.0)[:, None]
        return total / sensed.shape[1], point, normal, spread

    def _palm(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The palm's positions ``[k, 3]`` and rotation matrices ``[k, 3, 3]`` in the world, as its
        joints read them in physics ``states`` ``[k, nstate]`` (proprioception; a state vector is
        time, then the joints' positions)."""
        q = states[:, 1 + self._root : 1 + self._root + 7]
        return q[:, :3].copy(), quat_matrices(q[:, 3:])

    def _comply(self, live: np.ndarray, step: int, sensed: np.ndarray) -> None:
        """Probing (stiff) translations (positions ``live``) whose skin, over the last stretch,
        feels a curved surface (``feels_curve``) learn it and turn compliant from ``step`` on."""
        probing = self._probing[live]
        if not probing.any():
            return
        idx = live[probing]
        anchor = self._anchor_rot[idx]  # a stiff motion's anchor stays where the action started
        centres = self._ctrl_now[idx, step - 1, 7:10] + np.einsum(
            "kij,kj->ki", anchor, self._targets_now[idx, step - 1, 0:3]
        )
        _, curved = self.feels_curve(sensed[probing, -SKIN_STEPS:], anchor[:, :, 2], centres)
        off = idx[curved]
        self._curved[self._rows[off]] = True
        if off.size:
            self._probing[off], self._walking[off], self._pressing[off] = False, True, True
            self._ctrl_now[off, step:, 2] -= self._deeper
            self._targets_now[off, step:, 2] -= self._deeper

    def _steer(
        self, live: np.ndarray, rows: np.ndarray, acts: np.ndarray, step: int, sensed: np.ndarray, state: np.ndarray
    ) -> None:
        mc = self.config.motion
        if step >= self.n_steps:
            return
        self._comply(live, step, sensed)
        walking = self._walking[live]
        if not walking.any():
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
        """After a compliant motion (a slide or a turn on a curved surface, a placement that lay
        down), where the palm is, as its joints read it: the pad rests on the surface there, so
        the next action, which presses ``press`` below its start, starts from there. After a
        stiff one, the plan, as on a box. Either way, the skin read there says whether the surface
        is curved (``_learn``; after an action, for the whole batch at once in ``_moved``)."""
        soft = self._placed_soft[b] if i is None else self._pressing[i]
        if soft:
            site, palm = self._palm(self.state[b][None])
            pose = Pose(self.placement.to_object(site[0]), self.placement.rot.T @ palm[0], planned.hinge)
        else:
            pose = planned
        if i is None:
            self._learn(np.array([b]), [pose], self.placed_readings[None, -SKIN_STEPS:])
        return pose

    def _moved(self, rows: np.ndarray, moved: np.ndarray) -> None:
        if moved.size:
            bs = rows[moved]
            self._learn(bs, [self.poses[b] for b in bs], self.last_readings(moved, SKIN_STEPS))

    def _learn(self, bs: np.ndarray, poses: list[Pose], sensed: np.ndarray) -> None:
        """Hands ``bs``, standing at their commanded ``poses`` (object frame), learn from their skin
        (sensor rows ``sensed`` ``[k, t, nsensordata]``) whether the surface there is curved."""
        rot = self.placement.rot
        normals = np.stack([p.rot[:, 2] for p in poses]) @ rot.T
        centres = np.stack([p.pos for p in poses]) @ rot.T + self.placement.pos
        _, curved = self.feels_curve(sensed, normals, centres)
        self._curved[bs] |= curved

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

    def _settle(self, b, m, d, pose: Pose, n: int):
        # Held stiffly as put down; where the skin then feels a curved surface, the hand learns it
        # (and forgets what it learnt before it was put down) and the pad lies down on it under
        # the compliant servo's preload.
        n_probe = min(SKIN_STEPS, n)
        felt = np.empty((n_probe, m.nsensordata))
        for k in range(n_probe):
            mujoco.mj_step(m, d)
            felt[k] = d.sensordata
        seen = self.placement.to_world(pose)
        _, curved = self.feels_curve(felt[None], seen.rot[None, :, 2], seen.pos[None])
        self._placed_soft[b] = self._curved[b] = curved[0]
        if not self._placed_soft[b]:
            mujoco.mj_step(m, d, nstep=n - n_probe)
            return m, d, self.config.motion.press
        lying = self._lying[b]
        state = np.empty(mujoco.mj_stateSize(m, STATE))
        mujoco.mj_getState(m, d, state, STATE)
        d = self._data_of(lying)
        mujoco.mj_resetData(lying, d)
        mujoco.mj_setState(lying, d, state, STATE)
        press = self.config.scene.compliance.press
        self._hold(d, pose, press)
        mujoco.mj_step(lying, d, nstep=n - n_probe)
        return lying, d, press

    def _settled_error(self, b: int, d, pose: Pose, press: float) -> np.ndarray:
        if not self._placed_soft[b]:
            return super()._settled_error(b, d, pose, press)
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
