"""The identification study: what can be told apart in principle, and ``haptics identify``."""

import dataclasses
import json

import numpy as np
import pytest

from haptics.objects import parse_object
from learning.identify import BadIdentify, IdentifyConfig
from learning.learners import learner_config
from studies.identify import IdentifySpec, ceiling, learn_models, run_trials, summarise, wilson


def spec(objects, landmarks=0, hand="articulated", **config):
    return IdentifySpec(tuple(objects), hand, "reference", landmarks, 2, 0, IdentifyConfig(**config))


def test_congruent_boxes_cannot_be_told_apart_bare_and_can_with_landmarks():
    # 2x2x1 and 2x1x2 are one box stood two ways: the hand feels the same from every start
    same = ceiling(spec(["2x2x1", "2x1x2"]))
    assert same["accuracy"] == pytest.approx(0.5)
    assert same["confusable"] == [[1.0, 1.0], [1.0, 1.0]]
    # with the cube beside them: the cube is told apart, the pair stays a guess (2 of 3 right)
    three = ceiling(spec(["2x2x1", "2x1x2", "cube"]))
    assert three["accuracy"] == pytest.approx(2 / 3)
    np.testing.assert_allclose(three["confusable"], [[1, 1, 0], [1, 1, 0], [0, 0, 1]])
    # landmarks drawn apart make them two objects
    assert ceiling(spec(["2x2x1", "2x1x2"], landmarks=2))["accuracy"] == pytest.approx(1.0)


def test_the_palm_alone_on_bare_boxes_feels_nothing_that_tells_them_apart():
    c = ceiling(spec(["cube", "cuboid", "3x3x3"], hand="unarticulated"))
    assert c["accuracy"] == pytest.approx(1 / 3)
    # the palm/finger hand feels edges and corners: boxes of other sizes are told apart
    assert ceiling(spec(["cube", "cuboid", "3x3x3"]))["accuracy"] == pytest.approx(1.0)


def test_the_wilson_interval_matches_scipy():
    from scipy.stats import binomtest

    for k, n in ((0, 30), (17, 30), (30, 30), (95, 100)):
        ci = binomtest(k, n).proportion_ci(method="wilson")
        low, high = wilson(np.array([k]), n)
        assert (low[0], high[0]) == pytest.approx((ci.low, ci.high))


def test_models_learnt_in_processes_of_their_own_are_the_ones_learnt_here_and_appending_learns_one(tmp_path):
    s = spec(["1x1x1", "2x1x1", "L"], learner=learner_config("msom", side=2), explore_steps=30, calibration_steps=200)
    told = []
    here = learn_models(s, tmp_path / "here", told.append)
    assert sum(told) == pytest.approx(3.0)  # objects done, in fractions as each explores
    told.clear()
    apart = learn_models(s, tmp_path / "apart", told.append, workers=2)
    assert told == [1, 1, 1]
    for a, b in zip(here, apart, strict=True):
        assert a.arrays().keys() == b.arrays().keys()
        for key, value in a.arrays().items():
            np.testing.assert_array_equal(value, b.arrays()[key], err_msg=key)
    # one more object at the end of the set: its model alone is learnt, the others are read
    stamps = {f.name: f.stat().st_mtime_ns for f in (tmp_path / "apart").glob("*.npz")}
    more = dataclasses.replace(s, objects=(*s.objects, "T"))
    logged = []
    learn_models(more, tmp_path / "apart", log=logged.append, workers=2)
    assert {f.name: f.stat().st_mtime_ns for f in (tmp_path / "apart").glob("*.npz") if f.name in stamps} == stamps
    assert [m for m in logged if "learnt" in m] == [m for m in logged if m.startswith("T: learnt")]
    assert len([m for m in logged if "learnt" in m]) == 1


def test_models_are_reused_relearnt_when_made_otherwise_and_a_damaged_one_is_named(tmp_path):
    s = spec(["1x1x1", "2x1x1"], learner=learner_config("msom", side=2), explore_steps=30, calibration_steps=100)
    first = learn_models(s, tmp_path)
    files = sorted(tmp_path.glob("*.npz"))
    assert [f.name for f in files] == ["00-1x1x1.npz", "01-2x1x1.npz"]
    again = learn_models(s, tmp_path)
    np.testing.assert_array_equal(first[1].counts, again[1].counts)
    stamp = files[0].stat().st_mtime_ns
    longer = spec(["1x1x1", "2x1x1"], learner=learner_config("msom", side=2), explore_steps=30, calibration_steps=50)
    assert learn_models(longer, tmp_path)[0].counts.sum() == pytest.approx(50)
    assert files[0].stat().st_mtime_ns != stamp  # made otherwise: learnt again, saved over
    files[1].write_bytes(b"not a model")
    with pytest.raises(BadIdentify, match=r"01-2x1x1\.npz.*not a readable object model"):
        learn_models(longer, tmp_path)


