"""The belief over objects (learning.identify) against hand-computed cases and scipy."""

import numpy as np
import pytest
from scipy.stats import entropy

from haptics.objects import draw_landmarks, parse_object
from haptics.worlds import reference_world
from learning.identify import (
    REFUSED,
    BadIdentify,
    Identifier,
    IdentifyConfig,
    ObjectModel,
    identify,
    learn_object,
    outcome_key,
)
from learning.learners import learner_config
from learning.seeding import streams

MSOM = learner_config("msom", side=2)
BAYES = {"evidence": 1.0, "localisation": 1.0}
"""Bayes' rule on the learner's predictions alone, as the hand computations below work it out."""


def world(name="cube", hands=1, landmarks=2, seed=0):
    box = parse_object(name)
    marks = draw_landmarks(box.n_locations, landmarks, streams(seed).landmarks)
    return reference_world(box, "articulated", [marks] * hands)


def model(name, counts, outcomes, w):
    """A hand-made object model on an untrained 4-unit MSOM of the world's input size."""
    learner = MSOM.build(w.input_size, len(w.action_names), [np.random.default_rng(0)])
    return ObjectModel(name, learner.arrays(), outcomes, np.asarray(counts, dtype=np.float64))


def two_models(w):
    """Object a: action 3 refused 6 times in 8 per unit, else felt x; object b: only ever felt x."""
    A = len(w.action_names)
    felt = outcome_key(True, np.eye(w.input_size)[0])
    counts_a = np.zeros((4, A, 2))
    counts_a[:, 3] = [6.0, 2.0]
    counts_b = np.zeros((4, A, 1))
    counts_b[:, 3, 0] = 1.0
    return [model("a", counts_a, [REFUSED, felt], w), model("b", counts_b, [felt], w)], felt


def test_the_belief_is_bayes_rule_on_the_backed_off_counts():
    w = world()
    models, felt = two_models(w)
    config = IdentifyConfig(learner=MSOM, smoothing=2.0, **BAYES)
    ident = Identifier(models, config, w)
    V = 3  # refused, felt, and any other
    # object a: unit prior (C[a] + 1/V) / (N[a] + 1) over 4 units' counts 24 and 8
    prior_a = (np.array([24.0, 8.0, 0.0]) + 1 / V) / (32 + 1)
    p_a = (np.array([6.0, 2.0, 0.0]) + 2 * prior_a) / (8 + 2)
    prior_b = (np.array([0.0, 4.0, 0.0]) + 1 / V) / (4 + 1)
    p_b = (np.array([0.0, 1.0, 0.0]) + 2 * prior_b) / (1 + 2)
    vocab = ident.vocabulary
    assert ident.other == 2 and set(vocab) == {REFUSED, felt}
    order = [vocab[REFUSED], vocab[felt], 2]
    np.testing.assert_allclose(ident.predictions()[:, 0, 3][:, order], [p_a, p_b])
    # a refused try of action 3: belief ∝ 1/2 * p(refused)
    ident.update(np.array([3]), np.array([False]), np.zeros((1, w.input_size)), np.array([True]))
    expected = np.array([p_a[0], p_b[0]]) / (p_a[0] + p_b[0])
    np.testing.assert_allclose(ident.belief[0], expected)
    # the mutual information of object and outcome, by scipy's entropies
    q = ident.predictions()[:, 0, 3]
    mix = expected @ q
    mi = entropy(mix) - expected @ np.array([entropy(r) for r in q])
    assert ident.information()[0, 3] == pytest.approx(mi)


def test_evidence_weighs_each_try():
    """Hand-computed: with evidence tau the log-belief moves by tau log q per try, q as with tau 1."""
    w = world()
    models, _ = two_models(w)
    plain = Identifier(models, IdentifyConfig(learner=MSOM, **BAYES), w)
    tempered = Identifier(models, IdentifyConfig(learner=MSOM, evidence=0.5, localisation=1.0), w)
    np.testing.assert_allclose(tempered.predictions(), plain.predictions())
    q = plain.predictions()[:, 0, 3, plain.vocabulary[REFUSED]]
    for _ in range(3):  # three refused tries of action 3 (refused tries leave the patterns alone)
        for ident in (plain, tempered):
            ident.update(np.array([3]), np.array([False]), np.zeros((1, w.input_size)), np.array([True]))
    np.testing.assert_allclose(plain.belief[0], q**3 / (q**3).sum())
    np.testing.assert_allclose(tempered.belief[0], q**1.5 / (q**1.5).sum())
    for bad in (0.0, 1.5):
        with pytest.raises(BadIdentify, match="evidence"):
            IdentifyConfig(evidence=bad)


