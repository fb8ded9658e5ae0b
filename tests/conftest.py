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
