"""Physics-checked tables: compiled, flagged, cached, loaded safely, and run like the rules."""

import dataclasses
import json

import numpy as np
import pytest

import haptics.physics.compile as compile_module
from haptics.objects import draw_landmarks, parse_object
from haptics.physics.compile import FORMAT, BadTable, compile_physics, load_table, physics_table, save_table
from haptics.rules import ArticulatedRules, compile_rules
from haptics.rules.table import REFUSED
from haptics.worlds import TableWorld, reference_world

pytestmark = pytest.mark.mujoco

CUBE = parse_object("cube")


def cached(obj):
    """The table the ``table`` world runs on (3 runs per pair), compiled once per test session."""
    _, path = physics_table(obj)
    return load_table(path, obj)


@pytest.fixture(scope="module")
def compiled():
    return cached(CUBE)


def test_the_cube_table_matches_the_rules(compiled):
    table, report = compiled
    rules = compile_rules(ArticulatedRules(CUBE))
    assert report["pairs"] == 1920
    # no action is flagged; a placement may be (a jittered pose can lose a marginal touch)
    assert all(f["action"] is None and f["why"] == ["placements disagree"] for f in report["flags"]), report["flags"]
    np.testing.assert_array_equal(table.next, rules.next)
    np.testing.assert_array_equal(table.contacts, rules.contacts)
    np.testing.assert_array_equal(table.bent, rules.bent)
    np.testing.assert_array_equal(table.location, rules.location)
    np.testing.assert_array_equal(np.sort(table.touched, axis=1), np.sort(rules.touched, axis=1))
    allowed = rules.next >= 0
    np.testing.assert_array_equal(table.slip[allowed], np.nonzero(allowed)[1])  # each felt as itself
    assert table.provenance["mujoco"] and table.provenance["runs"] == 3


def test_what_the_physics_does_otherwise_than_the_rules_is_flagged_by_state_and_pair(monkeypatch):
    """A state the physics feels otherwise than the rules, and a pair it ends otherwise than
    they say, must show in the report, not silently enter the table, and nothing else may. The
    1x1x1 box's table agrees with its rules everywhere; here the rules the compiler checks
    against are altered in one state's palm contact and one pair's outcome, and exactly those
    two are flagged, each for its reason (one run per pair: no run can disagree with another)."""
    box = parse_object("1x1x1")
    true = compile_rules(ArticulatedRules(box))
    felt, moved = 3, 5
    action = int(np.flatnonzero(true.next[moved] >= 0)[0])
    contacts, nxt = true.contacts.copy(), true.next.copy()
    contacts[felt, 0] ^= 1
    nxt[moved, action] = REFUSED
    altered = dataclasses.replace(true, contacts=contacts, next=nxt)
    monkeypatch.setattr(compile_module, "compile_rules", lambda rules: altered)
    table, report = compile_physics(box, runs=1)
    flags = {(f["state"], f["action"]): f["why"] for f in report["flags"]}
    assert flags == {
        (felt, None): ["feels other than the rules"],
        (moved, true.actions.names[action]): ["differs from the rules"],
    }
    np.testing.assert_array_equal(table.contacts, true.contacts)  # the table holds what the physics did
    np.testing.assert_array_equal(table.next, true.next)


def test_save_and_load_round_trip(compiled, tmp_path):
    table, report = compiled
    path = save_table(table, report, tmp_path / "t.json")
    loaded, rep = load_table(path, CUBE)
    np.testing.assert_array_equal(loaded.next, table.next)
    np.testing.assert_array_equal(loaded.slip, table.slip)
    assert rep == json.loads(json.dumps(report)) and loaded.provenance == table.provenance


def test_a_table_world_runs_like_the_reference_world(compiled):
    table, _ = compiled
    landmarks = [draw_landmarks(24, 5, np.random.default_rng(s)) for s in range(3)]
    a, b = TableWorld(CUBE, table, landmarks), reference_world(CUBE, "articulated", landmarks)
    rng = np.random.default_rng(0)
    for w in (a, b):
        w.reset("random", [np.random.default_rng(s) for s in range(3)])
    for _ in range(300):
        acts = rng.integers(10, size=3)
        p, q = a.step(acts), b.step(acts)
        np.testing.assert_array_equal(p.x, q.x)
        np.testing.assert_array_equal(a.locations(), b.locations())


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        ("not json at all", "not a readable table"),
        ('{"format": "something-else"}', f"not a {FORMAT} file"),
        (json.dumps({"format": FORMAT, "states": []}), "malformed table"),
    ],
)
def test_corrupt_tables_are_refused_by_name(tmp_path, content, needle):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(BadTable, match=needle):
        load_table(path, CUBE)


def test_a_table_for_another_object_is_refused(compiled, tmp_path):
    table, report = compiled
    path = save_table(table, report, tmp_path / "cube.json")
    with pytest.raises(BadTable, match="another object"):
        load_table(path, parse_object("cuboid"))


def test_a_truncated_table_keeps_nothing_half_written(compiled, tmp_path):
    table, report = compiled
    path = save_table(table, report, tmp_path / "t.json")
    data = json.loads(path.read_text())
    data["next"] = data["next"][:-1]
    path.write_text(json.dumps(data))
    with pytest.raises(BadTable, match="shape"):
        load_table(path, CUBE)


def test_physics_table_compiles_once_then_reads_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HAPTICS_CACHE", str(tmp_path))
    box = parse_object("1x1x1")
    said = []
    table, path = physics_table(box, runs=1, log=said.append)
    assert path.exists() and str(tmp_path) in str(path) and len(said) == 1
    again, path2 = physics_table(box, runs=1, log=said.append)
    assert path2 == path and len(said) == 1  # read, not compiled again
    np.testing.assert_array_equal(again.next, table.next)
