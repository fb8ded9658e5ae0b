"""The exploration loop: determinism, seed independence, frozen held-out, and what it learns."""

import dataclasses

import numpy as np
import pytest

from haptics.objects import draw_landmarks, parse_object
from haptics.worlds import reference_world
from learning.explore import BadConfig, ExploreConfig, explore
from learning.learners import CloneConfig, FoldConfig, MSOMConfig


def maker(spec="cuboid", hand="articulated", k=4):
    box = parse_object(spec)
    return lambda rngs: reference_world(box, hand, [draw_landmarks(box.n_locations, k, r) for r in rngs])


SMALL = ExploreConfig(steps=300, window=100, heldout_steps=100)


def test_same_seed_same_run_alone_or_in_a_batch():
    alone = explore(maker(), [5], SMALL)
    batch = explore(maker(), [3, 5], SMALL)
    for field in ("hit", "hit_top", "d_geodesic", "location", "winner", "tries"):
        np.testing.assert_array_equal(getattr(alone.online_trace, field)[0], getattr(batch.online_trace, field)[1])
        np.testing.assert_array_equal(getattr(alone.held_out_trace, field)[0], getattr(batch.held_out_trace, field)[1])
    assert alone.online[0] == batch.online[1]


def test_different_seeds_differ():
    r = explore(maker(), [1, 2], SMALL)
    assert not np.array_equal(r.online_trace.location[0], r.online_trace.location[1])


def test_every_step_executes_one_allowed_action_and_the_hit_map_counts_online_steps():
    r = explore(maker(), [0, 1], SMALL)
    assert (r.online_trace.tries >= 1).all() and (r.online_trace.tries <= 10).all()
    assert r.hit_map.sum() == 2 * SMALL.steps  # the held-out phase scores but does not count
    assert r.held_out_trace.hit.shape == (2, SMALL.heldout_steps)


def test_generator_learns_which_actions_are_possible():
    """About 40 % of uniform actions are allowed; after exploring, first tries mostly succeed."""
    r = explore(maker("cube", k=0), [0, 1], ExploreConfig(steps=3000, window=500, heldout_steps=500))
    early = (r.online_trace.tries[:, :200] == 1).mean()
    assert early < 0.6
    assert all(f.first_try_allowed > 0.75 for f in r.held_out)


def test_landmarks_everywhere_beat_chance_on_held_out():
    """With every square a landmark the input names the squares touched: the MSOM must use it."""
    r = explore(maker("cube", k=24), [0, 1, 2], ExploreConfig(steps=12_000, window=1000, heldout_steps=1000))
    held = np.array([f.p_max for f in r.held_out])
    assert held.mean() > 2 * r.chance.p_max


@pytest.mark.parametrize("bad", [{"steps": 0}, {"window": 0}, {"heldout_steps": -1}, {"top_h": 0}])
def test_bad_configs(bad):
    with pytest.raises(BadConfig):
        ExploreConfig(**bad)


class _Renamed:
    """A world whose hidden locations carry other names (a permutation ``perm``): everything an
    observer reads about locations is renamed alike; what the hands feel is untouched."""

    def __init__(self, world, perm: np.ndarray):
        self._world, self._perm = world, perm
        inverse = np.argsort(perm)
        s = world.surface
        self.surface = dataclasses.replace(
            s,
            names=tuple(s.names[i] for i in inverse),
            geodesic=s.geodesic[np.ix_(inverse, inverse)],
            orbits=[o[inverse] for o in s.orbits],
        )

    def locations(self):
        return self._perm[self._world.locations()]

    def __getattr__(self, name):
        return getattr(self._world, name)


@pytest.mark.parametrize(
    "learner", [MSOMConfig(), CloneConfig(units=100, first_fit=200), FoldConfig(units=100, first_fit=200)]
)
def test_renaming_the_hidden_locations_changes_nothing_the_learner_does(learner):
    """No learner reads the hidden state: with the locations shuffled (issue 19), every input,
    pattern and winner is the same to the bit, and so is every figure (the hit map's columns
    are renamed, P_max, D_geodesic and the ceiling are not)."""
    perm = np.random.default_rng(5).permutation(24)
    config = ExploreConfig(steps=400, window=100, heldout_steps=100, learner=learner)
    make = maker("cube", k=4)
    plain = explore(make, [0, 1], config)
    renamed = explore(lambda rngs: _Renamed(make(rngs), perm), [0, 1], config)
    for a, b in ((plain.online_trace, renamed.online_trace), (plain.held_out_trace, renamed.held_out_trace)):
        np.testing.assert_array_equal(a.winner, b.winner)
        np.testing.assert_array_equal(perm[a.location], b.location)
        np.testing.assert_array_equal(a.hit, b.hit)
        np.testing.assert_allclose(a.d_geodesic, b.d_geodesic, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(plain.hit_map[:, :, np.argsort(perm)], renamed.hit_map)
    for f, g in zip(plain.held_out, renamed.held_out, strict=True):
        assert (f.p_max, f.ceiling.p_max) == (g.p_max, g.ceiling.p_max)
