"""The batched table world against the rules it was compiled from."""

import numpy as np
import pytest

from haptics.objects import parse_object
from haptics.rules import ArticulatedRules, UnarticulatedRules
from haptics.rules import actions as act
from haptics.worlds import reference_world

CUBE = parse_object("cube")


def loc_id(box, face, u, v):
    return next(loc.id for loc in box.locations if (loc.face, loc.u, loc.v) == (face, u, v))


def test_input_vectors_of_a_face_crossing_worked_by_hand():
    top_far = loc_id(CUBE, "+z", 1, 0)
    side = loc_id(CUBE, "+x", 0, 1)
    world = reference_world(CUBE, "articulated", [np.array([top_far, side])])
    world.reset("rl")
    expected = {
        # one-hot action (10) ++ bent ++ (palm, finger) ++ landmark bits, in the order given
        act.FORWARD: [0, 1, 0, 1, 0],  # palm on top_far, finger in the air
        act.BEND_FINGER: [1, 1, 1, 1, 1],  # finger bent onto side: both landmarks touched
        act.UNBEND_PALM: [0, 0, 1, 0, 1],  # palm in the air, finger on side
    }
    for a, tail in expected.items():
        p = world.step(np.array([a]))
        assert p.allowed.tolist() == [True]
        onehot = np.zeros(10)
        onehot[a] = 1
        np.testing.assert_array_equal(p.x[0], np.concatenate([onehot, tail]))
    assert world.locations().tolist() == [side]


def test_refused_action_changes_nothing_and_gives_no_input():
    world = reference_world(CUBE, "articulated", [np.array([], dtype=int)] * 2)
    world.reset("rl")
    before = world.locations()
    p = world.step(np.array([act.BEND_FINGER, act.FORWARD]))
    assert p.allowed.tolist() == [False, True]
    assert not p.x[0].any() and p.x[1].any()
    assert world.locations()[0] == before[0]


def test_inactive_hands_do_not_move():
    world = reference_world(CUBE, "articulated", [np.array([], dtype=int)] * 2)
    world.reset("rl")
    p = world.step(np.array([act.FORWARD, act.FORWARD]), active=np.array([False, True]))
    assert p.allowed.tolist() == [False, True]
    assert world.state[0] == world.table.start


@pytest.mark.parametrize(
    ("hand", "rules_cls"), [("articulated", ArticulatedRules), ("unarticulated", UnarticulatedRules)]
)
def test_a_random_walk_agrees_with_the_rules_step_by_step(hand, rules_cls):
    box = parse_object("cuboid")
    rules = rules_cls(box)
    landmarks = np.array([0, 7, 15])
    world = reference_world(box, hand, [landmarks])
    world.reset("rl")
    state = rules.start()
    rng = np.random.default_rng(3)
    n_a = len(rules.actions)
    for _ in range(500):
        a = int(rng.integers(n_a))
        p = world.step(np.array([a]))
        nxt = rules.step(state, a)
        assert bool(p.allowed[0]) == (nxt is not None)
        if nxt is None:
            continue
        state = nxt
        obs = rules.observe(state)
        bits = [obs.bent] if obs.bent is not None else []
        touched = {obs.palm_square, obs.finger_square}
        want = (
            [1.0 * (i == a) for i in range(n_a)]
            + bits
            + list(obs.contacts)
            + [1.0 * (int(lm) in touched) for lm in landmarks]
        )
        np.testing.assert_array_equal(p.x[0], want)
        assert world.locations()[0] == obs.location


def test_random_reset_is_seeded_and_covers_the_states():
    world = reference_world(CUBE, "articulated", [np.array([], dtype=int)] * 3)
    world.reset("random", [np.random.default_rng(s) for s in (1, 2, 3)])
    a = world.state.copy()
    world.reset("random", [np.random.default_rng(s) for s in (1, 2, 3)])
    np.testing.assert_array_equal(a, world.state)
    seen = set()
    rng = [np.random.default_rng(0)] * 3
    for _ in range(2000):  # 6000 draws of 192 states: P(one is missed) < 1e-11
        world.reset("random", rng)
        seen.update(world.state.tolist())
    assert len(seen) == world.table.n_states
    with pytest.raises(ValueError, match="one generator per hand"):
        world.reset("random", rng[:1])


def test_bad_landmarks_and_actions_are_refused():
    with pytest.raises(ValueError, match="distinct location ids"):
        reference_world(CUBE, "articulated", [np.array([3, 3])])
    with pytest.raises(ValueError, match="distinct location ids"):
        reference_world(CUBE, "articulated", [np.array([24])])
    with pytest.raises(ValueError, match="same number of landmarks"):
        reference_world(CUBE, "articulated", [np.array([1]), np.array([1, 2])])
    world = reference_world(CUBE, "articulated", [np.array([], dtype=int)])
    with pytest.raises(ValueError, match="action indices"):
        world.step(np.array([10]))


def test_input_size_and_surface():
    world = reference_world(CUBE, "articulated", [np.array([1, 2, 3])])
    assert world.input_size == 10 + 1 + 2 + 3
    palm_only = reference_world(CUBE, "unarticulated", [np.array([1, 2, 3])])
    assert palm_only.input_size == 6 + 1 + 3
    assert world.surface.n_locations == 24 and world.surface.geodesic.shape == (24, 24)
    assert world.goal() == loc_id(CUBE, "-z", 1, 1)
