"""The object's pose: what the hand feels does not depend on it; a world-frame control does."""

import numpy as np
import pytest

from haptics.objects import Box
from haptics.physics import Placement
from haptics.worlds import WORLD_CELLS, MuJoCoWorld

pytestmark = pytest.mark.mujoco


def walk(placement, frame="object", steps=60):
    world = MuJoCoWorld(Box((2, 2, 2)), [np.array([1, 5, 9, 20])] * 2, placement=placement, frame=frame)
    world.reset("random", [np.random.default_rng(i) for i in range(2)])
    rng = np.random.default_rng(0)
    xs, locations = [], []
    for _ in range(steps):
        p = world.step(rng.integers(10, size=2))
        xs.append(p.x)
        locations.append(world.locations())
    return np.array(xs), np.array(locations)


def test_what_the_hand_feels_does_not_depend_on_where_the_object_stands():
    """Slip is measured relative to the hand and the object: moving and turning the object
    changes no percept and no location (docs/model.md section 8; the paper's object-centred claim)."""
    x0, loc0 = walk(None)
    x1, loc1 = walk(Placement.random(np.random.default_rng(5)))
    assert np.array_equal(x0, x1) and np.array_equal(loc0, loc1)
    assert (x0.sum(axis=2) > 0).mean() > 0.3  # the walk did move


def test_a_world_frame_input_changes_with_the_pose():
    x0, _ = walk(None, frame="world")
    x1, _ = walk(Placement.random(np.random.default_rng(5)), frame="world")
    felt = x0.shape[2] - 3 * WORLD_CELLS
    assert np.array_equal(x0[..., :felt], x1[..., :felt])
    moved = x0[..., :felt].sum(axis=2) > 0
    assert (x0[..., felt:][moved] != x1[..., felt:][moved]).any(axis=1).mean() > 0.9
    assert np.allclose(x0[..., felt:][moved].sum(axis=1), 3)  # one cell per axis


def test_a_pose_is_parsed_or_refused():
    p = Placement.parse("0.1,0,0,0,0,90")
    assert np.allclose(p.pos, [0.1, 0, 0]) and np.allclose(p.rot @ [1, 0, 0], [0, 1, 0])
    for bad in ("1,2,3", "a,b,c,d,e,f", "0,0,0,0,0,nan"):
        with pytest.raises(ValueError, match="X,Y,Z,RX,RY,RZ"):
            Placement.parse(bad)


def test_a_curved_object_moved_after_it_was_built_feels_as_one_built_there(sphere):
    """Slides on a curved surface run in the compliant scenes: standing the object elsewhere
    (``set_placement``, as before a held-out phase) moves it in those too."""
    from haptics.worlds import CurvedWorld

    pose = Placement.random(np.random.default_rng(5))

    def curved_walk(world):
        world.reset("random", [np.random.default_rng(1)])
        rng = np.random.default_rng(0)
        return np.array([world.step(rng.integers(10, size=1)).x for _ in range(25)])

    landmarks = [np.array([3, 30])]
    built_there = curved_walk(CurvedWorld(sphere, landmarks, placement=pose))
    moved = CurvedWorld(sphere, landmarks)
    moved.set_placement(pose)
    assert np.array_equal(curved_walk(moved), built_there)
    assert (built_there.sum(axis=2) > 0).mean() > 0.3  # the walk did slide
