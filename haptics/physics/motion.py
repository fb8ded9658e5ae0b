"""The hand's motions: each action as a short servo trajectory, in the frame the hand starts in.

The palm servo's reference (the ``anchor`` mocap body) is put at the hand's *commanded* pose
before each action; an action is then the same open-loop trajectory of targets every time:
a minimum-jerk slide, turn, bend or pivot, followed by a hold. The commanded pose is kept
unpressed (the palm's contact plane exactly on its face); the servo target is pressed a
fraction of a millimetre into the surface, which is what keeps the hand on the object on
every face without gravity.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from haptics.objects.box import Vec
from haptics.rules import actions as act
from haptics.rules.hands import HandState

HALF_PI = np.pi / 2


@dataclasses.dataclass(frozen=True)
class MotionConfig:
    """Timing, press and tolerances of the controller (units in each docstring)."""

    move_time: float = 0.15
    """Duration of the minimum-jerk move, in seconds (0.08 s saturated the servos)."""
    hold_time: float = 0.05
    """Hold at the target after the move, in seconds, before contacts are read."""
    press: float = 1e-4
    """Depth of the palm target below the surface, in metres (about 0.5 N of press)."""
    finger_bias: float = 0.005
    """Hinge target offset towards the object, in radians (rests the finger on its face)."""
    blocked_position: float = 0.2
    """Palm tracking error, in cells, above which a move counts as blocked (a quarter turn beside a
    wall sweeps the pad's corners 0.14 cells into it, and the wall pushes the palm that far)."""
    blocked_rotation: float = 0.25
    """Palm orientation tracking error, in radians, above which a move counts as blocked."""
    blocked_hinge: float = 0.35
    """Hinge tracking error, in radians, above which a move counts as blocked."""
    hold_min: float = 0.05
    """The shortest hold, in seconds: a hand whose servos have settled (``settled_*``) by then
    ends its action there; the others hold for ``hold_time``. At ``hold_time`` (the default) every
    hold runs its full length: settled holds ending at 0.02 s saved 8 % of the physics steps but
    changed 4 of 160 000 walk actions of the eight objects (a hand a little less settled at the
    next action's start), and tolerances strict enough to change none (speeds 0.05 cells/s, spin
    0.1 rad/s, errors 0.005 over 5 steps) saved 1 %, less than the check costs
    (docs/decisions.md, "Cheaper physics steps")."""
    settled_steps: int = 3
    """Physics steps at the end of ``hold_min`` over which a settled hand stays under every
    ``settled_*`` tolerance."""
    settled_speed: float = 0.2
    """The palm's and the finger's speed, in cells per second, under which a hand is settled."""
    settled_spin: float = 0.3
    """The palm's angular speed, in rad/s, under which a hand is settled."""
    settled_error: float = 0.01
    """The palm servos' tracking error, in cells and radians, under which a hand is settled."""
    settled_hinge: float = 0.05
    """The hinge servo's tracking error, in radians, under which a hand is settled."""
    settled_touch: float = 2.0
    """A settled hand's pads touch firmly or not at all over the hold's last ``read_time``: each
    pad's touch above this many times ``touch_threshold`` at every step, or below its inverse
    times it (else the hold runs its full length, and the touch bit is read after it)."""
    touch_threshold: float = 0.02
    """Touch reading, in newtons, above which a pad counts as touching."""
    settle_time: float = 0.5
    """Time a freshly placed hand is held before its first action, in seconds (a perturbed start
    rings for 0.2 to 0.6 s: at 0.05 s its touch came and went from one step to the next, at 0.2 s
    a pad's force still dipped to 1.6 times the threshold)."""
    read_time: float = 0.02
    """The final stretch of the hold over which touch readings are averaged, in seconds."""
    jitter_position: float = 0.001
    """Largest in-plane offset of a perturbed start, in metres (a physics-checked table)."""
    jitter_rotation: float = 0.02
    """Largest palm turn and hinge offset of a perturbed start, in radians."""
    reach_time: float = 0.1
    """The palm-only hand: duration of each half-cell slide of a translation, in seconds (it
    slides half a cell, feels, and then slides on or rolls over an edge and slides on)."""
    feel_time: float = 0.02
    """The palm-only hand: the pause after the first half-cell slide, in seconds, over which the
    skin is read for an edge under the pad."""
    roll_time: float = 0.12
    """The palm-only hand: duration of its quarter-turn roll over an edge, in seconds."""
    edge_reach: float = 0.5
    """The palm-only hand: its skin feels an edge under the pad when no contact lies further
    ahead of the pad's centre than this fraction of the pad's half edge (on a face the contacts
    reach the pad's leading corners: 1.0)."""


@dataclasses.dataclass(frozen=True)
class Pose:
    """A commanded palm pose: position (m) and an axis-aligned rotation; plus the hinge target."""

    pos: np.ndarray
    """Palm site position in the object frame, unpressed (contact plane on the face)."""
    rot: np.ndarray
    """3x3 rotation, columns = heading, left, normal (integer-valued: quarter turns only)."""
    hinge: float
    """Commanded hinge angle: 0 (straight) or pi/2 (bent)."""
    lift: float = 0.0
    """Curved objects: how far (m, along the normal) the palm's contact plane stands above the
    surface point it is over, where the flat pad rests (``haptics.physics.surface.PadRest``)."""

    def quat(self) -> np.ndarray:
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(self.rot, dtype=np.float64).ravel())
        return q


