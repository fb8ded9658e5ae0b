"""A fuzz test of the command line: argument vectors for every command drawn from the parser's
own definition (valid values, boundary values, garbage), run in this process. Whatever is drawn:
exit 0 or 2 (or 130 when the test's own timer stopped a long run, promptly), no traceback, a
refusal in one line that leaves nothing behind. A few examples in ``make test``; many more with
``pytest -m slow``."""

import argparse
import math
import os
import signal
import time
from pathlib import Path

import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import studies.reproduce
from studies.cli import build_parser, main

pytestmark = pytest.mark.mujoco

LIMIT_S = 4.0
"""A run still going after this long is stopped by the test's own SIGINT (a long valid run)."""
STOP_S = 5.0
"""How long a run may take to stop after that signal."""

CHEAP = {
    "explore": ["--steps", "3", "--heldout-steps", "0", "--quiet", "--checkpoint", "none"],
    "graph": ["--object", "1x1x1"],
    "reach": ["--seeds", "1", "--epochs", "2", "--representation-epochs", "1", "--quiet"],
    "check-physics": ["--object", "1x1x1", "--walk", "2", "--quiet"],
    "compile": ["--object", "1x1x1", "--runs", "1", "--quiet"],
    "reproduce": ["--quick", "--quiet"],
    "mesh-info": [],
    "identify": ["--objects", "1x1x1", "2x1x1", "--world", "reference", "--trials", "1", "--explore-steps", "20",
                 "--calibration-steps", "40", "--policy", "random", "--no-cache", "--quiet", "--workers", "1"],
    "plot": [],
}  # fmt: skip
"""What keeps a valid run of each command short; the drawn options come after and win."""

GARBAGE = st.sampled_from(["", " ", "abc", "-", "--", "1e999", "nan", "-inf", "0x10", "３", "1,5", "\x00", "a" * 300])
FLOATS = st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e-300", "0.5", "1", "2", "1e308", "-0"])


def subcommands() -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


COMMANDS = subcommands()


@pytest.fixture(scope="module")
def places(tmp_path_factory):
    """Files and folders the drawn paths point at: a mesh, a recording, a plain file, a folder."""
    root = tmp_path_factory.mktemp("fuzz-inputs")
    trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(root / "box.stl")
    (root / "plain.txt").write_text("not a mesh")
    (root / "folder").mkdir()
    (root / "bad.stl").write_bytes(b"solid x\nfacet normal 0 0 0\nendsolid\n")
    (root / "bad.rrd").write_bytes(b"RRF2garbage")
    recording = root / "run.rrd"
    assert main(["explore", "--steps", "5", "--heldout-steps", "0", "--quiet", "--record", str(recording)]) == 0
    return root


def value(action: argparse.Action, places: Path, out: Path):
    """A strategy of values for ``action``, as the parser defines it."""
    if action.choices is not None:
        return st.one_of(st.sampled_from(list(action.choices)), GARBAGE)
    kind = action.type
    bounds = getattr(kind, "bounds", None)
    if bounds is not None and isinstance(bounds[0], int) and not isinstance(bounds[0], bool):
        low, high = bounds
        edges = [low - 1, low, low + 1, high, high + 1, -(10**15), 10**15]
        small = st.integers(low, min(high, low + 5))  # valid and cheap
        return st.one_of(st.sampled_from([str(e) for e in edges]), small.map(str), GARBAGE)
    if bounds is not None:
        low, high = bounds
        inside = st.floats(low, min(high, 1e3), allow_nan=False).map(repr)
        return st.one_of(FLOATS, inside, st.sampled_from([repr(low), repr(high), repr(math.nextafter(high, 2 * high))]))
    if kind is Path or action.dest in ("mesh", "recording"):
        names = {
            "mesh": ["box.stl", "bad.stl", "plain.txt", "folder", "missing.stl"],
            "recording": ["run.rrd", "bad.rrd", "plain.txt", "folder", "missing.rrd"],
        }.get(action.dest)
        given_paths = [places / n for n in names] if names else []
        outputs = [out / "new" / "file.json", places / "plain.txt" / "under", places / "folder"]
        outputs.append(Path("/proc/nowhere/x"))
        return st.sampled_from([str(p) for p in given_paths + outputs])
    plausible = {
        "object": ["cube", "cuboid", "1x1x1", "0x1x1", "L", "nosuch", "400x400x400", "box.stl", "folder"],
        "objects": ["cube", "2x2x2", "1x1x1", "L", "T", "nosuch"],
        "world": ["reference", "table", "mujoco", "nowhere"],
        "object_pose": ["random", "0,0,0,0,0,0", "1,2", "nan,0,0,0,0,0"],
        "heldout_pose": ["same", "random", "0,0,0,0,0,90", "x"],
        "checkpoint": ["none", str(out / "ckpt")],
        "ray": ["local", "127.0.0.1:1", "nohost", "auto"],
        "record_object": ["1x1x1", "cube"],
    }.get(action.dest, [])
    return st.one_of(st.sampled_from(plausible), GARBAGE) if plausible else GARBAGE


