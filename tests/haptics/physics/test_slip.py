"""The slip discretiser on synthetic sensor traces, one signature per action."""

import numpy as np
import pytest

from haptics.physics.slip import NONE, SlipConfig, classify, integrate
from haptics.rules import actions as act

DT, CELL, N = 0.002, 0.05, 100


def trace(
    palm_v=(0, 0, 0), palm_w=(0, 0, 0), finger_v=(0, 0, 0), hinge=(0.0, 0.0), palm=True, finger=True, noise=0.0, seed=0
):
    """Constant velocities whose integral over N steps is the given displacement / rotation."""
    rng = np.random.default_rng(seed)

    def per_step(total, scale):
        return np.tile(np.array(total, dtype=float) * scale / (N * DT), (N, 1)) + rng.normal(0, noise, (N, 3))

    return integrate(
        per_step(palm_v, CELL),
        per_step(palm_w, 1.0),
        per_step(finger_v, CELL),
        np.linspace(hinge[0], hinge[1], N + 1),
        DT,
        CELL,
        palm,
        finger,
    )


Q = np.pi / 2
CASES = [
    ("forward", dict(palm_v=(1, 0, 0), finger_v=(1, 0, 0)), act.FORWARD),
    ("back", dict(palm_v=(-1, 0, 0), finger_v=(-1, 0, 0)), act.BACK),
    ("left", dict(palm_v=(0, 1, 0), finger_v=(0, 1, 0)), act.LEFT),
    ("right", dict(palm_v=(0, -1, 0), finger_v=(0, -1, 0)), act.RIGHT),
    # The finger sweeps an arc of a quarter circle (pi/2 cells sideways) while the palm turns.
    ("rotate_cw", dict(palm_w=(0, 0, -Q), finger_v=(0, -Q, 0)), act.ROTATE_CW),
    ("rotate_ccw", dict(palm_w=(0, 0, Q), finger_v=(0, Q, 0)), act.ROTATE_CCW),
    ("bend_finger", dict(hinge=(0, Q), finger=False), act.BEND_FINGER),
    ("unbend_finger", dict(hinge=(Q, 0)), act.UNBEND_FINGER),
    ("unbend_palm", dict(palm_w=(0, Q, 0), palm_v=(0.05, 0, 0.8), hinge=(Q, 0)), act.UNBEND_PALM),
    ("bend_palm", dict(palm_w=(0, -Q, 0), palm_v=(-0.05, 0, -0.8), hinge=(0, Q), palm=False), act.BEND_PALM),
    # A pad in the air (finger over the edge) slides forward with the palm: the palm counts.
    ("forward, finger in the air", dict(palm_v=(1, 0, 0), finger_v=(1, 0, 0), finger=False), act.FORWARD),
    # The palm in the air: only the finger's slip counts.
    ("forward, palm in the air", dict(palm_v=(0, 0, 0), finger_v=(1, 0, 0), palm=False), act.FORWARD),
]


@pytest.mark.parametrize(("name", "kw", "want"), CASES, ids=[c[0] for c in CASES])
def test_each_action_has_its_signature(name, kw, want):
    assert classify(trace(**kw)) == want


@pytest.mark.parametrize(("name", "kw", "want"), CASES, ids=[c[0] for c in CASES])
def test_signatures_survive_sensor_noise(name, kw, want):
    # Per-step noise of 0.1 m/s (rad/s) integrates to about 0.05 cells: far below the thresholds.
    assert classify(trace(**kw, noise=0.1, seed=3)) == want


@pytest.mark.parametrize(
    "kw",
    [
        dict(),  # nothing moved
        dict(palm_v=(0.3, 0.2, 0)),  # less than half a cell
        dict(palm_v=(1, 1, 0)),  # diagonal: no action slides both ways
        dict(palm_w=(0, Q, 0)),  # the palm pitches with the hinge still
        dict(palm_w=(0, Q, 0), hinge=(0, Q)),  # pitch and hinge the same way: no pivot does that
        dict(palm_v=(1, 0, 0), palm=False, finger=False),  # no pad touched: no slip to feel
    ],
)
def test_motions_that_match_no_action(kw):
    assert classify(trace(**kw)) == NONE


def test_thresholds_are_the_configured_ones():
    near = trace(palm_v=(0.45, 0, 0))
    assert classify(near) == NONE
    assert classify(near, SlipConfig(min_travel=0.4)) == act.FORWARD
