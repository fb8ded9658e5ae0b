"""The Merge SOM against hand computation and against a plain SOM."""

import math

import numpy as np
import pytest

from learning.learners.msom import MergeSOM, MSOMConfig


def tiny_map(**overrides) -> MergeSOM:
    """A 2x2 map on 2-d inputs with weights set by hand (grid: unit 0 (0,0), 1 (0,1), 2 (1,0), 3 (1,1))."""
    cfg = MSOMConfig(
        side=2, zeta=0.5, iota=0.5, nu=1.0, lr_start=0.1, lr_end=0.1, sigma_start=1.0, sigma_end=1.0, **overrides
    )
    som = MergeSOM(cfg, 2, [np.random.default_rng(0)])
    som.w[0] = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]
    return som


def test_two_steps_worked_by_hand():
    som = tiny_map()
    # Step 1, x = (1, 0), context 0, all c_i = 0: d = 0.5 |x - w_i|^2 = (0.5, 0, 1, 0.5).
    pattern, winner = som.step(np.array([[1.0, 0.0]]))
    a = np.exp(-np.array([0.5, 0.0, 1.0, 0.5]))
    np.testing.assert_allclose(pattern[0], a / a.sum())
    assert winner[0] == 1
    # Neighbourhood about unit 1 with sigma 1: grid distances^2 (1, 0, 2, 1).
    h = np.exp(-np.array([1.0, 0.0, 2.0, 1.0]) / 2)
    w1 = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    w1 = w1 + 0.1 * h[:, None] * (np.array([1.0, 0.0]) - w1)
    np.testing.assert_allclose(som.w[0], w1)
    np.testing.assert_allclose(som.c[0], 0.0)  # c_i moved towards a zero context
    # The next context merges the winner's weights before learning: 0.5 (1, 0) + 0.5 (0, 0).
    np.testing.assert_allclose(som.context[0], [0.5, 0.0])

    # Step 2, x = (0, 1): d_i = 0.5 |x - w_i|^2 + 0.5 |(0.5, 0) - 0|^2.
    pattern, winner = som.step(np.array([[0.0, 1.0]]))
    d = 0.5 * ((np.array([0.0, 1.0]) - w1) ** 2).sum(1) + 0.5 * 0.25
    np.testing.assert_allclose(pattern[0], np.exp(-d) / np.exp(-d).sum())
    assert winner[0] == 2
    h2 = np.exp(-np.array([1.0, 2.0, 0.0, 1.0]) / 2)
    np.testing.assert_allclose(som.c[0], 0.1 * h2[:, None] * np.array([0.5, 0.0]))
    np.testing.assert_allclose(som.context[0], 0.5 * w1[2])


def test_schedule_decays_exponentially_then_holds():
    cfg = MSOMConfig(side=10, lr_start=0.1, lr_end=0.01, sigma_end=0.5, decay_steps=100)
    lr, sigma = cfg.schedule(np.array([0, 50, 100, 1000]))
    np.testing.assert_allclose(lr, [0.1, 0.1 * math.sqrt(0.1), 0.01, 0.01])
    np.testing.assert_allclose(sigma, [5.0, 5.0 * math.sqrt(0.1), 0.5, 0.5])


class PlainSOM:
    """A textbook Kohonen SOM, unit by unit: winner = nearest weight, Gaussian neighbourhood."""

    def __init__(self, w, side, cfg):
        self.w, self.side, self.cfg, self.t = w.copy(), side, cfg, 0

    def step(self, x):
        dist = [sum((x[k] - wi[k]) ** 2 for k in range(len(x))) for wi in self.w]
        win = int(np.argmin(dist))
        lr, sigma = (float(v[0]) for v in self.cfg.schedule(np.array([self.t])))
        wr, wc = divmod(win, self.side)
        for i in range(len(self.w)):
            r, c = divmod(i, self.side)
            h = math.exp(-((r - wr) ** 2 + (c - wc) ** 2) / (2 * sigma**2))
            self.w[i] = self.w[i] + lr * h * (x - self.w[i])
        self.t += 1
        return win


@pytest.mark.parametrize("iota", [0.0, 0.5, 1.0])
def test_zeta_zero_is_a_plain_som(iota):
    cfg = MSOMConfig(side=4, zeta=0.0, iota=iota, decay_steps=50)
    som = MergeSOM(cfg, 5, [np.random.default_rng(1)])
    plain = PlainSOM(som.w[0], 4, cfg)
    rng = np.random.default_rng(2)
    for _ in range(120):
        x = (rng.random(5) < 0.4).astype(float)
        _, winner = som.step(x[None])
        assert winner[0] == plain.step(x)
    np.testing.assert_allclose(som.w[0], plain.w, atol=1e-12)


def test_frozen_map_does_not_learn_and_inactive_rows_keep_their_state():
    cfg = MSOMConfig(side=3)
    som = MergeSOM(cfg, 4, [np.random.default_rng(s) for s in (0, 1)])
    w0 = som.w.copy()
    som.learning = False
    som.step(np.ones((2, 4)))
    np.testing.assert_array_equal(som.w, w0)
    som.learning = True
    ctx = som.context.copy()
    som.step(np.ones((2, 4)), active=np.array([True, False]))
    assert not np.array_equal(som.w[0], w0[0])
    np.testing.assert_array_equal(som.w[1], w0[1])
    np.testing.assert_array_equal(som.context[1], ctx[1])
    assert som.t.tolist() == [1, 0]


def test_initial_weights_are_uniform_in_the_unit_interval_and_contexts_zero():
    som = MergeSOM(MSOMConfig(), 13, [np.random.default_rng(0)])
    assert som.w.min() >= 0 and som.w.max() <= 1 and abs(som.w.mean() - 0.5) < 0.02
    assert not som.c.any()
    np.testing.assert_allclose(som.initial_pattern().sum(axis=1), 1.0)


def test_pattern_is_a_distribution_even_far_from_every_unit():
    som = MergeSOM(MSOMConfig(nu=1000.0), 3, [np.random.default_rng(0)])
    pattern, _ = som.step(np.full((1, 3), 50.0))
    assert np.isfinite(pattern).all()
    np.testing.assert_allclose(pattern.sum(), 1.0)


@pytest.mark.parametrize("bad", [{"zeta": 1.5}, {"nu": 0.0}, {"side": 0}, {"decay_steps": 0}, {"lr_start": -1.0}])
def test_bad_configuration_names_the_field(bad):
    (name,) = bad
    with pytest.raises(ValueError, match=name):
        MSOMConfig(**bad)
