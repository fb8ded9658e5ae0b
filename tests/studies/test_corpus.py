"""The mesh corpus: fetching from a wheel (a tiny one built here: no network), and a run over a
folder of tiny meshes, one good, one broken, one that trips a bug, each a row."""

import json
import os
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
import trimesh

from studies import corpus
from studies.corpus import Entry, Item, Source, fetch, folder_items, run_corpus, run_isolated

FAKE = Source("fake-meshes", "1.0", "MIT", "example.org")
MODEL = """<mujoco model="thing">
  <compiler meshdir="meshes"/>
  <asset>
    <mesh file="part.stl" name="part"/>
    <texture file="../textures/wood.png" type="2d" name="wood"/>
  </asset>
  <worldbody><body><geom type="mesh" mesh="part"/></body></worldbody>
</mujoco>
"""


def _stl(extents) -> bytes:
    return trimesh.creation.box(extents=extents).export(file_type="stl")


@pytest.fixture
def wheels(tmp_path):
    """A folder holding the tiny wheel ``fake_meshes-1.0-py3-none-any.whl``."""
    folder = tmp_path / "wheels"
    folder.mkdir()
    with zipfile.ZipFile(folder / "fake_meshes-1.0-py3-none-any.whl", "w") as z:
        z.writestr("fake/box.stl", _stl((0.1, 0.1, 0.1)))
        z.writestr("fake/models/thing.xml", MODEL)
        z.writestr("fake/models/meshes/part.stl", _stl((0.1, 0.05, 0.05)))
        z.writestr("fake/unwanted.bin", b"\0" * 1000)
    return folder


def test_fetch_extracts_only_what_is_needed(wheels, tmp_path):
    chosen = [
        Entry("box", FAKE, "fake/box.stl", "primitive", "a box"),
        Entry("thing", FAKE, "fake/models/thing.xml", "MJCF model", "a model and its mesh"),
        Entry("gone", FAKE, "fake/missing.obj", "primitive", "not in the wheel"),
    ]
    cache = tmp_path / "cache"
    got = fetch(chosen, cache=cache, find_links=[wheels])
    root = cache / "fake-meshes-1.0"
    assert got["box"] == root / "fake/box.stl" and got["box"].read_bytes() == _stl((0.1, 0.1, 0.1))
    assert got["thing"] == root / "fake/models/thing.xml"
    assert (root / "fake/models/meshes/part.stl").is_file()  # the model's mesh, through its meshdir
    assert not (root / "fake/textures").exists()  # textures are not needed
    assert not (root / "fake/unwanted.bin").exists()
    assert isinstance(got["gone"], corpus.BadCorpus) and "fake/missing.obj" in str(got["gone"])
    # Everything there: the wheel is not needed again.
    (wheels / "fake_meshes-1.0-py3-none-any.whl").unlink()
    again = fetch(chosen[:2], cache=cache, find_links=[wheels])
    assert again == {"box": got["box"], "thing": got["thing"]}


def test_the_corpus_is_named_and_licensed():
    names = [e.name for e in corpus.CORPUS]
    assert len(names) >= 20 and len(set(names)) == len(names)
    assert all(e.source.licence and e.origin and e.kind for e in corpus.CORPUS)
    kinds = {"scan", "CAD part", "game asset", "multi-part", "open shell", "MJCF model"}
    assert {e.kind for e in corpus.CORPUS} >= kinds
    assert [e.name for e in corpus.entries(["torus", "bunny"])] == ["bunny", "torus"]
    with pytest.raises(corpus.BadCorpus, match="unknown corpus meshes nope"):
        corpus.entries(["nope"])


