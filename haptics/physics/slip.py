"""Discretise slip (pad velocities relative to the object) and the hinge angle into events.

Every action has its own signature: translations move a touching pad by a cell along one axis
of the hand's frame, rotations turn the palm a quarter turn about its normal, bendings change
the hinge by a quarter turn, with (pivots) or without (finger alone) the palm turning about
the hinge axis. The functions here are pure: they see sensor traces, never the world's state.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from haptics.rules import actions as act

NONE = -1
"""The slip event of a motion that matches no action."""


@dataclasses.dataclass(frozen=True)
class SlipConfig:
    """Quantisation thresholds."""

    min_travel: float = 0.5
    """Travel, in cells, below which a pad counts as not sliding along an axis."""
    min_turn: float = np.pi / 4
    """Rotation, in radians, below which a pad or the hinge counts as not turning."""


@dataclasses.dataclass(frozen=True)
class SlipFeatures:
    """A motion's integrated sensor readings, in the hand's (rotating) frames."""

    palm_travel: np.ndarray
    """(forward, left) displacement of the palm pad, in cells."""
    palm_turn: np.ndarray
    """(roll, pitch, yaw) rotation of the palm pad, in radians."""
    finger_travel: np.ndarray
    """(forward, left) displacement of the finger pad, in cells."""
    hinge_change: float
    """Change of the hinge angle, in radians (positive: bending)."""
    palm_counted: bool
    """The palm touched at the settled start or end of the motion."""
    finger_counted: bool
    """The finger touched at the settled start or end of the motion."""


def integrate(
    palm_vel: np.ndarray,
    palm_gyro: np.ndarray,
    finger_vel: np.ndarray,
    hinge: np.ndarray,
    timestep: float,
    cell: float,
    palm_counted: bool,
    finger_counted: bool,
) -> SlipFeatures:
    """Features from per-step traces: site-frame velocities ``[n, 3]`` and hinge angles ``[n + 1]``.

    ``hinge`` holds the angle before the first step and after each step.
    """
    return SlipFeatures(
        palm_travel=palm_vel[:, :2].sum(axis=0) * timestep / cell,
        palm_turn=palm_gyro.sum(axis=0) * timestep,
        finger_travel=finger_vel[:, :2].sum(axis=0) * timestep / cell,
        hinge_change=float(hinge[-1] - hinge[0]),
        palm_counted=palm_counted,
        finger_counted=finger_counted,
    )


def _sign(value: float, threshold: float) -> int:
    return 0 if abs(value) < threshold else (1 if value > 0 else -1)


TRANSLATIONS = {(1, 0): act.FORWARD, (-1, 0): act.BACK, (0, 1): act.LEFT, (0, -1): act.RIGHT}
"""(forward, left) travel signs of each translation."""


def classify(f: SlipFeatures, config: SlipConfig = SlipConfig()) -> int:
    """The action whose signature the features show, or ``NONE``."""
    hinge = _sign(f.hinge_change, config.min_turn)
    pitch = _sign(float(f.palm_turn[1]), config.min_turn)
    yaw = _sign(float(f.palm_turn[2]), config.min_turn)
    if hinge:
        # With the palm still, only the finger moved; a palm pitching the other way is a pivot.
        if pitch == 0:
            return act.BEND_FINGER if hinge > 0 else act.UNBEND_FINGER
        if pitch == -hinge:
            return act.BEND_PALM if hinge > 0 else act.UNBEND_PALM
        return NONE
    if pitch:
        return NONE
    if yaw:
        return act.ROTATE_CW if yaw < 0 else act.ROTATE_CCW
    travel = f.palm_travel if f.palm_counted else f.finger_travel if f.finger_counted else None
    if travel is None:
        return NONE
    key = (_sign(float(travel[0]), config.min_travel), _sign(float(travel[1]), config.min_travel))
    return TRANSLATIONS.get(key, NONE)


ROLLS = {act.FORWARD: (1, 0), act.BACK: (-1, 0), act.LEFT: (0, -1), act.RIGHT: (0, 1)}
"""The palm-only hand: the (pitch, roll) signs of each translation's roll over an edge (about
``z x d``: forward pitches about +y, left rolls about -x)."""


def classify_palm(f: SlipFeatures, config: SlipConfig = SlipConfig()) -> int:
    """The palm-only hand's action whose signature the features show, or ``NONE``: a turn about
    the normal alone is a rotation; a travel of a cell is a translation, either flat or with a
    quarter turn over the edge ahead (and none other)."""
    roll = _sign(float(f.palm_turn[0]), config.min_turn)
    pitch = _sign(float(f.palm_turn[1]), config.min_turn)
    yaw = _sign(float(f.palm_turn[2]), config.min_turn)
    travel = (_sign(float(f.palm_travel[0]), config.min_travel), _sign(float(f.palm_travel[1]), config.min_travel))
    if yaw:
        if roll or pitch or travel != (0, 0):
            return NONE
        return act.ROTATE_CW if yaw < 0 else act.ROTATE_CCW
    if not f.palm_counted:
        return NONE
    a = TRANSLATIONS.get(travel, NONE)
    if a == NONE or (pitch, roll) not in ((0, 0), ROLLS[a]):
        return NONE
    return a
