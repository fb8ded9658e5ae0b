"""Bad or odd input, by class: numbers out of range, outputs that cannot be written (checked
before any work, nothing made), objects too large to explore, the same object under two names,
folders and damaged files where files were expected. Each is one line, exit code 2."""

import pytest
import trimesh

import studies.identify
from studies.arguments import MAX_COUNT, MAX_SEED_STEPS


def refused(r, *needles) -> None:
    lines = [line for line in r.err.splitlines() if line.strip()]
    assert r.code == 2 and len(lines) == 1 and "Traceback" not in r.err, r.err
    for needle in needles:
        assert needle in lines[0], lines[0]


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["explore", "--steps", str(10**15)], ["--steps", "at most 10 000 000"]),
        (["explore", "--nu", "nan"], ["--nu", "(0, 1000]", "nan"]),
        (["explore", "--nu", "-1"], ["--nu", "got -1"]),
        (["explore", "--checkpoint-every", "-1"], ["--checkpoint-every"]),
        (["explore", "--map-side", "100000"], ["--map-side", "at most 200"]),
        (["explore", "--scale", "inf"], ["--scale"]),
        (["explore", "--seed", str(2**40)], ["--seed"]),
        (
            ["explore", "--seeds", "10000", "--steps", str(MAX_COUNT)],
            ["seed-steps, more than the 200 000 000", "split it"],
        ),
        (["reach", "--seeds", "10000", "--epochs", str(MAX_COUNT)], ["seed-epochs"]),
        (["identify", "--threshold", "1"], ["--threshold", "(0, 1)"]),
        (["identify", "--evidence", "0"], ["--evidence"]),
        (["identify", "--trials", "0"], ["--trials", "at least 1"]),
        (["mesh-info", "x.stl", "--landmarks", "-1"], ["--landmarks"]),
        (["compile", "--runs", "5000"], ["--runs", "at most 1 000"]),
    ],
)
def test_every_number_has_a_range_checked_by_the_parser(args, needles, haptics):
    refused(haptics(*args), *needles)


def test_the_seed_step_bound_is_what_memory_holds():
    assert MAX_SEED_STEPS * 8 <= 4 * 2**30  # a float per seed-step fits in a few GB


@pytest.mark.parametrize("command", ["explore", "graph"])
@pytest.mark.parametrize(("size", "squares"), [("1000000x1x1", "4 000 002"), ("100x100x100", "60 000")])
def test_an_object_too_large_is_refused_up_front_with_its_size(command, size, squares, haptics):
    refused(haptics(command, "--object", size), f"{size} box has {squares} unit squares", "smaller box")


def test_outputs_are_checked_before_any_model_is_learnt_and_nothing_is_made(tmp_path, haptics, monkeypatch):
    def no_learning(*args, **kwargs):
        raise AssertionError("a model was learnt before the outputs were checked")

    monkeypatch.setattr(studies.identify, "learn_models", no_learning)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a-file").write_text("x")
    objects = ["--objects", "cube", "cuboid", "--world", "reference"]
    refused(haptics("identify", *objects, "--models", "a-file/models"), "models folder", "a-file is a file")
    refused(haptics("identify", *objects, "--models", "a-file"), "models folder", "is a file")
    refused(haptics("identify", *objects, "--figure", "new/accuracy.json"), "--figure", "picture file")
    refused(haptics("identify", *objects, "--record", "new/run.txt"), ".rrd")
    refused(haptics("identify", *objects, "--no-cache", "--models", "m"), "--no-cache", "--models")
    refused(haptics("explore", "--out", "a-file/deep/r.json"), "a-file is a file")
    refused(haptics("plot", "missing.rrd", "--out", "summary.json"), "no such recording")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]  # no runs/, no new/, nothing


def test_reproduce_without_ray_is_refused_before_any_table_is_built(tmp_path, haptics, monkeypatch):
    import importlib.util

    find = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "ray" else find(name, *a))
    monkeypatch.setattr("haptics.physics.physics_table", lambda *a, **k: pytest.fail("a table was built"))
    monkeypatch.chdir(tmp_path)
    refused(haptics("reproduce", "--quick", "--ray", "local"), "--ray needs Ray")
    monkeypatch.setattr(importlib.util, "find_spec", find)
    refused(haptics("reproduce", "--quick", "--ray", "127.0.0.1:1"), "nothing answers there")
    refused(haptics("reproduce", "--quick", "--ray", "no-port"), "HOST:PORT")
    assert list(tmp_path.iterdir()) == []  # no empty runs/ folder left behind


def test_objects_are_compared_by_what_they_are(tmp_path, haptics, monkeypatch):
    refused(haptics("identify", "--objects", "cube", "2x2x2"), "'cube' and '2x2x2' are the same object")
    refused(haptics("identify", "--objects", "cuboid", "L", "3x2x1"), "'cuboid' and '3x2x1'")
    mesh = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=2, radius=0.1).export(mesh)
    monkeypatch.chdir(tmp_path)
    refused(haptics("identify", "--objects", str(mesh), "ball.stl"), "are the same object")  # one file, two paths


def test_folders_and_damaged_files_are_named_for_what_they_are(tmp_path, haptics):
    refused(haptics("mesh-info", str(tmp_path)), "a folder, not a mesh file")
    refused(haptics("plot", str(tmp_path)), "a folder, not a recording")
    huge = tmp_path / "huge.stl"
    box = trimesh.creation.box(extents=(1, 1, 1))
    box.vertices *= 1e30
    box.export(huge)
    refused(haptics("mesh-info", str(huge)), "coordinates as large as 5e+29")
    damaged = tmp_path / "damaged.rrd"
    damaged.write_bytes(b"RRF2" + bytes(200))
    refused(haptics("plot", str(damaged)), "not a readable rerun recording")  # rerun's own warning is not printed
