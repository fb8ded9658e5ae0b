"""The sequence-learner interface, its two learners, and what changes with the object's pose."""

from __future__ import annotations

import numpy as np
import pytest

from haptics.box import Box
from haptics.mujoco_world import WORLD_CELLS, MuJoCoWorld
from haptics.physics import Placement
from learning.clone import CloneConfig, CloneHMM
from learning.hopfield import HopfieldConfig, HopfieldSequence
from learning.learner import LEARNERS, make_learner
from learning.msom import MergeSOM, MSOMConfig

M, EVENTS, B = 9, 4, 3


CLONE = CloneConfig(units=100, first_fit=16, iterations=3)
"""Fits at steps 16 and 32, so that the contract below sees refits."""


def learner(name: str, seed: int = 0):
    rngs = [np.random.default_rng(seed + b) for b in range(B)]
    return make_learner(name, MSOMConfig(), HopfieldConfig(), M, EVENTS, rngs, CLONE)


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


def test_the_msom_is_the_paper_learner():
    assert isinstance(learner("msom"), MergeSOM) and isinstance(learner("hopfield"), HopfieldSequence)
    assert isinstance(learner("clone"), CloneHMM)
    with pytest.raises(ValueError, match="unknown learner"):
        make_learner("lstm", MSOMConfig(), HopfieldConfig(), M, EVENTS, [np.random.default_rng(0)])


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


# -- pose invariance -----------------------------------------------------------------------------


def walk(placement, frame="object", steps=60):
    world = MuJoCoWorld(Box((2, 2, 2)), [np.array([1, 5, 9, 20])] * 2, placement=placement, frame=frame)
    world.reset("random", [np.random.default_rng(i) for i in range(2)])
    rng = np.random.default_rng(0)
    xs, locations = [], []
    for _ in range(steps):
        p = world.step(rng.integers(10, size=2))
        xs.append(p.x)
        locations.append(world.locations())
    return np.array(xs), np.array(locations)


def test_what_the_hand_feels_does_not_depend_on_where_the_object_stands():
    """Slip is measured relative to the hand and the object: moving and turning the object
    changes no percept and no location (MODEL.md section 8; the paper's object-centred claim)."""
    x0, loc0 = walk(None)
    x1, loc1 = walk(Placement.random(np.random.default_rng(5)))
    assert np.array_equal(x0, x1) and np.array_equal(loc0, loc1)
    assert (x0.sum(axis=2) > 0).mean() > 0.3  # the walk did move


def test_a_world_frame_input_changes_with_the_pose():
    x0, _ = walk(None, frame="world")
    x1, _ = walk(Placement.random(np.random.default_rng(5)), frame="world")
    felt = x0.shape[2] - 3 * WORLD_CELLS
    assert np.array_equal(x0[..., :felt], x1[..., :felt])
    moved = x0[..., :felt].sum(axis=2) > 0
    assert (x0[..., felt:][moved] != x1[..., felt:][moved]).any(axis=1).mean() > 0.9
    assert np.allclose(x0[..., felt:][moved].sum(axis=1), 3)  # one cell per axis


def test_a_pose_is_parsed_or_refused():
    p = Placement.parse("0.1,0,0,0,0,90")
    assert np.allclose(p.pos, [0.1, 0, 0]) and np.allclose(p.rot @ [1, 0, 0], [0, 1, 0])
    for bad in ("1,2,3", "a,b,c,d,e,f", "0,0,0,0,0,nan"):
        with pytest.raises(ValueError, match="X,Y,Z,RX,RY,RZ"):
            Placement.parse(bad)


def cli(*args):
    import json
    import os
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", "haptics.cli", *args],
        capture_output=True,
        text=True,
        env={**os.environ, "MUJOCO_GL": "disable"},
    )
    return r, (json.loads(r.stdout) if r.returncode == 0 and "--json" in args else None)


def test_explore_takes_the_learner_and_says_which():
    r, summary = cli("explore", "--learner", "hopfield", "--map-side", "6", "--steps", "60", "--heldout-steps", "20",
                     "--window", "20", "--landmarks", "4", "--json", "--quiet")  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert summary["learner"] == "hopfield" and summary["mode"] == "improved"
    assert summary["config"]["hopfield"]["units"] == 36
    r, summary = cli("explore", "--learner", "clone", "--map-side", "10", "--steps", "60", "--heldout-steps", "20",
                     "--window", "20", "--landmarks", "4", "--json", "--quiet")  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert summary["learner"] == "clone" and summary["mode"] == "improved"
    assert summary["config"]["clone"]["units"] == 100


def test_a_held_out_phase_elsewhere_scores_as_at_home():
    """Train with the object at one random pose; held out at the same pose or at another,
    the per-seed figures are the same: the percepts are (the test above), so is the score."""
    common = ["explore", "--world", "mujoco", "--seeds", "2", "--steps", "80", "--heldout-steps", "40",
              "--window", "40", "--landmarks", "12", "--object-pose", "random", "--json", "--quiet"]  # fmt: skip
    (_, home), (_, away) = cli(*common), cli(*common, "--heldout-pose", "random")
    assert away["config"]["heldout_pose"] != away["config"]["object_pose"]
    for key in ("p_max", "d_geodesic"):
        assert home["held_out"][key]["per_seed"] == away["held_out"][key]["per_seed"]


def test_poses_and_frames_are_checked():
    r, _ = cli("explore", "--object-pose", "random", "--steps", "10")
    assert r.returncode == 2 and "--world mujoco" in r.stderr
    r, _ = cli("explore", "--world", "mujoco", "--object-pose", "1,2", "--steps", "10")
    assert r.returncode == 2 and "X,Y,Z,RX,RY,RZ" in r.stderr


def test_reproduce_plans_the_learner_apart():
    from haptics.reproduce import QUICK, plan

    msom, hopfield = plan(QUICK), plan(QUICK, "hopfield")
    assert len(msom) == len(hopfield)
    assert all(r.name.endswith("-hopfield") and r.params["learner"] == "hopfield" for r in hopfield)
    assert not {r.name for r in msom} & {r.name for r in hopfield}