def test_identify_on_the_command_line(haptics, tmp_path):
    args = ["identify", "--objects", "1x1x1", "3x3x3", "--world", "reference", "--trials", "4", "--learner", "msom",
            "--explore-steps", "200", "--calibration-steps", "1000", "--max-steps", "60", "--models", tmp_path / "m",
            "--quiet", "--workers", "1"]  # fmt: skip
    ran = haptics(*args, "--json", "--figure", tmp_path / "acc.png")
    assert ran.code == 0, ran.err
    result = json.loads(ran.out)
    assert set(result["policies"]) == {"random", "active"}
    for s in result["policies"].values():
        assert np.array(s["confusion"]).sum(axis=1).tolist() == [4, 4]
        assert len(s["accuracy_by_step"]) == 61
        assert s["ceiling"]["accuracy"] == pytest.approx(1.0)
        assert 0 <= s["accuracy"] <= 1 and s["accuracy_ci95"][0] <= s["accuracy"] <= s["accuracy_ci95"][1]
        assert 0 <= s["place_at_answer"] <= 1 and 1 / 54 <= s["place_chance"] <= 1 / 6  # 6 and 54 locations
    assert (tmp_path / "acc.png").stat().st_size > 0
    table = haptics(*args, "--policy", "random")
    assert table.code == 0 and "confusion" in table.out and "against a ceiling of 1.000" in table.out
    same = json.loads(haptics(*args, "--json", "--policy", "random").out)["policies"]["random"]
    assert same == result["policies"]["random"]  # the same seeds, the same trials
    assert (same["evidence"], same["localisation"], same["lift_every"]) == (0.5, 0.5, 50)  # the defaults
    # a share of each try's evidence: the same walks (random policy), each belief less peaked, so
    # no trial decides sooner than with Bayes' rule
    bayes = json.loads(haptics(*args, "--json", "--policy", "random", "--evidence", "1").out)["policies"]["random"]
    assert bayes["evidence"] == 1.0 and bayes["localisation"] == 0.5
    assert same["median_steps"] >= bayes["median_steps"] and same["steps_ci"][0] >= bayes["steps_ci"][0]
    # lifting the hand every 10 tries, against never: recorded, and the hand is put down more often
    lifted, unlifted = (
        json.loads(haptics(*args, "--json", "--policy", "random", "--lift-every", k).out)["policies"]["random"]
        for k in ("10", "0")
    )
    assert lifted["lift_every"] == 10 and unlifted["lift_every"] == 0
    assert lifted["median_placements"] > unlifted["median_placements"]
    with np.load(tmp_path / "m" / "00-1x1x1.npz") as saved:  # calibrated in walks as long as the trials
        assert json.loads(bytes(saved["facts"]).decode())["calibration_restart"] == 60


def test_a_recording_holds_one_trial_and_its_belief_over_objects(haptics, tmp_path):
    from haptics.recording.readback import read_recording

    args = ["identify", "--objects", "1x1x1", "3x3x3", "--world", "reference", "--trials", "2", "--learner", "msom",
            "--explore-steps", "100", "--calibration-steps", "500", "--max-steps", "40", "--policy", "random",
            "--models", tmp_path / "m", "--quiet", "--workers", "1", "--record", tmp_path / "id.rrd",
            "--record-object", "3x3x3"]  # fmt: skip
    ran = haptics(*args)
    assert ran.code == 0, ran.err
    assert "recording written to" in ran.out
    rec = read_recording(tmp_path / "id.rrd")
    assert rec["command"] == "identify"
    _, steps, small = rec["series"]["identify/belief/1x1x1"]
    _, same, large = rec["series"]["identify/belief/3x3x3"]
    np.testing.assert_array_equal(steps, same)
    assert 1 <= len(steps) <= 40 and steps[0] == 0
    np.testing.assert_allclose(small + large, 1.0)
    drawn = haptics("plot", tmp_path / "id.rrd", "--out", tmp_path / "id.png")
    assert drawn.code == 0 and (tmp_path / "id.png").stat().st_size > 0
    wrong = haptics(*args[:-2], "--record-object", "cube")
    assert wrong.code == 2 and "'cube' is not in the set" in wrong.err


def test_identify_refuses_what_it_cannot_do(haptics, tmp_path):
    one = haptics("identify", "--objects", "cube", "--world", "reference", "--quiet", "--no-cache")
    assert one.code == 2 and "two objects or more" in one.err
    many = haptics("identify", "--objects", "1x1x1", "cube", "--landmarks", "7", "--world", "reference", "--quiet")
    assert many.code == 2 and "7 landmarks are more than the 6 locations" in many.err
    share = haptics("identify", "--localisation", "1.5", "--world", "reference", "--quiet")
    assert share.code == 2 and "--localisation: must be a number in [0, 1], got 1.5" in share.err