def test_localisation_weighs_the_learners_prediction_against_the_objects_frequencies():
    """Hand-computed: with localisation lambda, a try's log-likelihood under each model is lambda
    log P(o | pattern, a) + (1 - lambda) log P(o | a), P(o | a) the object's outcome frequencies
    (the prior of the Bayes test above); the active policy's predictions are their normalised pool."""
    w = world()
    models, felt = two_models(w)
    V = 3
    frequencies = np.array([(np.array([24.0, 8.0, 0.0]) + 1 / V) / 33, (np.array([0.0, 4.0, 0.0]) + 1 / V) / 5])
    learner = Identifier(models, IdentifyConfig(learner=MSOM, **BAYES), w).predictions()[:, 0, 3]
    for lam in (0.0, 0.5):
        ident = Identifier(models, IdentifyConfig(learner=MSOM, evidence=1.0, localisation=lam), w)
        order = [ident.vocabulary[REFUSED], ident.vocabulary[felt], 2]
        pool = learner[:, order] ** lam * frequencies ** (1 - lam)
        np.testing.assert_allclose(ident.predictions()[:, 0, 3][:, order], pool / pool.sum(axis=1, keepdims=True))
        ident.update(np.array([3]), np.array([False]), np.zeros((1, w.input_size)), np.array([True]))
        np.testing.assert_allclose(ident.belief[0], pool[:, 0] / pool[:, 0].sum())
    for bad in (-0.1, 1.5):
        with pytest.raises(BadIdentify, match="localisation"):
            IdentifyConfig(localisation=bad)


def test_models_of_another_hand_or_size_are_refused():
    w = world()
    ident_config = IdentifyConfig(learner=MSOM)
    bad = model("a", np.zeros((4, 3, 1)), [REFUSED], w)
    with pytest.raises(BadIdentify, match="3 actions"):
        Identifier([bad], ident_config, w)
    with pytest.raises(BadIdentify, match="at least one"):
        Identifier([], ident_config, w)
    with pytest.raises(BadIdentify, match="policy"):
        IdentifyConfig(policy="clever")


def test_a_model_survives_its_arrays():
    w = world("1x1x1")
    config = IdentifyConfig(learner=MSOM, explore_steps=50, calibration_steps=200)
    m = learn_object("1x1x1", w, 0, config)
    back = ObjectModel.from_arrays("1x1x1", m.arrays())
    assert back.outcomes == m.outcomes
    np.testing.assert_array_equal(back.counts, m.counts)
    for k, v in m.learner_arrays.items():
        np.testing.assert_array_equal(back.learner_arrays[k], v)
    # the counts are the calibration walk's: one unit of activity per try
    assert m.counts.sum() == pytest.approx(200)


def test_a_small_box_and_a_large_one_are_told_apart_and_the_same_seeds_give_the_same_trials():
    config = IdentifyConfig(learner=learner_config("clone", side=6), explore_steps=400, calibration_steps=3000)
    names = ("1x1x1", "3x3x3")
    models = [learn_object(n, world(n, seed=i), i, config) for i, n in enumerate(names)]
    right = 0
    for i, n in enumerate(names):
        w = world(n, hands=8, seed=i)
        ident = Identifier(models, config, w)
        trials = identify(w, ident, [np.random.default_rng([s, i]) for s in range(8)])
        right += int((trials.answer == i).sum())
        again = identify(w, Identifier(models, config, w), [np.random.default_rng([s, i]) for s in range(8)])
        np.testing.assert_array_equal(trials.belief, again.belief)
        assert trials.belief.shape == (8, config.max_steps + 1, 2)
        np.testing.assert_allclose(trials.belief.sum(axis=2), 1.0)
    assert right >= 15  # of 16; chance is 8


