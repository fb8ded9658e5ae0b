"""Files the project writes: atomic writes that keep the old file on failure, outputs checked
before a run, one cache folder."""

import os
from pathlib import Path

import pytest

from haptics.files import BadOutputPath, atomic_write, cache_dir, check_directory, check_writable


def test_an_atomic_write_replaces_the_file_whole_or_not_at_all(tmp_path, monkeypatch):
    path = tmp_path / "deep" / "result.json"
    atomic_write(path, '{"a": 1}')
    assert path.read_text() == '{"a": 1}'

    def broken(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError, match="disk full"):
        atomic_write(path, b'{"a": 2}')
    assert path.read_text() == '{"a": 1}'  # the old file survives
    assert [p.name for p in path.parent.iterdir()] == ["result.json"]  # and no temporary is left


def test_outputs_are_checked_and_nothing_is_left_behind(tmp_path):
    (tmp_path / "a-file").write_text("x")
    assert check_writable(tmp_path / "new" / "deeper" / "r.json") == tmp_path / "new" / "deeper" / "r.json"
    assert check_writable(tmp_path / "r.json") == tmp_path / "r.json"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]  # no folder made, every probe gone
    with pytest.raises(BadOutputPath, match="is a directory"):
        check_writable(tmp_path)
    with pytest.raises(BadOutputPath, match="cannot write the output"):
        check_writable(tmp_path / "a-file" / "r.json")
    with pytest.raises(BadOutputPath, match="is a file"):
        check_directory(tmp_path / "a-file")
    assert check_directory(tmp_path / "runs" / "x") == tmp_path / "runs" / "x"
    assert not (tmp_path / "runs").exists()  # made by the run's writer, not by the check
    with pytest.raises(BadOutputPath, match="a-file is a file, not a folder"):
        check_directory(tmp_path / "a-file" / "deeper")


def test_every_cache_is_under_one_folder(monkeypatch, tmp_path):
    monkeypatch.setenv("HAPTICS_CACHE", str(tmp_path))
    assert cache_dir("tables") == tmp_path / "tables"
    monkeypatch.delenv("HAPTICS_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir("coacd") == tmp_path / "xdg" / "haptic-exploration" / "coacd"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cache_dir("kernels") == Path.home() / ".cache" / "haptic-exploration" / "kernels"
