"""The physical world behind the World interface: the learner cannot tell it from the rules."""

import numpy as np
import pytest

from haptics.objects import draw_landmarks, parse_object
from haptics.worlds import MuJoCoWorld, reference_world
from learning.explore import ExploreConfig, explore

pytestmark = pytest.mark.mujoco

CUBOID = parse_object("cuboid")


@pytest.mark.parametrize(("hand", "steps"), [("articulated", 400), ("unarticulated", 150)])
def test_percepts_match_the_reference_world_step_by_step(hand, steps):
    """The palm-only hand: its slip events, its one touch bit and the landmarks, as the rules have them."""
    landmarks = [draw_landmarks(22, 6, np.random.default_rng(s)) for s in range(2)]
    ref, phy = reference_world(CUBOID, hand, landmarks), MuJoCoWorld(CUBOID, landmarks, hand=hand)
    assert ref.input_size == phy.input_size
    for w in (ref, phy):
        w.reset("random", [np.random.default_rng(7), np.random.default_rng(8)])
    rng = np.random.default_rng(0)
    for _ in range(steps):
        a = rng.integers(len(ref.action_names), size=2)
        p, q = ref.step(a), phy.step(a)
        np.testing.assert_array_equal(p.allowed, q.allowed)
        np.testing.assert_array_equal(p.x, q.x)
        np.testing.assert_array_equal(ref.locations(), phy.locations())


def test_exploration_on_physics_equals_exploration_on_the_rules_for_the_same_seeds():
    cfg = ExploreConfig(steps=250, window=100, heldout_steps=50)

    def maker(cls):
        return lambda rngs: cls([draw_landmarks(22, 4, r) for r in rngs])

    ref = explore(maker(lambda lm: reference_world(CUBOID, "articulated", lm)), [0, 1], cfg)
    phy = explore(maker(lambda lm: MuJoCoWorld(CUBOID, lm)), [0, 1], cfg)
    for field in ("location", "winner", "tries", "hit", "d_geodesic"):
        np.testing.assert_array_equal(getattr(ref.online_trace, field), getattr(phy.online_trace, field))
        np.testing.assert_array_equal(getattr(ref.held_out_trace, field), getattr(phy.held_out_trace, field))


def test_rl_start_and_goal():
    world = MuJoCoWorld(parse_object("cube"), [np.array([], dtype=int)])
    world.reset("rl")
    ref = reference_world(parse_object("cube"), "articulated", [np.array([], dtype=int)])
    ref.reset("rl")
    assert world.locations().tolist() == ref.locations().tolist()
    assert world.goal() == ref.goal()
    with pytest.raises(ValueError, match="one generator per hand"):
        world.reset("random", [])