@pytest.mark.mujoco
def test_run_corpus_over_a_folder(tmp_path, monkeypatch):
    folder = tmp_path / "meshes"
    folder.mkdir()
    (folder / "good.stl").write_bytes(_stl((0.1, 0.1, 0.1)))  # a 2 x 2 x 2 box of 5 cm cells
    (folder / "broken.stl").write_text("solid nothing\nendsolid nothing\n")  # no faces
    (folder / "buggy.stl").write_bytes(_stl((0.1, 0.05, 0.05)))
    from studies import describe

    real = describe.mesh_info

    def mesh_info(path, scale=None, units=None):
        if "buggy" in str(path):
            raise RuntimeError("something the importer did not expect")
        return real(path, scale, units)

    monkeypatch.setattr(describe, "mesh_info", mesh_info)
    printed = []
    out = tmp_path / "out"
    rows = run_corpus(out, steps=20, items=folder_items(folder), timeout=None, printer=printed.append, log=lambda m: 0)
    by = {r.name: r for r in rows}
    assert [r.name for r in rows] == ["broken", "buggy", "good"]
    good = by["good"]
    assert good.status == "taken" and good.explore_status == "ok" and good.explored == 20
    assert good.object.startswith("box") and good.import_s > 0 and good.actions_per_s > 0
    assert by["broken"].status == "refused" and "broken.stl" in by["broken"].why
    assert str(folder) not in by["broken"].why  # the file's name, not its whole path
    assert by["buggy"].status == "error"
    assert by["buggy"].why == "ERROR RuntimeError: something the importer did not expect"
    assert printed[0].startswith("| mesh | source |") and len([p for p in printed if p.startswith("| ")]) == 4
    assert printed[-1] == "1 of 3 taken and explored (1 taken)"
    table = (out / "corpus.md").read_text()
    assert "| good | meshes/good.stl | taken: box" in table and "refused: " in table
    assert "1 of 3 taken and explored" in table
    data = json.loads((out / "corpus.json").read_text())
    assert data["complete"] and [r["status"] for r in data["rows"]] == ["refused", "error", "taken"]


def _sleeps(item, steps, landmarks, log, stage):
    time.sleep(60)


def _dies(item, steps, landmarks, log, stage):
    os._exit(3)


def _explores_for_ever(item, steps, landmarks, log, stage):
    stage("importing", corpus.Row(item.name, item.source, item.kind, str(item.path)))
    stage("exploring", corpus.Row(item.name, item.source, item.kind, str(item.path), object="box", import_s=0.5))
    time.sleep(60)


def test_a_mesh_that_hangs_or_crashes_is_a_row(tmp_path, monkeypatch):
    item = Item("slow", "here", tmp_path / "slow.stl")
    monkeypatch.setattr(corpus, "run_item", _sleeps)
    start = time.perf_counter()
    row = run_isolated(item, 10, 0, timeout=1.0)
    assert row.status == "timeout" and row.why.startswith("stopped after") and time.perf_counter() - start < 20
    monkeypatch.setattr(corpus, "run_item", _dies)
    row = run_isolated(item, 10, 0, timeout=30.0)
    assert row.status == "error" and "exit code 3" in row.why
    monkeypatch.setattr(corpus, "run_item", _explores_for_ever)
    row = run_isolated(item, 10, 0, timeout=2.0)
    assert row.status == "taken" and row.import_s == 0.5  # what the import found stands
    assert row.explore_status.startswith("timeout: stopped after") and row.explore_status.endswith("exploring")
    assert not row.explored_ok


def test_the_script_runs_a_folder(tmp_path):
    folder = tmp_path / "meshes"
    folder.mkdir()
    (folder / "empty.obj").write_text("# nothing\n")
    script = Path(__file__).resolve().parents[2] / "scripts" / "mesh_corpus.py"
    env = {**os.environ, "MUJOCO_GL": "disable"}
    args = [sys.executable, str(script), "--folder", str(folder), "--out", str(tmp_path / "out"), "--steps", "0"]
    ran = subprocess.run(args, capture_output=True, text=True, env=env, timeout=300)
    assert ran.returncode == 0, ran.stderr
    assert "| empty | meshes/empty.obj | refused: " in ran.stdout
    assert ran.stdout.strip().endswith("0 of 1 taken and explored (0 taken)")
    assert "corpus [1/1] empty" in ran.stderr
    assert (tmp_path / "out" / "corpus.md").is_file()
