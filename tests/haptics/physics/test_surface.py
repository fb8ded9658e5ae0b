"""The physical hand on curved surfaces: walking a sphere, the patch under the palm, a cylinder's rim."""

import numpy as np
import pytest

from haptics.physics.surface import SurfaceHands
from haptics.rules import actions as act

pytestmark = pytest.mark.mujoco
RADIUS = 2.0  # cells: the sphere of tests/haptics/conftest.py


def _hands(obj, n=1):
    return SurfaceHands(obj, [[] for _ in range(n)])


def test_the_hand_walks_a_sphere_feeling_each_move_and_cannot_bend(sphere):
    """On a sphere of radius 2 cells a straight finger hangs in the air and meets the surface
    at about 30 degrees of bend: translations and turns are possible, bendings are not."""
    hands = _hands(sphere, 4)
    cell = hands.cell
    rng = np.random.default_rng(0)
    hands.place_poses([hands.pose_at(sphere.centres[p] * cell, rng.uniform(0, 6)) for p in (0, 10, 20, 30)], range(4))
    assert (hands.contacts == [1, 0]).all()
    moved = felt = bends = 0
    for _ in range(40):
        a = rng.integers(len(act.ARTICULATED), size=4)
        before = [p.pos.copy() for p in hands.poses]
        for b, out in enumerate(hands.act(a)):
            if a[b] in (act.BEND_FINGER, act.BEND_PALM, act.UNBEND_FINGER, act.UNBEND_PALM):
                bends += 1
                assert not out.allowed
                continue
            moved += out.allowed
            felt += out.slip == a[b]
            if out.allowed and a[b] in (act.FORWARD, act.BACK, act.LEFT, act.RIGHT):
                hop = np.linalg.norm(hands.poses[b].pos - before[b]) / cell
                assert 0.95 < hop < 1.05
                r = np.linalg.norm(hands.poses[b].pos / cell - RADIUS) - hands.pad_half / cell
                assert abs(r - RADIUS) < 0.01  # still on the sphere
    assert bends > 20 and moved >= 0.95 * (160 - bends) and felt == moved


def test_the_location_is_the_patch_under_the_palm(sphere):
    """The patch the palm touches: the one under its centre, or (about one move in ten) a
    neighbour, since the flat pad touches the faceted sphere at a vertex of its hull, up to half
    an edge from the centre."""
    hands = _hands(sphere, 1)
    cell = hands.cell
    hands.place_poses([hands.pose_at(sphere.centres[7] * cell, 0.3)], [0])
    under = 0
    for a in [act.FORWARD, act.LEFT, act.FORWARD, act.ROTATE_CW, act.FORWARD, act.BACK]:
        (out,) = hands.act(np.array([a]))
        assert out.allowed
        site = sphere.patch_at(hands.poses[0].pos / cell)  # the patch below the palm's centre
        assert out.location == site or out.location in sphere.neighbours(site)
        under += out.location == site
    assert under >= 3


def test_at_a_cylinder_rim_the_finger_bends_over_the_edge(cylinder):
    """The rim is a right-angled edge: as on a box, a finger past it bends down onto the side."""
    hands = _hands(cylinder, 1)
    cell = hands.cell
    top = np.array([1.5 + 1.0, 1.5, 3.0]) * cell  # half a cell in from the rim (x = 3), heading +x
    hands.place_poses([hands.pose_at(top, 0.0)], [0])
    assert tuple(hands.contacts[0]) == (1, 0)
    (out,) = hands.act(np.array([act.BEND_FINGER]))
    assert out.allowed and out.bent == 1 and out.contacts == (1, 1) and out.slip == act.BEND_FINGER
    (out,) = hands.act(np.array([act.UNBEND_FINGER]))
    assert out.allowed and out.bent == 0 and out.contacts == (1, 0) and out.slip == act.UNBEND_FINGER
    (out,) = hands.act(np.array([act.FORWARD]))  # the palm would leave the top: nothing holds the hand
    assert not out.allowed
