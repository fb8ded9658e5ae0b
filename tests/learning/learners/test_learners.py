"""The sequence-learner interface, its four learners, and their typed configurations."""

from __future__ import annotations

import numpy as np
import pytest

from learning.learners import LEARNERS, as_dict, from_dict, learner_config
from learning.learners.clone import CloneConfig, CloneHMM
from learning.learners.fold import FoldConfig, FoldLearner
from learning.learners.hopfield import HopfieldConfig, HopfieldSequence
from learning.learners.msom import MergeSOM, MSOMConfig

M, EVENTS, B = 9, 4, 3


CLONE = CloneConfig(units=100, first_fit=16, iterations=3)
"""Fits at steps 16 and 32, so that the contract below sees refits."""


CONFIGS = {
    "msom": MSOMConfig(),
    "hopfield": HopfieldConfig(),
    "clone": CLONE,
    "fold": FoldConfig(units=100, first_fit=16),
}


def learner(name: str, seed: int = 0):
    rngs = [np.random.default_rng(seed + b) for b in range(B)]
    return CONFIGS[name].build(M, EVENTS, rngs)


def inputs(rng, n):
    x = np.zeros((n, B, M))
    x[np.arange(n)[:, None], np.arange(B)[None], rng.integers(EVENTS, size=(n, B))] = 1.0
    x[..., EVENTS:] = rng.random((n, B, M - EVENTS)) < 0.4
    return x


def snapshot(lr):
    return {k: np.array(v, copy=True) for k, v in lr.arrays().items()}


def same_row(before: np.ndarray, after: np.ndarray) -> bool:
    """Row equality, where a ragged array (the clone HMM's kept sequences, padded with -1 to
    the longest) may have grown for the other rows."""
    if before.shape == after.shape:
        return np.array_equal(before, after)
    cut = tuple(slice(0, n) for n in before.shape)
    rest = after.copy()
    rest[cut] = -1
    return np.array_equal(after[cut], before) and (rest == -1).all()


@pytest.mark.parametrize("name", LEARNERS)
def test_the_learner_contract(name):
    rng = np.random.default_rng(1)
    xs = inputs(rng, 60)
    a, b = learner(name), learner(name)
    assert a.pattern_size == 100 and a.batch_size == B
    assert np.allclose(a.initial_pattern().sum(axis=1), 1.0)
    for x in xs[:40]:
        pa, wa = a.step(x)
        pb, _ = b.step(x)
        assert pa.shape == (B, 100) and np.allclose(pa.sum(axis=1), 1.0) and (pa >= 0).all()
        assert np.array_equal(wa, pa.argmax(axis=1))
        assert np.array_equal(pa, pb)  # the same seeds learn the same way
    # An inactive hand's state does not move.
    before = snapshot(a)
    active = np.array([True, False, True])
    a.step(xs[40], active=active)
    after = snapshot(a)
    for k in before:
        assert same_row(before[k][1], after[k][1]), k
    # Frozen, nothing changes however long it runs.
    a.learning = False
    frozen = snapshot(a)
    for x in xs[41:]:
        a.step(x)
    for k, v in snapshot(a).items():
        if k not in ("context", "p", "belief", "pattern"):  # the running context / activity follows the input
            assert np.array_equal(v, frozen[k]), k
    # A learner loaded from another's arrays answers as it does.
    c = learner(name, seed=7)
    c.load(snapshot(a))
    c.learning = False
    a.reset_context()
    c.reset_context()
    for x in xs[:5]:
        assert np.array_equal(a.step(x)[0], c.step(x)[0])


def test_each_configuration_builds_its_learner_and_names_it():
    assert isinstance(learner("msom"), MergeSOM) and isinstance(learner("hopfield"), HopfieldSequence)
    assert isinstance(learner("clone"), CloneHMM) and isinstance(learner("fold"), FoldLearner)
    assert [learner_config(name).name for name in LEARNERS] == ["msom", "hopfield", "clone", "fold"]
    with pytest.raises(ValueError, match="unknown learner"):
        learner_config("lstm")


@pytest.mark.parametrize(
    ("name", "side", "units"),
    [("msom", None, 100), ("msom", 15, 225), ("hopfield", 6, 36), ("clone", None, 400), ("fold", None, 400)],
)
def test_a_learner_is_sized_by_its_map_side_and_survives_a_round_trip(name, side, units):
    """The paper's 10 x 10 map, a Hopfield memory of N^2 units, 20 x 20 clones by default."""
    config = learner_config(name, side)
    assert config.units == units
    assert from_dict(as_dict(config)) == config and as_dict(config)["name"] == name
    assert learner_config("msom", 10, nu=3.0).nu == 3.0


def sequences(k: int, length: int, alphabet: int, rng):
    """``k`` sequences, each opened by its own marker and then drawn from a shared alphabet."""
    m = 1 + k + alphabet
    out = []
    for s in range(k):
        xs = np.zeros((length, m))
        xs[:, 0] = 1.0  # one event
        xs[0, 1 + s] = 1.0
        xs[np.arange(1, length), 1 + k + rng.integers(alphabet, size=length - 1)] = 1.0
        out.append(xs)
    return out, m


def told_apart(lr, seqs, rng, repeats=60) -> int:
    """(sequence, position) pairs whose frozen winner is theirs alone, after training on them."""
    for _ in range(repeats):
        for s in rng.permutation(len(seqs)):
            lr.reset_context()
            for x in seqs[s]:
                lr.step(x[None])
    lr.learning = False
    owners: dict[int, set] = {}
    for s, xs in enumerate(seqs):
        lr.reset_context()
        for t, x in enumerate(xs):
            owners.setdefault(int(lr.step(x[None])[1][0]), set()).add((s, t))
    return sum(len(v) == 1 for v in owners.values())


def test_the_hopfield_learner_tells_apart_more_stored_sequences_than_the_msom():
    """Ten sequences of eight steps over three shared symbols: the same feeling at many places,
    told apart only by the way there. Same pattern size (100 units) for both."""
    hopfield = msom = 0
    for seed in range(3):
        seqs, m = sequences(10, 8, 3, np.random.default_rng(seed))
        hopfield += told_apart(HopfieldSequence(HopfieldConfig(), m, 1, [np.random.default_rng(seed)]), seqs,
                               np.random.default_rng(seed))  # fmt: skip
        msom += told_apart(MergeSOM(MSOMConfig(), m, [np.random.default_rng(seed)]), seqs, np.random.default_rng(seed))
    assert hopfield >= 2 * msom and hopfield >= 30


def test_a_new_observation_is_stored_at_once_and_retrieved_exactly():
    cfg = HopfieldConfig(units=20)
    lr = HopfieldSequence(cfg, 1 + 6, 1, [np.random.default_rng(0)])
    pattern = np.array([[1, 1, 0, 1, 0, 0, 1]], dtype=float)
    _, w = lr.step(pattern)
    assert lr.stored[0] == 1 and np.allclose(lr.E[0, w[0]].numpy(), pattern[0, 1:])
    other = np.array([[1, 0, 1, 0, 1, 1, 0]], dtype=float)
    _, w2 = lr.step(other)
    assert w2[0] != w[0] and lr.stored[0] == 2