DIRECTIONS = {act.FORWARD: (1, 0, 0), act.BACK: (-1, 0, 0), act.LEFT: (0, 1, 0), act.RIGHT: (0, -1, 0)}
"""Each translation's direction in the pad's frame (x heading, y left)."""


def quat_matrices(q: np.ndarray) -> np.ndarray:
    """Rotation matrices ``[k, 3, 3]`` of unit quaternions ``[k, 4]`` (MuJoCo's w, x, y, z)."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1),
        ],
        axis=1,
    )


def _vec(v: Vec) -> np.ndarray:
    return np.array(v, dtype=np.float64)


def nominal_pose(state: HandState, cell: float, pad_half: float) -> Pose:
    """The commanded pose of a discrete state (for placing the hand; the rules are not consulted)."""
    n, h = _vec(state.normal), _vec(state.heading)
    rot = np.column_stack([h, np.cross(n, h), n])
    pos = _vec(state.palm) * cell / 2 + n * pad_half
    return Pose(pos=pos, rot=rot, hinge=HALF_PI if state.bent else 0.0)


def measured_state(pos: np.ndarray, rot: np.ndarray, hinge: float, cell: float, pad_half: float) -> HandState:
    """The discrete state nearest a measured palm pose (for checking physics against the rules)."""
    n = np.rint(rot[:, 2]).astype(int)
    h = np.rint(rot[:, 0]).astype(int)
    centre = np.rint((pos - n * pad_half) * 2 / cell).astype(int)
    return HandState(
        normal=(int(n[0]), int(n[1]), int(n[2])),
        palm=(int(centre[0]), int(centre[1]), int(centre[2])),
        heading=(int(h[0]), int(h[1]), int(h[2])),
        bent=bool(hinge > np.pi / 4),
    )


def _rot_y(theta: np.ndarray) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    out = np.zeros((*np.shape(theta), 3, 3))
    out[..., 0, 0] = c
    out[..., 0, 2] = s
    out[..., 1, 1] = 1.0
    out[..., 2, 0] = -s
    out[..., 2, 2] = c
    return out


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """One action's targets, per physics step, in the anchor frame."""

    pos: np.ndarray
    """``[n, 3]`` palm position targets, pressed."""
    vel: np.ndarray
    """``[n, 3]`` their velocities."""
    rotvec: np.ndarray
    """``[n, 3]`` palm orientation targets as rotation vectors."""
    angvel: np.ndarray
    """``[n, 3]`` their angular velocities."""
    hinge: np.ndarray
    """``[n]`` change of the hinge target from its commanded value."""
    hinge_vel: np.ndarray
    """``[n]`` its velocity."""
    end_pos: np.ndarray
    """Unpressed palm position at the end, in the anchor frame."""
    end_rot: np.ndarray
    """Palm rotation at the end, in the anchor frame (quarter turns)."""
    end_hinge: float
    """Change of the commanded hinge angle."""


