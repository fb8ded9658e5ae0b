"""Sensor noise (``haptics.physics.noise``): what the hand senses carries it, the physics and
the observers' ground truth do not."""

import dataclasses

import numpy as np
import pytest

from haptics.objects import parse_object
from haptics.physics import PhysicsConfig
from haptics.physics.kinds import physical_hands
from haptics.physics.noise import KINDS, UNIT, SensorNoise
from haptics.rules import rules_for
from haptics.worlds import BadWorld, WorldFactory, WorldSpec

pytestmark = pytest.mark.mujoco


def readings(noise: SensorNoise):
    """One forward slide of one hand on the cube: its sensor rows and its physics state after."""
    obj = parse_object("cube")
    hands = physical_hands("articulated")(obj, [()], config=dataclasses.replace(PhysicsConfig(), noise=noise))
    hands.place([rules_for("articulated", obj).start()])
    hands.act(np.array([0]))
    ran = hands.ran[0]
    return hands.readings[1][0, :ran], hands.state[0].copy(), hands._s


def test_noise_is_added_to_the_senses_at_its_level_and_nowhere_else():
    clean, state0, slices = readings(SensorNoise())
    noisy, state1, _ = readings(SensorNoise(level=2.0, seed=3))
    np.testing.assert_array_equal(state0, state1)  # the physics is the same: noise is in what is sensed
    diff = noisy - clean
    for kind, names in KINDS.items():
        for name in names:
            d = diff[:, slices[name]].ravel()
            assert np.std(d) == pytest.approx(2.0 * UNIT[kind], rel=0.25), name
            assert abs(np.mean(d)) < 4 * 2.0 * UNIT[kind] / np.sqrt(len(d)), name
    for exact in ("palm_pos", "palm_quat", "palm_contact"):  # ground truth for observers
        assert (diff[:, slices[exact]] == 0).all(), exact
    again, _, _ = readings(SensorNoise(level=2.0, seed=3))
    np.testing.assert_array_equal(again, noisy)  # the same seed, the same draws


def test_noise_is_refused_where_there_is_no_physics_or_below_zero():
    with pytest.raises(BadWorld, match="sensor noise needs the mujoco world"):
        WorldFactory(WorldSpec(object="cube", world="table", noise=1.0))
    with pytest.raises(BadWorld, match="level of 0 or more"):
        WorldFactory(WorldSpec(object="cube", world="mujoco", noise=-1.0))
    with pytest.raises(ValueError, match="level of 0 or more"):
        SensorNoise(level=float("nan"))
