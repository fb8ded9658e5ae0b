"""The physical hand on curved surfaces (the one controller, ``TouchHands``, with a curved object's
labels): walking a sphere, the patch under the palm, a cylinder's rim."""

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
    at about 30 degrees of bend: translations and turns are possible, bendings are not. Each
    slide goes one cell along the surface (the issue's bar: within 0.2 cell) and ends with the
    palm, as its joints read it, on the sphere (pressed in or tilted by at most 1.75 mm: the
    worst of these 53 slides is 1.66 mm on the sphere as MuJoCo's sphere geom, 1.34 mm on its
    facets as a mesh geom)."""
    hands = _hands(sphere, 4)
    cell = hands.cell
    rng = np.random.default_rng(0)
    hands.place_poses([hands.pose_at(sphere.centres[p] * cell, rng.uniform(0, 6)) for p in (0, 10, 20, 30)], range(4))
    assert (hands.contacts == [1, 0]).all()
    assert hands._curved.all()  # each pad felt the sphere's pressure at its centre and lay down compliantly
    moved = felt = bends = 0
    hops = []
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
                hops.append(np.linalg.norm(hands.poses[b].pos - before[b]) / cell)
                r = np.linalg.norm(hands.poses[b].pos / cell - RADIUS) - hands.pad_half / cell
                assert abs(r - RADIUS) < 0.035  # still on the sphere
    assert bends > 20 and moved >= 0.95 * (160 - bends) and felt == moved
    assert all(abs(h - 1) < 0.2 for h in hops) and abs(np.median(hops) - 1) < 0.05


def test_restored_hands_go_on_as_the_hands_they_were_snapshot_from(sphere):
    """A checkpoint of hands on a sphere holds what they learnt by touch (the surface is
    curved): hands restored from it do what the snapshot's hands do next, to the bit."""
    hands = _hands(sphere, 2)
    hands.place_poses([hands.pose_at(sphere.centres[p] * hands.cell, 0.5) for p in (3, 17)], range(2))
    assert hands._curved.all()
    actions = np.random.default_rng(1).integers(len(act.ARTICULATED), size=(6, 2))
    saved = hands.snapshot()
    went = [[(o.allowed, o.slip, o.contacts) for o in hands.act(a)] for a in actions]
    again = _hands(sphere, 2)
    again.restore(saved)
    assert again._curved.all()
    assert [[(o.allowed, o.slip, o.contacts) for o in again.act(a)] for a in actions] == went
    np.testing.assert_array_equal(again.state, hands.state)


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


class _Forbidden:
    """Stands in for the object's geometry: any use of it fails the test."""

    def __getattr__(self, name):
        raise AssertionError(f"the controller read the object's geometry ({name})")


def test_the_controller_never_reads_the_objects_geometry(sphere, monkeypatch):
    """Once the hands are put down, every query of the mesh, its convex parts, its smoothed
    normals or trimesh's proximity raises; the observers' label of the square under the palm is
    switched off. 60 random actions of 4 hands still run, and move them."""
    import trimesh as tm

    from haptics.physics import surface

    hands = _hands(sphere, 4)
    cell = hands.cell
    rng = np.random.default_rng(5)
    hands.place_poses([hands.pose_at(sphere.centres[p] * cell, rng.uniform(0, 6)) for p in (2, 12, 22, 32)], range(4))
    hands._index = hands._rest = hands.obj = _Forbidden()
    monkeypatch.setattr(hands, "_square_at", lambda point: None)
    for name in ("nearest", "closest", "normals_at"):
        monkeypatch.setattr(surface.SurfaceIndex, name, _Forbidden.__getattr__)
    monkeypatch.setattr(surface.PadRest, "heights", _Forbidden.__getattr__)
    monkeypatch.setattr(tm.proximity, "closest_point", _Forbidden.__getattr__)
    start = [p.pos.copy() for p in hands.poses]
    for _ in range(60):
        hands.act(rng.integers(len(act.ARTICULATED), size=4))
    assert hands.stats.allowed > 60
    assert all(np.linalg.norm(p.pos - s) > cell for p, s in zip(hands.poses, start, strict=True))


def test_a_wrong_labelling_mesh_changes_no_bit_of_what_the_hand_does(sphere):
    """Two batches of hands on the same simulated sphere, one labelled by a sphere 10 % larger:
    the same actions give the same physics to the bit and feel the same; only the labels of
    the squares (for observers) may differ."""
    import trimesh as tm

    from haptics.objects.patches import PatchedMesh
    from haptics.physics.surface import SurfaceIndex

    true, wrong = _hands(sphere, 4), _hands(sphere, 4)
    larger = PatchedMesh(tm.creation.icosphere(subdivisions=4, radius=RADIUS * 1.1), "larger").smooth.copy()
    larger.apply_translation(-np.array([RADIUS * 0.1] * 3))  # the same centre
    larger.apply_scale(wrong.cell)
    wrong._index = SurfaceIndex(larger)
    cell = true.cell
    rng = np.random.default_rng(7)
    poses = [true.pose_at(sphere.centres[p] * cell, rng.uniform(0, 6)) for p in (1, 11, 21, 31)]
    true.place_poses(poses, range(4))
    wrong.place_poses(poses, range(4))
    labels = []
    for _ in range(50):
        a = rng.integers(len(act.ARTICULATED), size=4)
        here, there = true.act(a), wrong.act(a)
        felt = [(o.allowed, o.reason, o.slip, o.bent, o.contacts) for o in here]
        assert felt == [(o.allowed, o.reason, o.slip, o.bent, o.contacts) for o in there]
        assert np.array_equal(true.state, wrong.state)
        labels += [(o.location, p.location) for o, p in zip(here, there, strict=True) if o.allowed]
    assert true.stats.allowed > 50
    assert sum(x != y for x, y in labels) > len(labels) / 2  # the labels did come from the other mesh