def trajectories(config: MotionConfig, timestep: float, cell: float, hinge_point: np.ndarray) -> list[Trajectory]:
    """Each action's trajectory; ``hinge_point`` is the hinge's position in the palm frame."""
    n_move = round(config.move_time / timestep)
    n_hold = round(config.hold_time / timestep)
    tau = np.minimum(np.arange(1, n_move + n_hold + 1) / n_move, 1.0)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5  # minimum jerk, 0 -> 1
    ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / config.move_time
    ds[tau >= 1.0] = 0.0
    zeros3 = np.zeros((len(s), 3))
    up = np.array([0.0, 0.0, 1.0])
    out = []
    for a in range(len(act.ARTICULATED)):
        pos, vel, rotvec, angvel = zeros3.copy(), zeros3.copy(), zeros3.copy(), zeros3.copy()
        hinge, hinge_vel = np.zeros(len(s)), np.zeros(len(s))
        normal = np.tile(up, (len(s), 1))
        end_pos, end_rot, end_hinge = np.zeros(3), np.eye(3), 0.0
        if a in (act.FORWARD, act.BACK, act.LEFT, act.RIGHT):
            d = np.array(DIRECTIONS[a], dtype=np.float64) * cell
            pos, vel, end_pos = s[:, None] * d, ds[:, None] * d, d
        elif a in (act.ROTATE_CW, act.ROTATE_CCW):
            sign = -1.0 if a == act.ROTATE_CW else 1.0  # clockwise seen from outside: about -normal
            rotvec[:, 2], angvel[:, 2] = sign * HALF_PI * s, sign * HALF_PI * ds
            c, si = 0.0, sign
            end_rot = np.array([[c, -si, 0.0], [si, c, 0.0], [0.0, 0.0, 1.0]])
        elif a in (act.BEND_FINGER, act.UNBEND_FINGER):
            sign = 1.0 if a == act.BEND_FINGER else -1.0
            hinge, hinge_vel, end_hinge = sign * HALF_PI * s, sign * HALF_PI * ds, sign * HALF_PI
        else:  # pivot the palm about the hinge line; the finger stays where it lies
            sign = 1.0 if a == act.UNBEND_PALM else -1.0
            theta, omega = sign * HALF_PI * s, sign * HALF_PI * ds
            r = _rot_y(theta)
            pos = hinge_point - r @ hinge_point
            dr = np.zeros_like(r)  # d R_y / d theta
            dr[:, 0, 0], dr[:, 0, 2], dr[:, 2, 0], dr[:, 2, 2] = (
                -np.sin(theta),
                np.cos(theta),
                -np.cos(theta),
                -np.sin(theta),
            )
            vel = -(dr @ hinge_point) * omega[:, None]
            rotvec[:, 1], angvel[:, 1] = theta, omega
            normal = r @ up
            hinge, hinge_vel, end_hinge = -theta, -omega, -sign * HALF_PI
            end_rot = np.rint(_rot_y(np.array(sign * HALF_PI)))
            end_pos = hinge_point - end_rot @ hinge_point
        out.append(
            Trajectory(
                pos=pos - config.press * normal,
                vel=vel,
                rotvec=rotvec,
                angvel=angvel,
                hinge=hinge,
                hinge_vel=hinge_vel,
                end_pos=end_pos,
                end_rot=end_rot,
                end_hinge=end_hinge,
            )
        )
    return out


def compose(pose: Pose, traj: Trajectory) -> Pose:
    """The commanded pose after ``traj`` completes from ``pose``. Its turn is a quarter turn or
    none, so a pose on a box's grid of quarter turns stays exact over any number of actions; a
    pose off it (on a curved object) is kept orthonormal."""
    rot = pose.rot @ np.rint(traj.end_rot)
    if not np.array_equal(rot, np.rint(rot)):
        u, _, vt = np.linalg.svd(rot)
        rot = u @ vt
    return Pose(pos=pose.pos + pose.rot @ traj.end_pos, rot=rot, hinge=pose.hinge + traj.end_hinge)


def _min_jerk(n: int, start: int, n_move: int) -> tuple[np.ndarray, np.ndarray]:
    """Progress ``[n]`` (0 -> 1) of a minimum-jerk move over physics steps ``start + 1`` to
    ``start + n_move`` (0 before, 1 after), and its rate per step."""
    tau = np.clip((np.arange(1, n + 1) - start) / n_move, 0.0, 1.0)
    return 10 * tau**3 - 15 * tau**4 + 6 * tau**5, (30 * tau**2 - 60 * tau**3 + 30 * tau**4) * (tau < 1) / n_move


