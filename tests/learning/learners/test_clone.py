"""The clone-structured HMM learner: its EM, Viterbi path, filter and clone naming against
brute force and hand-computed answers, and its localisation against the Hopfield learner."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from haptics.worlds import WorldFactory, WorldSpec
from learning.explore import ExploreConfig, explore
from learning.learners import MSOMConfig
from learning.learners.clone import CloneConfig, CloneHMM, allocate, fit, name_clones, viterbi

EVENTS, BITS = 3, 2


def random_inputs(rng, n):
    """x(t) rows: a one-hot event among EVENTS, then BITS observation bits."""
    x = np.zeros((n, EVENTS + BITS))
    x[np.arange(n), rng.integers(EVENTS, size=n)] = 1.0
    x[:, EVENTS:] = rng.random((n, BITS)) < 0.5
    return x


def test_with_one_clone_per_feeling_em_gives_the_counted_transition_table():
    rng = np.random.default_rng(0)
    a, s = rng.integers(3, size=400), rng.integers(4, size=400)
    config = CloneConfig(units=4, reserve=0.0, iterations=5, pseudo=1e-3)
    model = fit(a, s, 4, 2, config, np.random.default_rng(1))
    assert list(model.start) == [0, 1, 2, 3, 4]
    counts = np.zeros((3, 4, 4))
    np.add.at(counts, (a[1:], s[:-1], s[1:]), 1.0)
    expected = np.where(counts > 0, counts + config.pseudo, 0.0)
    expected /= expected.sum(axis=2, keepdims=True)
    assert np.allclose(model.T[:3], np.nan_to_num(expected), atol=1e-12)
    assert np.allclose(model.prior, np.bincount(s, minlength=4))


def small_model(seed=0, steps=60):
    rng = np.random.default_rng(seed)
    a, s = rng.integers(2, size=steps), rng.integers(2, size=steps)
    return a, s, fit(a, s, 2, 2, CloneConfig(units=6, reserve=0.0, iterations=4), np.random.default_rng(seed))


def path_probabilities(model, a, s):
    """Every clone path of a short sequence and its probability (brute force)."""
    options = [range(model.start[q], model.start[q + 1]) for q in s]
    first = model.clones(s[0])
    paths, probs = [], []
    for path in itertools.product(*options):
        p = 1.0 / (first.stop - first.start)
        for t in range(1, len(s)):
            p *= model.T[a[t], path[t - 1], path[t]]
        paths.append(path)
        probs.append(p)
    return paths, np.array(probs)


def test_an_em_sweep_is_the_brute_force_expected_count_update():
    rng = np.random.default_rng(6)
    a, s = rng.integers(2, size=7), rng.integers(2, size=7)
    config = CloneConfig(units=6, reserve=0.0, iterations=1, pseudo=1e-3)
    before = fit(a, s, 2, 2, config, np.random.default_rng(7))
    after = fit(a, s, 2, 2, dataclasses.replace(config, iterations=2), np.random.default_rng(7))
    paths, probs = path_probabilities(before, a, s)
    posterior = probs / probs.sum()
    counts = np.zeros_like(before.T)
    for path, w in zip(paths, posterior, strict=True):
        for t in range(1, len(s)):
            counts[a[t], path[t - 1], path[t]] += w
    for e, p, q in {(a[t], s[t - 1], s[t]) for t in range(1, len(s))}:  # once per observed block
        counts[e, before.clones(p), before.clones(q)] += config.pseudo
    rows = counts.sum(axis=2, keepdims=True)
    expected = np.divide(counts, rows, out=np.zeros_like(counts), where=rows > 0)
    assert np.allclose(after.T, expected, atol=1e-12)


def test_blocked_expected_counts_equal_the_stepwise_sums():
    rng = np.random.default_rng(8)
    a, s = rng.integers(3, size=500), rng.integers(4, size=500)
    config = CloneConfig(units=24, reserve=0.0, iterations=3)
    blocked = fit(a, s, 4, 2, config, np.random.default_rng(9))
    stepwise = fit(a, s, 4, 2, config, np.random.default_rng(9), stepwise=True)
    assert np.allclose(blocked.T, stepwise.T, atol=1e-12)
    assert np.allclose(blocked.prior, stepwise.prior)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_viterbi_path_is_the_most_probable_clone_path(seed):
    a, s, model = small_model(seed)
    a, s = a[:7], s[:7]
    paths, probs = path_probabilities(model, a, s)
    assert tuple(viterbi(model, a, s)) == paths[int(np.argmax(probs))]


def test_the_pattern_is_the_filtered_posterior_over_clones():
    rng = np.random.default_rng(3)
    xs = random_inputs(rng, 48)
    hmm = CloneHMM(CloneConfig(units=8, first_fit=24, iterations=4), EVENTS + BITS, EVENTS, [rng])
    for x in xs:
        hmm.step(x[None])
    assert hmm.fits[0] == 2  # at 24 and 48 steps
    hmm.learning = False
    hmm.reset_context()
    window = xs[20:26]
    for x in window:
        pattern, winner = hmm.step(x[None])
    model = hmm.models[0]
    key = {k: i for k, i in hmm.symbols[0].items()}
    s = np.array([key[tuple(int(v) for v in x[EVENTS:] > 0.5)] for x in window])
    a = window[:, :EVENTS].argmax(axis=1)
    # Brute force, starting from the clones' occupancy (the filter's belief with no way known).
    first = model.clones(s[0])
    paths, probs = path_probabilities(model, a, s)
    probs = probs * np.array([model.prior[p[0]] for p in paths]) * (first.stop - first.start)
    last = np.zeros(len(model.prior))
    np.add.at(last, [p[-1] for p in paths], probs)
    expected = np.zeros(8)
    expected[model.unit] = last / last.sum()
    assert np.allclose(pattern[0], expected, atol=1e-12)
    assert winner[0] == expected.argmax()


def test_clones_are_named_after_the_units_they_agree_with_most():
    rng = np.random.default_rng(4)
    clones, winners = rng.integers(3, size=200), rng.integers(4, size=200)
    unit = name_clones(clones, winners, 3, 4)
    assert len(set(unit.tolist())) == 3
    agreement = lambda u: sum(int(u[c] == w) for c, w in zip(clones, winners, strict=True))  # noqa: E731
    best = max(itertools.permutations(range(4), 3), key=agreement)
    assert agreement(unit) == agreement(best)


def test_clones_are_shared_out_by_how_often_each_feeling_comes():
    n = allocate(np.array([600.0, 300.0, 100.0, 1.0]), units=100, reserve=0.1)
    assert n.sum() == 90 and n.min() >= 1
    assert n[0] > n[1] > n[2] >= n[3]
    with pytest.raises(ValueError, match="distinct feelings"):
        allocate(np.ones(5), units=4, reserve=0.0)
    with pytest.raises(ValueError, match="reserve"):
        CloneConfig(reserve=1.0)


def test_a_checkpoint_of_another_size_is_refused():
    rng = np.random.default_rng(5)
    a = CloneHMM(CloneConfig(units=8, first_fit=16, iterations=2), EVENTS + BITS, EVENTS, [rng])
    for x in random_inputs(rng, 20):
        a.step(x[None])
    b = CloneHMM(CloneConfig(units=9, first_fit=16, iterations=2), EVENTS + BITS, EVENTS, [rng])
    with pytest.raises(ValueError, match="clone 'T' has shape"):
        b.load(a.arrays())


def held_out_p_max(learner: str, seeds, landmarks=4, steps=2_000, heldout=500) -> np.ndarray:
    model = CloneConfig(units=400, first_fit=500) if learner == "clone" else MSOMConfig()
    config = ExploreConfig(steps=steps, heldout_steps=heldout, window=heldout, learner=model)
    result = explore(WorldFactory(WorldSpec(landmarks=landmarks)), seeds, config)
    return np.array([f.p_max for f in result.held_out])


def test_on_the_cube_the_clone_hmm_localises_where_the_msom_cannot():
    """Cube, 4 landmarks, 2000 steps: by the ground truth of the reference world, the clone HMM
    (400 clones) names the hand's square held out several times more often than chance (1/24)
    and than the paper's MSOM."""
    seeds = [0, 1]
    clone, msom = held_out_p_max("clone", seeds), held_out_p_max("msom", seeds)
    assert clone.mean() > 4 / 24
    assert clone.mean() > 2 * msom.mean()