def test_where_every_square_is_a_landmark_the_answered_model_knows_where_the_hand_is():
    clone = learner_config("clone", side=6, first_fit=150)  # fits at 150 and 300 steps
    config = IdentifyConfig(learner=clone, explore_steps=300, calibration_steps=2000)
    models = [learn_object(n, world(n, landmarks=6, seed=i), i, config) for i, n in enumerate(("1x1x1", "2x1x1"))]
    assert models[0].hit_map.shape == (36, 6) and models[0].hit_map.sum() > 0
    w = world("1x1x1", hands=10, landmarks=6)
    trials = identify(w, Identifier(models, config, w), [np.random.default_rng([s, 0]) for s in range(10)])
    right = trials.answer == 0
    assert right.sum() >= 9
    # each square felt as its own landmark: the hand is placed at three times chance (1/6) or more
    # (36 clones for the box's 72 hand states: some share; 0.8 here)
    assert np.nanmean(trials.place[right]) >= 3 / 6


def test_the_calibration_walk_puts_the_hand_down_afresh_as_often_as_trials_do():
    from learning.identify import calibrate

    w = world("cuboid")
    starts = []
    reset = w.reset
    tries = [0]
    step = w.step

    def counted_step(*args, **kwargs):
        tries[0] += 1
        return step(*args, **kwargs)

    def noted_reset(*args, **kwargs):
        starts.append(tries[0])
        return reset(*args, **kwargs)

    w.reset, w.step = noted_reset, counted_step
    learner = MSOM.build(w.input_size, len(w.action_names), [np.random.default_rng(0)])
    model = calibrate("cuboid", learner.arrays(), w, 0, IdentifyConfig(learner=MSOM, calibration_steps=1000))
    # the first start, then one every 300 tries (no dead end on a bare cuboid)
    assert starts == [0, 300, 600, 900] and model.counts.sum() == pytest.approx(1000)
    starts.clear()
    tries[0] = 0
    calibrate(
        "cuboid", learner.arrays(), w, 0, IdentifyConfig(learner=MSOM, calibration_steps=1000, calibration_restart=0)
    )
    assert starts == [0]


def test_a_lifted_hand_is_put_down_elsewhere_every_k_tries_and_keeps_its_belief():
    w = world("cuboid", hands=3)  # no dead end on a bare cuboid: every fresh start is a lift
    models, _ = two_models(w)
    config = IdentifyConfig(learner=MSOM, threshold=1.0, max_steps=130, lift_every=40)
    ident = Identifier(models, config, w)
    tries, starts, kept = [0], [], []
    reset, step, lost = w.reset, w.step, ident.lost

    def counted_step(*args, **kwargs):
        tries[0] += 1
        return step(*args, **kwargs)

    def noted_reset(*args, rows=None, **kwargs):
        starts.append((tries[0], None if rows is None else rows.tolist()))
        kept.append(ident.log_belief.copy())
        return reset(*args, rows=rows, **kwargs)

    def noted_lost(rows):
        np.testing.assert_array_equal(ident.log_belief, kept[-1])  # the belief over objects stays
        return lost(rows)

    class Watch:
        hand, tried = 1, []

        def identify_step(self, step, belief, tried):
            self.tried.append(tried)

    w.reset, w.step, ident.lost = noted_reset, counted_step, noted_lost
    trials = identify(w, ident, [np.random.default_rng([s, 0]) for s in range(3)], Watch())
    said = [t for t, what in enumerate(Watch.tried) if what.startswith("put down elsewhere, then ")]
    assert said == [40, 80, 120] and len(Watch.tried) == 130  # what a recording shows of the watched hand
    # the first start (all hands), then all three together every 40 tries (steps of the batch)
    assert starts == [(0, None), (40, [True] * 3), (80, [True] * 3), (120, [True] * 3)]
    assert trials.placements.tolist() == [3, 3, 3] and (trials.decided == 130).all()
    assert np.abs(kept[1]).max() > 0  # object a refuses action 3 now and then, b never: evidence
    # without lifts the walk starts once
    again = identify(
        w,
        Identifier(models, IdentifyConfig(learner=MSOM, threshold=1.0, max_steps=130, lift_every=0), w),
        [np.random.default_rng([s, 0]) for s in range(3)],
    )
    assert again.placements.tolist() == [0, 0, 0]
    with pytest.raises(BadIdentify, match="lift_every=-1"):
        IdentifyConfig(lift_every=-1)