@st.composite
def argument_vectors(draw, places: Path, out: Path):
    name = draw(st.sampled_from(sorted(COMMANDS)))
    parser = COMMANDS[name]
    actions = [a for a in parser._actions if a.dest != "help"]
    args = [name]
    for positional in (a for a in actions if not a.option_strings):
        args.append(draw(value(positional, places, out)))
    args += CHEAP[name]
    options = [a for a in actions if a.option_strings]
    for action in draw(st.lists(st.sampled_from(options), max_size=3, unique_by=lambda a: a.dest)):
        flag = action.option_strings[-1]
        if action.nargs == 0:
            args.append(flag)
        elif action.nargs == "+":
            args += [flag, *draw(st.lists(value(action, places, out), min_size=1, max_size=3))]
        else:
            args += [flag, draw(value(action, places, out))]
    return args


def everything_under(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*")}


def run_bounded(args: list[str], capsys) -> tuple[int, str, str, bool, float]:
    """``haptics ARGS`` in this process, stopped by SIGINT after ``LIMIT_S``."""
    fired = []

    def alarm(signum, frame):
        fired.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, LIMIT_S)
    capsys.readouterr()
    try:
        try:
            code = main(args)
        except SystemExit as e:  # argparse's refusals
            code = e.code
        except KeyboardInterrupt:  # the alarm landed outside main's own handling
            code = 130
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    ended = time.monotonic()
    captured = capsys.readouterr()
    late = ended - fired[0] if fired else 0.0
    return code, captured.out, captured.err, bool(fired), late


def check(args, places, outs, tmp_path_factory, capsys, monkeypatch):
    work = tmp_path_factory.mktemp("fuzz-run")
    monkeypatch.chdir(work)  # default outputs (runs/...) land here, where the test looks
    watched = (work, places, outs)
    before = set().union(*(everything_under(w) for w in watched))
    code, out, err, stopped, late = run_bounded(args, capsys)
    said = f"haptics {' '.join(args)!r} -> {code}\nstdout: {out[-500:]}\nstderr: {err[-1500:]}"
    assert "Traceback" not in err and "Traceback" not in out, said
    if stopped:  # a long valid run: it must have stopped promptly, cleanly
        assert code in (0, 130) and late < STOP_S, said
        return
    assert code in (0, 2), said
    if code == 2:
        lines = [line for line in err.splitlines() if line.strip() and ": warning: " not in line]
        assert len(lines) == 1 and ": error: " in lines[0], said
        after = set().union(*(everything_under(w) for w in watched))
        assert after == before, f"a refusal left files behind: {sorted(map(str, after - before))}\n{said}"


@pytest.fixture
def no_sweep(monkeypatch):
    """``reproduce`` stops where the sweep would begin (its input handling is what is fuzzed)."""

    def refuse(*args, **kwargs):
        raise SystemExit(0)  # every check passed: the sweep would run now

    monkeypatch.setattr(studies.reproduce, "reproduce", refuse)
    monkeypatch.setattr("haptics.physics.physics_table", lambda *a, **k: None)


FEW = settings(
    max_examples=15,
    deadline=None,
    derandomize=True,  # the same vectors every run of make test
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow, HealthCheck.data_too_large],
)
MANY = settings(FEW, max_examples=600, derandomize=False)


@FEW
@given(data=st.data())
def test_no_argument_vector_gives_a_traceback_or_leaves_a_refusal_behind(
    data, places, tmp_path_factory, capsys, monkeypatch, no_sweep
):
    outs = tmp_path_factory.getbasetemp() / "outs"
    args = data.draw(argument_vectors(places, outs))
    check(args, places, outs, tmp_path_factory, capsys, monkeypatch)


@pytest.mark.slow
@MANY
@given(data=st.data())
def test_many_argument_vectors(data, places, tmp_path_factory, capsys, monkeypatch, no_sweep):
    outs = tmp_path_factory.getbasetemp() / "outs"
    args = data.draw(argument_vectors(places, outs))
    check(args, places, outs, tmp_path_factory, capsys, monkeypatch)
