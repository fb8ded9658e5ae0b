"""The world factory: every compatibility rule in one place, each refusal naming the problem."""

import numpy as np
import pytest

from haptics.objects import BadObject
from haptics.physics import Placement
from haptics.worlds import BadWorld, MuJoCoWorld, TableWorld, WorldFactory, WorldSpec


@pytest.mark.parametrize(
    ("spec", "needle"),
    [
        (WorldSpec(world="moon"), "unknown world 'moon'; worlds are reference, table, mujoco"),
        (WorldSpec(hand="tentacle"), "unknown hand 'tentacle'"),
        (WorldSpec(frame="sky"), "unknown frame 'sky'"),
        (WorldSpec(frame="world"), "the world frame needs the mujoco world"),
        (WorldSpec(placement=Placement()), "an object pose needs the mujoco world"),
        (WorldSpec(landmarks=25), "25 landmarks are more than the 24 locations of the 2x2x2 object"),
        (WorldSpec(object="cuboid", landmarks=-1), "landmarks must be a count from 0 to 22 or 'all'"),
        (WorldSpec(landmarks="many"), "landmarks must be a count from 0 to 24 or 'all'"),
    ],
)
def test_an_impossible_world_is_refused_by_name(spec, needle):
    with pytest.raises(BadWorld, match=needle):
        WorldFactory(spec)


def test_the_palm_only_hand_is_refused_on_a_curved_object_by_name(sphere):
    with pytest.raises(BadWorld, match="only the articulated hand follows a curved surface, not the unarticulated"):
        WorldFactory(WorldSpec(world="mujoco", hand="unarticulated"), obj=sphere)


def test_an_unknown_object_is_the_objects_error():
    with pytest.raises(BadObject, match="unknown object 'teapot'"):
        WorldFactory(WorldSpec(object="teapot"))


def test_every_landmark_and_one_landmark_stream_per_hand():
    factory = WorldFactory(WorldSpec(object="cuboid", landmarks="all"))
    assert factory.landmarks == 22
    world = factory([np.random.default_rng(s) for s in range(3)])
    assert isinstance(world, TableWorld) and world.batch_size == 3
    assert all(len(lm) == 22 for lm in world.landmarks)


@pytest.mark.mujoco
def test_the_same_object_on_another_world_is_not_read_again():
    factory = WorldFactory(WorldSpec(world="mujoco", landmarks=3, placement=Placement.parse("0.1,0,0,0,0,30")))
    physical = factory([np.random.default_rng(0)])
    assert isinstance(physical, MuJoCoWorld) and np.allclose(physical.hands.placement.pos, [0.1, 0, 0])
    rules = factory.with_world("reference", landmarks=0)
    assert rules.obj is factory.obj and rules.spec.placement is None and rules.landmarks == 0
    world = rules([np.random.default_rng(0)])
    assert isinstance(world, TableWorld) and world.n_landmarks == 0
