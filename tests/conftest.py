"""Shared by every test: headless MuJoCo, and the ``haptics`` command run in this process."""

import dataclasses
import os

import pytest

os.environ.setdefault("MUJOCO_GL", "disable")  # MuJoCo must never look for a display in the tests


@pytest.fixture(autouse=True, scope="session")
def cache_folder(tmp_path_factory):
    """Physics tables, convex parts and the compiled loop go to one folder for the whole session
    (unless ``HAPTICS_CACHE`` names one), shared by the session's workers (``pytest -n``): each
    is built once, and never read from a user's cache."""
    if "HAPTICS_CACHE" not in os.environ:
        base = tmp_path_factory.getbasetemp()
        shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
        folder = shared / "haptics-cache"
        folder.mkdir(exist_ok=True)
        os.environ["HAPTICS_CACHE"] = str(folder)
    return os.environ["HAPTICS_CACHE"]


@pytest.fixture(autouse=True, scope="session")
def one_torch_thread():
    """Torch on one thread, as the command line runs it (``HAPTICS_THREADS``, default 1): its
    ops here are tiny, and two threads make a test several times slower, or not, according to
    whether a command run in the same worker had set one thread before it."""
    import torch

    torch.set_num_threads(1)


@dataclasses.dataclass
class Ran:
    """What a command printed and returned."""

    code: int
    out: str
    err: str


@pytest.fixture
def haptics(capsys):
    """``haptics(*args)`` runs the command line in this process (as ``haptics ARGS`` would, less
    the interpreter's start-up) and returns its exit code, stdout and stderr."""
    from studies.cli import main

    def run(*args: str) -> Ran:
        capsys.readouterr()
        try:
            code = main([str(a) for a in args])
        except SystemExit as e:  # argparse's own refusals
            code = e.code
        captured = capsys.readouterr()
        return Ran(code, captured.out, captured.err)

    return run


@pytest.fixture
def script(monkeypatch):
    """``script(name, *args)`` runs ``scripts/NAME`` as ``python scripts/NAME ARGS`` would run it
    (as ``__main__``, from the checkout, with those arguments), in this process: the same code,
    without a fresh interpreter's start-up and imports. It returns what the script printed, and
    fails the test unless the script exits with ``expect`` (0: success)."""
    import contextlib
    import io
    import runpy
    import sys
    from pathlib import Path

    import torch

    root = Path(__file__).resolve().parents[1]

    def run(name: str, *args, expect: int = 0) -> str:
        path = root / "scripts" / name
        monkeypatch.setattr(sys, "argv", [str(path), *map(str, args)])
        monkeypatch.chdir(root)
        out = io.StringIO()
        threads = torch.get_num_threads()  # a benchmark pins torch to one thread: not for the tests after it
        code = 0
        try:
            with contextlib.redirect_stdout(out):
                runpy.run_path(str(path), run_name="__main__")
        except SystemExit as e:
            code = 0 if e.code is None else e.code
        finally:
            torch.set_num_threads(threads)
        assert code == expect, f"scripts/{name} exited with {code}, not {expect}:\n{out.getvalue()}"
        return out.getvalue()

    return run