def _axis_angle(axis: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """``[n, 3, 3]`` rotations by ``theta`` ``[n]`` about the unit ``axis`` (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(theta)[:, None, None], np.cos(theta)[:, None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


@dataclasses.dataclass(frozen=True)
class PalmMotions:
    """The palm-only hand's six actions (``haptics.physics.palm``): ``straight[a]`` for each,
    and for each translation ``rolled[a]``, the same motion until ``feel_step`` and from there a
    quarter-turn roll over the edge at the pad's centre line, then the rest of the cell along the
    next face. Every trajectory has ``feel_step`` steps in common and the same length."""

    straight: list[Trajectory]
    rolled: dict[int, Trajectory]
    feel_step: int
    """Physics steps of the first half-cell slide and the pause to feel (the reflex's cut)."""


def palm_motions(config: MotionConfig, timestep: float, cell: float, pad_half: float) -> PalmMotions:
    """The palm-only hand's trajectories, in the anchor frame (the pose the hand starts from).

    A translation along ``d`` slides half a cell (``reach_time``) and pauses (``feel_time``).
    Straight on, it slides the second half. Rolled, it turns a quarter turn (``roll_time``)
    about the line under the pad's centre on its contact plane (``pad_half`` below the palm's
    site), axis ``z x d``, which carries the pad's normal ``z`` onto ``d``; then it slides the
    second half along its new heading (``-z`` in the anchor frame)."""
    n_reach = round(config.reach_time / timestep)
    n_feel = n_reach + round(config.feel_time / timestep)
    n_roll = round(config.roll_time / timestep)
    n_hold = round(config.hold_time / timestep)
    n = n_feel + n_roll + n_reach + n_hold
    half = cell / 2
    up = np.array([0.0, 0.0, 1.0])
    zeros3, zeros = np.zeros((n, 3)), np.zeros(n)

    def trajectory(pos, normal, rotvec, end_pos, end_rot) -> Trajectory:
        return Trajectory(
            pos=pos - config.press * normal,
            vel=np.gradient(pos, timestep, axis=0),
            rotvec=rotvec,
            angvel=np.gradient(rotvec, timestep, axis=0),
            hinge=zeros,
            hinge_vel=zeros,
            end_pos=end_pos,
            end_rot=end_rot,
            end_hinge=0.0,
        )

    first, _ = _min_jerk(n, 0, n_reach)
    straight, rolled = [], {}
    for a in range(len(act.UNARTICULATED)):
        if a in (act.ROTATE_CW, act.ROTATE_CCW):
            sign = -1.0 if a == act.ROTATE_CW else 1.0
            s, _ = _min_jerk(n, 0, round(config.move_time / timestep))
            rotvec = zeros3.copy()
            rotvec[:, 2] = sign * HALF_PI * s
            end_rot = np.array([[0.0, -sign, 0.0], [sign, 0.0, 0.0], [0.0, 0.0, 1.0]])
            straight.append(trajectory(zeros3.copy(), np.tile(up, (n, 1)), rotvec, np.zeros(3), end_rot))
            continue
        d = np.array(DIRECTIONS[a], dtype=np.float64)
        second, _ = _min_jerk(n, n_feel, n_reach)
        pos = (first + second)[:, None] * half * d
        straight.append(trajectory(pos, np.tile(up, (n, 1)), zeros3.copy(), cell * d, np.eye(3)))
        # Rolled: about the edge line through q (under the pad's centre), then along -z.
        axis = np.cross(up, d)
        roll, _ = _min_jerk(n, n_feel, n_roll)
        slide, _ = _min_jerk(n, n_feel + n_roll, n_reach)
        turn = _axis_angle(axis, HALF_PI * roll)
        q = half * d - pad_half * up
        centre = half * d * first[:, None]  # before the roll, the first slide
        rolled_pos = q + turn @ (pad_half * up) - half * up * slide[:, None]
        pos = np.where((np.arange(n) < n_feel)[:, None], centre, rolled_pos)
        normal = turn @ up
        end_rot = np.rint(turn[-1])
        rolled[a] = trajectory(pos, normal, HALF_PI * roll[:, None] * axis, pos[-1], end_rot)
    return PalmMotions(straight=straight, rolled=rolled, feel_step=n_feel)