@pytest.mark.mujoco
def test_trials_on_the_live_physics_stand_each_object_at_a_pose_of_its_own(monkeypatch):
    from haptics.worlds.factory import WorldFactory

    s = spec(["1x1x1", "2x1x1"], learner=learner_config("msom", side=2), explore_steps=30, calibration_steps=100)
    s = dataclasses.replace(s, trial_world="mujoco", config=dataclasses.replace(s.config, max_steps=4))
    models = learn_models(s)
    poses = []
    original = WorldFactory.with_placement

    def noted(self, placement):
        poses.append((self.spec.object, self.spec.world, tuple(placement.pos), tuple(placement.quat())))
        return original(self, placement)

    monkeypatch.setattr(WorldFactory, "with_placement", noted)
    trials = run_trials(s, models)
    assert [p[:2] for p in poses] == [("1x1x1", "mujoco")] * 2 + [("2x1x1", "mujoco")] * 2
    assert len({p[2:] for p in poses}) == 4  # every trial its own pose
    for i, tr in enumerate(trials):
        assert tr.belief.shape == (2, 5, 2) and tr.place.shape == (2,)
        np.testing.assert_allclose(tr.belief.sum(axis=2), 1.0)
        assert np.isnan(tr.place[tr.answer != i]).all()
    assert summarise(s, trials, None)["accuracy"] >= 0  # the summary reads the posed trials' places
    later = run_trials(dataclasses.replace(s, trials=1, trial_seed=1), models)  # seed 1 alone: its pose, its trial
    assert poses[4:] == [poses[1], poses[3]]
    for tr, alone in zip(trials, later, strict=True):
        np.testing.assert_array_equal(alone.belief[0], tr.belief[1])


def test_trials_from_a_later_seed_are_those_seeds_trials():
    s = spec(["1x1x1", "2x1x1"], learner=learner_config("msom", side=2), explore_steps=30, calibration_steps=100)
    s = dataclasses.replace(s, trials=4, config=dataclasses.replace(s.config, max_steps=20, threshold=1.0))
    models = learn_models(s)
    every = run_trials(s, models)
    later = run_trials(dataclasses.replace(s, trials=2, trial_seed=2), models)
    for tr, part in zip(every, later, strict=True):
        np.testing.assert_array_equal(part.belief, tr.belief[2:])
        np.testing.assert_array_equal(part.decided, tr.decided[2:])
    assert summarise(dataclasses.replace(s, trials=2, trial_seed=2), later, None)["trial_seeds"] == [2, 3]
    with pytest.raises(BadIdentify, match="trial_seed"):
        dataclasses.replace(s, trial_seed=-1)


def test_the_77_objects_are_60_corpus_meshes_and_17_shapes_none_twice_and_none_set_aside():
    from studies.corpus import entries
    from studies.identify import CORPUS, SETS, object_file

    big = SETS["corpus77"]
    meshes = [n.removeprefix(CORPUS) for n in big if n.startswith(CORPUS)]
    shapes = [n for n in big if not n.startswith(CORPUS)]
    aside = [n.removeprefix(CORPUS) for n in SETS["corpus-aside"]]
    assert (len(big), len(meshes), len(shapes), len(aside)) == (77, 60, 17, 31)
    assert not set(meshes) & set(aside)
    named = {e.name: e for e in entries(meshes + aside)}  # every name is the corpus's (or entries() says so)
    assert {named[n].part for n in meshes + aside} == {"tuned"}
    assert not any(n.endswith("-scan") for n in meshes + aside)
    kinds = {(type(o).__name__, o.name) for o in map(parse_object, shapes)}
    assert len(kinds) == 17  # no shape twice under two names
    assert object_file("cube") == "cube"


@pytest.mark.mujoco
def test_sensor_noise_changes_what_trials_feel_the_same_way_for_the_same_seeds():
    s = spec(["1x1x1", "2x1x1"], learner=learner_config("msom", side=2), explore_steps=30, calibration_steps=100)
    s = dataclasses.replace(s, trial_world="mujoco", pose="same", config=dataclasses.replace(s.config, max_steps=12))
    models = learn_models(s)
    clean = run_trials(s, models)
    noisy = run_trials(dataclasses.replace(s, noise=4.0), models)
    again = run_trials(dataclasses.replace(s, noise=4.0), models)
    assert any(not np.array_equal(a.belief, b.belief) for a, b in zip(clean, noisy, strict=True))
    for a, b in zip(noisy, again, strict=True):
        np.testing.assert_array_equal(a.belief, b.belief)
    with pytest.raises(BadIdentify, match="sensor noise needs the live physics"):
        dataclasses.replace(s, trial_world=None, noise=1.0)
