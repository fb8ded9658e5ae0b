"""The world's true structure (``studies.structure``): the minimal quotient against the
object's symmetry group, and localisation by the past."""

import numpy as np
import pytest

from haptics.objects import parse_object
from haptics.worlds import reference_world
from studies.structure import localisation, minimal_quotient, structure_of


def _world(name: str, hand: str, landmarks: list[int]):
    obj = parse_object(name)
    return obj, structure_of(reference_world(obj, hand, [np.array(landmarks, dtype=np.int64)]).automaton())


def _fixing(obj, landmarks: list[int]) -> int:
    """How many rotations of the box map each landmark square onto itself."""
    return sum(all(obj.location_permutation(r)[x] == x for x in landmarks) for r in obj.rotations())


@pytest.mark.parametrize(("name", "landmarks"), [("cube", []), ("cuboid", []), ("cube", [5]), ("cuboid", [0, 7])])
def test_the_palm_finger_hands_quotient_is_its_symmetry_orbits(name, landmarks):
    """The rotations that fix every landmark act freely on the hand's states (a turn that keeps
    a square keeps no heading), and nothing else makes two states feel alike: the quotient has
    one class per orbit, states / group order (24 and 4 rotations of the bare cube and cuboid)."""
    obj, world = _world(name, "articulated", landmarks)
    classes = minimal_quotient(world)
    assert len(np.unique(classes)) == world.n_states // _fixing(obj, landmarks)
    orbits = obj.symmetry_orbits(landmarks)
    for c in np.unique(classes):  # the squares of a class lie in one orbit of squares
        assert len(np.unique(orbits[world.location[classes == c]])) == 1


def test_on_a_bare_box_the_palm_alone_cannot_tell_any_two_states_apart():
    """It feels one touch bit, always on, and every action is allowed on a box: one class."""
    _, world = _world("cuboid", "unarticulated", [])
    assert len(np.unique(world.symbol)) == 1 and (world.next >= 0).all()
    classes = minimal_quotient(world)
    assert len(np.unique(classes)) == 1
    assert localisation(world, classes, [1, 4], 300, np.random.default_rng(0)) == {1: 1.0, 4: 1.0}


def test_a_longer_past_localises_more_often_and_landmarks_everywhere_localise_at_once():
    obj, world = _world("cube", "articulated", [3, 11, 17, 20])
    classes = minimal_quotient(world)
    shares = localisation(world, classes, [1, 2, 4, 8, 16], 3000, np.random.default_rng(1))
    assert all(shares[a] <= shares[b] for a, b in [(1, 2), (2, 4), (4, 8), (8, 16)]), shares
    assert shares[1] < 0.5 < shares[16]
    _, every = _world("cube", "articulated", list(range(obj.n_locations)))
    assert len(np.unique(minimal_quotient(every))) == every.n_states
    # every square a landmark: where it is now is felt; its heading follows from one step more
    assert localisation(every, minimal_quotient(every), [2], 1000, np.random.default_rng(2)) == {2: 1.0}
