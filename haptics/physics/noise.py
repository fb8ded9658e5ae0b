"""Sensor noise: zero-mean Gaussian noise added to what the hand senses (its pads' touch, their
velocimeters and gyros, the hinge's and the palm servos' angles and positions), at every physics
step, before slip events, touch bits, the bent bit and tracking errors are read from them.
MuJoCo 4 adds no sensor noise of its own (a sensor's ``noise`` attribute is metadata), so the
hand adds it. Ground truth for observers (the palm's frame position and orientation, the contact
sensor naming the square) stays exact."""

from __future__ import annotations

import dataclasses

import numpy as np

UNIT = {"touch": 0.01, "velocity": 0.05, "gyro": 0.5, "angle": 0.02, "position": 0.001}
"""The standard deviations of noise level 1, per kind of sensor: touch 0.01 N (half the touch
threshold), velocities 0.05 m/s (a tenth of a slide's speed), gyros 0.5 rad/s, the hinge's and the
servos' angles 0.02 rad, the servos' positions 1 mm."""
KINDS = {
    "touch": ("palm_touch", "finger_touch"),
    "velocity": ("palm_vel", "finger_vel"),
    "gyro": ("palm_gyro", "finger_gyro"),
    "angle": ("bend", "pose_rx", "pose_ry", "pose_rz"),
    "position": ("pose_x", "pose_y", "pose_z"),
}
"""The hand's sensors (``assets/mjcf/hand.xml``) of each kind; a palm-only hand lacks the finger's."""


@dataclasses.dataclass(frozen=True)
class SensorNoise:
    """How much noise the hand's senses carry: ``level`` times ``UNIT``'s deviations (0: none)."""

    level: float = 0.0
    seed: int = 0
    """Seed of the noise: hand ``b`` of a world draws from ``default_rng([seed, b])``."""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.level) and self.level >= 0):
            raise ValueError(f"sensor noise must be a level of 0 or more, got {self.level}")

    def deviations(self, slices: dict[str, slice], width: int) -> np.ndarray:
        """Per sensor reading (``width`` of them, laid out by ``slices``), its noise's deviation."""
        out = np.zeros(width)
        for kind, names in KINDS.items():
            for name in names:
                if name in slices:
                    out[slices[name]] = self.level * UNIT[kind]
        return out
