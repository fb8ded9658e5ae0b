"""The ``haptics`` command: the one place where command lines become run specifications.

Each command is parse -> spec -> run -> print: the specification is built once here, the run is
the pipeline's (``studies.pipeline``) or the world's, and the output is printed or written.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import functools
import json
import os
import signal
import sys
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from haptics.files import BadOutputPath, atomic_write, check_directory, check_writable
from haptics.interface import NoActionAllowed
from haptics.objects import BadObject, parse_object
from haptics.objects.mesh import is_mesh_path
from haptics.objects.repair import DEFAULT_LEVEL as DEFAULT_REPAIR
from haptics.objects.repair import LEVELS as REPAIR_LEVELS
from haptics.physics import BadScene, BadTable, HandTooLarge
from haptics.physics.hands import cores
from haptics.rules import HANDS, rules_for
from haptics.rules.table import compile_rules
from haptics.worlds import WORLDS, BadWorld, WorldFactory, WorldSpec, needs_physical_hand, needs_rules
from learning.checkpoint import BadCheckpoint
from learning.explore import BadConfig, ExploreConfig
from learning.identify import BadIdentify
from learning.learners import LEARNERS, learner_config
from learning.reach import MODES, BadReachConfig, ReachConfig, reach_learner
from studies.arguments import (
    MAX_SEED_STEPS,
    MAX_SEEDS,
    count_in,
    landmark_count,
    non_negative_count,
    positive_count,
    readable,
    real_in,
    seed_number,
)
from studies.checkpoints import Checkpoint
from studies.pipeline import CHECKPOINT_EVERY, interruptible, run_explore, run_reach
from studies.progress import note, progress_bar
from studies.specs import (
    BadSpec,
    ExploreSpec,
    ReachSpec,
    explore_context,
    explore_from_dict,
    reach_context,
    reach_from_dict,
    read_pose,
    seed_range,
)
from studies.summaries import explore_table, reach_table
from studies.sweep import BadSweep
from studies.workers import explore_split

if TYPE_CHECKING:
    from haptics.recording import Recorder

EXIT_USAGE = 2
"""Exit code for bad input (as argparse uses)."""
EXIT_INTERRUPTED = 130
"""Exit code of a run stopped by SIGINT or SIGTERM (as a shell reports Ctrl-C)."""
USER_ERRORS = (
    BadObject,
    BadWorld,
    BadSpec,
    BadOutputPath,
    BadTable,
    BadScene,
    HandTooLarge,
    BadCheckpoint,
    BadConfig,
    BadReachConfig,
    BadSweep,
    BadIdentify,
    NoActionAllowed,
)
"""What a user's input can cause: reported in one line, exit code 2, never a traceback."""
THREADS_ENV = "HAPTICS_THREADS"
"""Environment variable for torch's intra-op threads; default 1: the batched ops are tiny and
threads cost more than they give (measured: 2000 steps x 3 seeds, 4.2 s on 1 thread, 5.6 s on 2)."""
LARGE_GRAPH = 1_000
"""Locations from which ``haptics graph`` shows its progress (the search then takes seconds to minutes)."""
EXPLORE_CHECKPOINTS = Path("runs") / "explore"
"""Where a long exploration on the MuJoCo world checkpoints when no ``--checkpoint`` is given."""
LONG_EXPLORE = 20_000
"""Seed-steps (seeds x steps, held-out ones included) from which an exploration on the MuJoCo
world checkpoints by default: at about 300 steps a second per core, a run of more than a minute."""


class UsageError(Exception):
    """Bad command-line input, reported in one line with exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage dump
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


@contextlib.contextmanager
def _recording(recorder: Recorder | None) -> Iterator[None]:
    """Close the recording whole however the run ends (Ctrl-C and SIGTERM included)."""
    try:
        yield
    finally:
        if recorder is not None:
            recorder.close()


def _recorder(args: argparse.Namespace, command: str, properties: dict) -> Recorder | None:
    """The run's ``Recorder`` when ``--record`` is given (its path checked now, before the run)."""
    if getattr(args, "record", None) is None:
        return None
    from haptics.recording import Recorder  # rerun: loaded only for a recorded run

    return Recorder(args.record, command, properties)


FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".eps", ".tif", ".tiff", ".webp")
"""The picture files matplotlib writes."""


def _check_figure(path: Path, what: str) -> Path:
    """A writable picture path whose suffix says a format the figure can be drawn in."""
    if Path(path).suffix.lower() not in FIGURE_SUFFIXES:
        raise UsageError(f"the {what} {path}: give a picture file ({', '.join(FIGURE_SUFFIXES[:3])}, ...)")
    return check_writable(path, what)


def _fits_in_memory(seeds: int, per_seed: int, product: str, unit: str) -> None:
    """Refuse a run whose per-step records (``seeds`` x ``per_seed``) would not fit in memory."""
    if seeds * per_seed > MAX_SEED_STEPS:
        raise UsageError(
            f"{product} is {readable(seeds * per_seed)} {unit}, more than the {readable(MAX_SEED_STEPS)} one run "
            "can hold in memory; split it into several runs (--seed picks up where one ended)"
        )


def _check_record(args: argparse.Namespace) -> None:
    """``--record``'s path checked (nothing made), before any work."""
    if getattr(args, "record", None) is not None:
        from haptics.recording import check_path

        check_path(args.record)


def _write_json(path: Path, data: dict) -> None:
    atomic_write(path, json.dumps(data, indent=2) + "\n")


def _world(args: argparse.Namespace, hand: str | None = None, placement=None, frame: str = "object") -> WorldSpec:
    return WorldSpec(
        object=args.object,
        hand=hand or args.hand,
        world=args.world,
        landmarks=args.landmarks,
        scale=args.scale,
        units=args.units,
        repair=args.repair,
        piece=args.piece,
        placement=placement,
        frame=frame,
    )


# -- explore --------------------------------------------------------------------------------------


def explore_spec(args: argparse.Namespace) -> ExploreSpec:
    """The exploration ``haptics explore`` asks for."""
    _fits_in_memory(args.seeds, args.steps + args.heldout_steps, "--seeds x (--steps + --heldout-steps)", "seed-steps")
    placement = read_pose(args.object_pose, args.seed, 1)
    heldout = read_pose(args.heldout_pose, args.seed, 2)
    overrides = {"nu": args.nu} if args.learner == "msom" else {}
    config = ExploreConfig(
        steps=args.steps,
        window=args.window,
        heldout_steps=args.heldout_steps,
        learner=learner_config(args.learner, args.map_side, **overrides),
    )
    world = _world(args, placement=placement, frame=args.frame)
    return ExploreSpec(world, seed_range(args.seed, args.seeds), config, heldout_placement=heldout)


def _explore_checkpoint(args: argparse.Namespace, spec: ExploreSpec, factory: WorldFactory) -> Checkpoint | None:
    """Where the run checkpoints: ``--checkpoint DIR`` (``none``: nowhere); by default, for a long
    run on the MuJoCo world (``LONG_EXPLORE``), a folder of ``EXPLORE_CHECKPOINTS``."""
    long = spec.world.world == "mujoco" and len(spec.seeds) * spec.config.total_steps >= LONG_EXPLORE
    if args.checkpoint == "none" or (args.checkpoint is None and not long):
        return None
    if args.checkpoint is not None:
        folder = Path(args.checkpoint)
    else:
        c, n = spec.config, len(spec.seeds)
        name = f"{factory.obj.name}-{spec.world.world}-{c.learner.name}-k{factory.landmarks}"
        folder = EXPLORE_CHECKPOINTS / f"{name}-s{spec.seeds[0]}x{n}-n{c.steps}"
    return Checkpoint(check_directory(folder, "checkpoint folder"))


def _explore_workers(args: argparse.Namespace, spec: ExploreSpec) -> int:
    """How many processes the run's seeds are split over (``--workers``, default 1); a split run
    cannot record, checkpoint or resume."""
    if args.workers is None or args.workers == 1:
        return 1
    if args.record is not None or args.resume is not None or args.checkpoint not in (None, "none"):
        raise BadSpec("--workers: a run split over processes writes no recording and no checkpoint, "
                      "and resumes none: give --workers 1")  # fmt: skip
    return min(args.workers, len(spec.seeds))


def _explore_split(args: argparse.Namespace, spec: ExploreSpec, factory: WorldFactory, workers: int, out) -> int:
    """``cmd_explore`` with the seeds split over ``workers`` processes."""
    if _explore_checkpoint(args, spec, factory) is not None:
        note(f"haptics explore: {workers} processes, no checkpoint (--workers 1 for a run that can be resumed)")
    desc = f"explore {factory.obj.name} x{len(spec.seeds)} seeds, {workers} processes"
    with progress_bar(spec.config.total_steps, desc, not args.quiet) as tick, interruptible() as stop:
        outcome = explore_split(spec, workers, factory, progress=tick, stop=stop)
    if outcome.interrupted:
        print("haptics explore: interrupted (a run split over processes saves nothing)", file=sys.stderr)
        return EXIT_INTERRUPTED
    return _explore_outputs(args, outcome.summary, out)


def cmd_explore(args: argparse.Namespace) -> int:
    out = args.out
    if args.resume is not None:
        checkpoint = Checkpoint(args.resume)
        facts = checkpoint.facts()
        spec = explore_from_dict(facts.get("spec", {}))
        saved = facts.get("outputs", {}).get("out")
        out = out or (Path(saved) if saved else None)
    else:
        spec = explore_spec(args)
    if out is not None:  # every output checked before the object is built
        check_writable(out, "result (--out)")
    _check_record(args)
    factory = WorldFactory(spec.world)
    if args.resume is None:
        checkpoint = _explore_checkpoint(args, spec, factory)
        if checkpoint is not None and checkpoint.exists():
            note(
                f"haptics explore: {checkpoint.directory} holds an interrupted run, whose checkpoint this run "
                f"replaces; to go on with that one instead, stop now and run: haptics explore --resume "
                f"{checkpoint.directory}"
            )
    factory.prepare()  # a physics table compiled before the run's steps: Ctrl-C stops it at once
    workers = _explore_workers(args, spec)
    if workers > 1:
        return _explore_split(args, spec, factory, workers, out)
    context = explore_context(spec, factory)
    config = spec.config.as_dict()
    recorder = _recorder(args, "explore", {**context, "seeds": list(spec.seeds), "config": config})
    desc = f"explore {factory.obj.name} x{len(spec.seeds)} seeds"
    with (
        _recording(recorder),
        progress_bar(spec.config.total_steps, desc, not args.quiet) as tick,
        interruptible() as stop,
    ):
        outcome = run_explore(
            spec,
            factory=factory,
            recorder=recorder,
            progress=tick,
            checkpoint=checkpoint,
            resume=args.resume is not None,
            stop=stop,
            checkpoint_every=args.checkpoint_every,
            outputs={"out": None if out is None else str(out)},
        )
    if outcome.interrupted:
        if outcome.checkpoint is None:
            print("haptics explore: interrupted (nothing saved: give --checkpoint DIR to resume runs)", file=sys.stderr)
        else:
            print(f"haptics explore: interrupted; resume with: haptics explore --resume {outcome.checkpoint.directory}",
                  file=sys.stderr)  # fmt: skip
        return EXIT_INTERRUPTED
    return _explore_outputs(args, outcome.summary, out, recorder)


def _explore_outputs(args: argparse.Namespace, summary: dict, out, recorder=None) -> int:
    """Write and print an exploration's summary."""
    if out is not None:
        _write_json(out, summary)
    if args.json:
        print(json.dumps(summary))
    else:
        print(explore_table(summary))
        print(f"wall time {summary['wall_s']:.1f} s" + (f"; result written to {out}" if out else ""))
        if recorder is not None:
            print(f"recording written to {recorder.path} (open it with: rerun {recorder.path})")
    return 0


# -- graph ----------------------------------------------------------------------------------------


def cmd_graph(args: argparse.Namespace) -> int:
    from studies.describe import graph_summary

    obj = needs_rules(parse_object(args.object, args.scale, args.units, args.repair, args.piece), "`haptics graph`")
    large = obj.n_locations >= LARGE_GRAPH
    with progress_bar(None, f"graph of {obj.name}", large and not args.quiet, unit="state") as tick:
        graph = graph_summary(obj, args.hand, progress=tick)
    if args.json:
        print(json.dumps(graph))
        return 0
    kinds: dict[str, int] = {}
    for s in graph["states"]:
        kinds[s["kind"]] = kinds.get(s["kind"], 0) + 1
    n_pairs = len(graph["states"]) * len(graph["actions"])
    print(f"{obj.name} box, {args.hand} hand: {obj.n_locations} locations, {len(graph['states'])} reachable states")
    print("  states by kind: " + ", ".join(f"{k} {n}" for k, n in kinds.items()))
    print(f"  allowed state-action pairs: {len(graph['transitions'])} of {n_pairs}")
    goal = obj.locations[graph["goal"]]
    print(f"  RL start: state {graph['start']} ({obj.locations[graph['states'][graph['start']]['location']].name})")
    print(f"  RL goal: location {goal.id} {goal.name}")
    print(f"  shortest legal sequence ({len(graph['shortest'])} actions): {' '.join(graph['shortest'])}")
    return 0


# -- reach ----------------------------------------------------------------------------------------


def reach_spec(args: argparse.Namespace) -> ReachSpec:
    """The goal-oriented run ``haptics reach`` asks for (the palm/finger hand)."""
    _fits_in_memory(args.seeds, args.epochs, "--seeds x --epochs", "seed-epochs")
    config = ReachConfig(
        epochs=args.epochs,
        representation_epochs=args.representation_epochs,
        mode=args.mode,
        learner=reach_learner(args.learner, args.map_side),
    )
    return ReachSpec(_world(args, hand="articulated"), seed_range(args.seed, args.seeds), config)


def _resumed_reach(directory: Path) -> ReachSpec:
    """The run a reach checkpoint holds (also one written before run specifications were kept)."""
    facts = Checkpoint(directory).facts()
    context = facts.get("context", {})
    if context.get("complete"):
        raise UsageError(f"{directory}: that run has finished; its results are in {directory / 'summary.json'}")
    if "spec" in facts:
        return reach_from_dict(facts["spec"])
    from learning.checkpoint import reach_config

    world = WorldSpec(
        object=context["object_spec"],
        world=context["world"],
        landmarks=context["landmarks"],
        scale=context.get("object_scale"),
        units=context.get("object_units"),
        repair=context.get("object_repair", DEFAULT_REPAIR),
        piece=context.get("object_piece"),
    )
    return ReachSpec(world, tuple(facts["seeds"]), reach_config(facts))


def cmd_reach(args: argparse.Namespace) -> int:
    if args.out is not None:  # outputs checked before the object is built
        check_directory(args.out, "output folder")
    _check_record(args)
    if args.resume is not None:
        spec, out = _resumed_reach(args.resume), args.resume
        factory = WorldFactory(spec.world)
    else:
        spec = reach_spec(args)
        factory = WorldFactory(spec.world)
        needs_rules(factory.obj, "`haptics reach`")
        c = spec.config
        name = (
            f"{factory.obj.name}-{spec.world.world}-{c.mode}-k{factory.landmarks}-s{args.seed}x{args.seeds}-e{c.epochs}"
        )
        out = args.out or Path("runs") / "reach" / name
        if Checkpoint(out).exists():
            raise UsageError(f"{out} already holds a run; resume it with --resume {out} or choose another --out")
    check_directory(out, "output folder")
    out.mkdir(parents=True, exist_ok=True)  # every check passed: the run begins
    factory.prepare()  # a physics table compiled before the run's steps: Ctrl-C stops it at once
    context = reach_context(spec, factory)
    recorder = _recorder(args, "reach", {**context, "config": spec.config.as_dict()})
    total = len(spec.seeds) * spec.config.epochs
    with (
        _recording(recorder),
        progress_bar(total, f"reach {factory.obj.name} x{len(spec.seeds)} seeds", not args.quiet) as tick,
        interruptible() as stop,
    ):
        outcome = run_reach(
            spec,
            out,
            factory=factory,
            recorder=recorder,
            progress=tick,
            resume=args.resume is not None,
            stop=stop,
            checkpoint_every=args.checkpoint_every,
        )
    if outcome.interrupted:
        if not outcome.saved:
            print(f"haptics reach: interrupted; the {spec.world.world} world cannot be checkpointed", file=sys.stderr)
        else:
            print(f"haptics reach: interrupted; resume with: haptics reach --resume {out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    summary = outcome.summary
    if args.json:
        print(json.dumps(summary))
    else:
        print(reach_table(summary))
        print(f"outputs in {out}: summary.json, epochs.csv.gz, reach.png")
        if recorder is not None:
            print(f"recording written to {recorder.path} (open it with: rerun {recorder.path})")
    return 0


# -- the physics ----------------------------------------------------------------------------------


def _physical_object(args: argparse.Namespace):
    """The object of a command that runs the physical hand against the rules."""
    needs_physical_hand(args.hand, f"`haptics {args.command}`")
    return needs_rules(
        parse_object(args.object, args.scale, args.units, args.repair, args.piece), f"`haptics {args.command}`"
    )


def _pairs(obj, hand: str) -> int:
    table = compile_rules(rules_for(hand, obj))
    return table.n_states * len(table.actions)


def cmd_check_physics(args: argparse.Namespace) -> int:
    from haptics.physics import check_physics

    _check_record(args)
    obj = _physical_object(args)
    meta = {"object": obj.name, "hand": args.hand, "walk": args.walk, "seed": args.seed}
    recorder = _recorder(args, "check-physics", meta)
    total = _pairs(obj, args.hand) + args.walk
    with _recording(recorder), progress_bar(total, f"check-physics {obj.name}", not args.quiet) as tick:
        report = check_physics(obj, args.walk, args.seed, progress=tick, recorder=recorder, hand=args.hand)
    if args.json:
        print(json.dumps(report))
        return 0
    for name in ("pairs", "walk"):
        part = report[name]
        if not part["n"]:
            continue
        print(
            f"{name}: agreement {part['agreement']:.4f} over {part['n']} actions"
            f", {len(part['disagreements'])} disagreements"
        )
        for d in part["disagreements"][:20]:
            print(f"  state {d['state']} {d['action']}: expected {d['expected']}, got {d['got']}")
    print(f"wall time {report['wall_s']:.1f} s")
    return 0


def cmd_compile(args: argparse.Namespace) -> int:
    from haptics.physics import PhysicsConfig
    from haptics.physics.compile import cache_path, compile_physics, provenance, save_table

    obj = _physical_object(args)
    config = PhysicsConfig()
    prov = provenance(obj, config, args.runs, args.seed, args.hand)
    out = check_writable(args.out or cache_path(prov), "table (--out)")
    with progress_bar(_pairs(obj, args.hand) * args.runs, f"compile {obj.name}", not args.quiet) as tick:
        table, report = compile_physics(obj, args.runs, args.seed, config, progress=tick, hand=args.hand)
    save_table(table, report, out)
    report["path"] = str(out)
    if args.json:
        print(json.dumps(report))
        return 0
    print(
        f"{obj.name}: {report['pairs']} state-action pairs x {args.runs} runs,"
        f" {report['flagged']} flagged, {report['wall_s']:.1f} s"
    )
    for f in report["flags"][:20]:
        print(f"  state {f['state']} {f['action']}: {', '.join(f['why'])}")
    print(f"table written to {out}")
    return 0


# -- the rest -------------------------------------------------------------------------------------


def cmd_plot(args: argparse.Namespace) -> int:
    from haptics.recording import plot_recording

    if args.recording.is_dir():
        raise UsageError(f"{args.recording}: a folder, not a recording")
    if not args.recording.is_file():
        raise UsageError(f"{args.recording}: no such recording")
    out = _check_figure(args.out or args.recording.with_suffix(".png"), "figure (--out)")
    written = plot_recording(args.recording, out)
    print(f"summary of {args.recording} written to {written}")
    return 0


OBJECT_HELP = (
    "cube, cuboid, XxYxZ (unit cells), a polycube (L, T, U, stairs) or a mesh file (STL, OBJ, PLY, OFF, GLB, MJCF); "
    "default cube"
)


def cmd_mesh_info(args: argparse.Namespace) -> int:
    import numpy as np

    from haptics.objects.landmarks import draw_landmarks
    from haptics.objects.mesh import read_mesh
    from haptics.physics.surface import HEADINGS, SPOTS
    from studies.describe import describe_read

    png = _check_figure(args.png, "picture (--png)") if args.png is not None else None
    read = read_mesh(args.mesh, args.scale, args.units, args.repair, args.piece)
    report = describe_read(read)
    if png is not None:
        from studies.mesh_picture import draw_object

        if not 0 <= args.landmarks <= read.obj.n_locations:
            raise UsageError(f"--landmarks {args.landmarks}: the object has {read.obj.n_locations} locations")
        landmarks = draw_landmarks(read.obj.n_locations, args.landmarks, np.random.default_rng(args.seed))
        draw_object(read.obj, png, landmarks, original=read.file_in_cells(), repairs=read.steps)
    if args.json:
        print(json.dumps(report.as_dict()))
        return 0
    size = " x ".join(f"{s:g}" for s in report.size_cells)
    cm = " x ".join(f"{s:g}" for s in report.size_cm)
    source = "" if report.source == "mesh" else f" ({report.source})"
    print(f"{report.path}: {report.vertices} vertices, {report.faces} faces{source}, watertight: {report.watertight}")
    print(f"  scale: {report.cells_per_unit:g} cells per file unit ({report.scale_from}); size {size} cells = {cm} cm")
    for step in report.repairs:
        moved = f", within {step['deviation']:.3f} cells of the file" if step["deviation"] > 0 else ""
        volume = f", volume {100 * step['volume_change']:+.1f} %" if step["volume_change"] is not None else ""
        print(f"  repair: {step['name']}: {step['detail']}{moved}{volume}")
    if png is not None:
        print(f"  picture: {png}")
    shape = "convex" if report.convex else "concave"
    if report.kind == "curved":
        print(f"  object: curved (not made of unit cells), {shape}, {report.final_faces} faces")
        print(f"  collision: {report.collision}")
        print(f"  locations: {report.locations} surface patches of about one cell")
        tried = " of them" if report.rest_tried == report.locations else f" of {report.rest_tried} tried"
        where = "at their middles" if report.rest_middles else f"at one of {SPOTS} spots each, none at a middle"
        print(
            f"  the palm rests on {report.reachable_locations}{tried} ({where}, at up to {HEADINGS} headings, "
            "put down in MuJoCo: the test explore uses)"
        )
        note_ = f"; {report.symmetry_note}" if report.symmetry_note else ""
        print(f"  symmetries (axis-aligned proper rotations): {report.symmetries}{note_}")
        return 0
    print(f"  object: {report.kind} of {report.cells} cells, {shape}")
    print(f"  collision: {report.collision}")
    print(f"  locations: {report.locations} unit squares, {report.reachable_locations} reachable by the hand")
    print(f"  hand states from the RL start: {report.states}; symmetries (proper rotations): {report.symmetries}")
    return 0


def _check_ray(address: str) -> None:
    """``--ray`` refused up front: Ray missing, or a cluster's address that answers nothing."""
    import importlib.util
    import socket

    if importlib.util.find_spec("ray") is None:
        raise UsageError("--ray needs Ray, which is not installed: pip install 'haptic-exploration[ray]'")
    if address in ("local", "auto") or address.startswith("ray://"):
        return
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise UsageError(f"--ray {address!r}: give a cluster's HOST:PORT (its GCS address), auto or local")
    try:
        socket.create_connection((host, int(port)), timeout=3).close()
    except OSError as e:
        raise UsageError(f"--ray {address}: nothing answers there ({e.strerror or e}); is the cluster up?") from None


def _backend(args: argparse.Namespace) -> str:
    """``studies.sweep.run_sweep``'s backend of ``--ray`` (checked first): local without it."""
    if args.ray is None:
        return "local"
    _check_ray(args.ray)
    return "ray-local" if args.ray == "local" else f"ray:{args.ray}"


def cmd_reproduce(args: argparse.Namespace) -> int:
    from haptics.physics import physics_table
    from studies.reproduce import FULL, QUICK, plan, reproduce, total_cost

    scale = QUICK if args.quick else FULL
    backend = _backend(args)
    out = check_directory(args.out or Path("runs") / ("reproduce-quick" if args.quick else "reproduce"))
    runs = plan(scale, args.learner)
    for name in sorted({r.params["object"] for r in runs if r.params["world"] == "table"}):
        physics_table(parse_object(name), log=lambda msg: print(f"haptics: {msg}", file=sys.stderr))
    log = note if not args.quiet else (lambda msg: print(msg, file=sys.stderr))
    with progress_bar(round(total_cost(runs)), f"reproduce ({len(runs)} runs)", not args.quiet) as tick:
        path, sweep = reproduce(
            out, scale, backend, args.workers, progress=lambda c: tick(round(c)), log=log, runs=runs
        )
    print(path.read_text().split("## Figures")[0].rstrip())
    print(f"\nwritten to {out}: REPORT.md, results.csv, claims.json, figures, runs/")
    return 1 if sweep.failed else 0


# -- identify -----------------------------------------------------------------------------------


def _distinct_objects(names: Sequence[str]) -> None:
    """Refuse a set that names one object twice, under the same name or another (``cube`` and
    ``2x2x2``; a mesh file by two paths): objects are compared by what they are."""
    seen: dict[object, str] = {}
    for name in names:
        if name.startswith("corpus:"):
            key: object = ("corpus", name)
        elif is_mesh_path(name):
            key = ("mesh", Path(name).expanduser().resolve())
        else:
            obj = parse_object(name)
            key = (type(obj).__name__, obj.name)
        if key in seen:
            same = (
                f"{seen[key]!r} and {name!r} are the same object" if seen[key] != name else f"{name!r} is given twice"
            )
            raise UsageError(f"--objects names one object twice: {same}")
        seen[key] = name


IDENTIFY_MODELS = Path("runs") / "identify" / "models"
"""Where ``haptics identify`` keeps the objects' models (reused by later runs of the same set)."""


def cmd_identify(args: argparse.Namespace) -> int:
    from learning.identify import IdentifyConfig
    from studies.identify import (
        SETS,
        IdentifySpec,
        accuracy_figure,
        ceiling,
        learn_models,
        run_trials,
        summarise,
        summary_table,
    )

    objects = tuple(args.objects) if args.objects else SETS[args.set]
    _distinct_objects(objects)
    policies = ("random", "active") if args.policy == "both" else (args.policy,)
    config = IdentifyConfig(
        learner=learner_config(args.learner),
        explore_steps=args.explore_steps,
        calibration_steps=args.calibration_steps,
        calibration_restart=args.max_steps,  # the calibration walk starts afresh as often as trials do
        threshold=args.threshold,
        evidence=args.evidence,
        localisation=args.localisation,
        max_steps=args.max_steps,
        lift_every=args.lift_every,
    )
    spec = IdentifySpec(
        objects,
        args.hand,
        args.world,
        args.landmarks,
        args.trials,
        args.model_seed,
        config,
        args.trial_world,
        args.pose,
        args.trial_seed,
        args.noise,
    )
    if args.out is not None:
        check_writable(args.out, "result (--out)")
    if args.figure is not None:
        _check_figure(args.figure, "figure (--figure)")
    recorded = objects.index(args.record_object) if args.record_object in objects else None
    if args.record_object is not None and recorded is None:
        raise UsageError(f"--record-object {args.record_object!r} is not in the set: {', '.join(objects)}")
    if args.no_cache and args.models is not None:
        raise UsageError("--no-cache keeps no models, so --models would be ignored: give one or the other")
    models_dir = None if args.no_cache else check_directory(args.models or IDENTIFY_MODELS, "models folder (--models)")
    _check_record(args)
    backend = _backend(args)
    log = (lambda m: None) if args.quiet else (lambda m: note(f"haptics identify: {m}"))
    properties = {"objects": list(objects), "hand": spec.hand, "world": spec.world, "landmarks": spec.landmarks}
    recorder = _recorder(args, "identify", {**properties, "policy": policies[0], "recorded": objects[recorded or 0]})
    summaries = {}
    with _recording(recorder):
        with progress_bar(len(objects), "learn the objects", not args.quiet, unit="object") as tick:
            models = learn_models(spec, models_dir, tick, log, args.workers or cores(), backend)
        limit = ceiling(spec)
        for policy in policies:
            run = dataclasses.replace(spec, config=dataclasses.replace(config, policy=policy))
            watch = recorder if policy == policies[0] else None
            with progress_bar(len(objects) * spec.trials, f"identify ({policy})", not args.quiet, unit="trial") as tick:
                summaries[policy] = summarise(run, run_trials(run, models, tick, watch, recorded or 0), limit)
    result = {"policies": summaries}
    if args.out is not None:
        _write_json(args.out, result)
    if args.figure is not None:
        accuracy_figure([(p, s) for p, s in summaries.items()], args.figure)
    if args.json:
        print(json.dumps(result))
    else:
        print("\n\n".join(summary_table(s) for s in summaries.values()))
        if args.figure is not None:
            print(f"figure written to {args.figure}")
        if recorder is not None:
            print(f"recording written to {recorder.path} (open it with: rerun {recorder.path})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="haptics", description="Haptic exploration of objects by a palm/finger hand.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def mesh_scale(p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--scale",
            type=real_in(0.0, 1e9, low_open=True),
            help="mesh objects: cells (5 cm) per file unit (default: see --units)",
        )
        p.add_argument(
            "--units",
            choices=("m", "cm", "mm", "in"),
            help="mesh objects: the file's units (default: the one that makes its size plausible, metres first)",
        )
        p.add_argument(
            "--repair",
            choices=REPAIR_LEVELS,
            default=DEFAULT_REPAIR,
            help="mesh objects: none (lossless fixes only), safe (plus filling holes, joining overlapping parts, "
            "decimating) or full (plus a watertight remesh of what stays open); default full",
        )
        p.add_argument(
            "--piece",
            type=count_in(1, 1_000_000),
            help="mesh files of several separate objects: which one (default 1, the largest)",
        )

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--object", default="cube", help=OBJECT_HELP)
        p.add_argument("--hand", default="articulated", choices=sorted(HANDS), help="default articulated")
        mesh_scale(p)

    def learner(p: argparse.ArgumentParser, side: bool = True) -> None:
        p.add_argument("--learner", default="msom", choices=LEARNERS, help="sequence learner (default msom)")
        if side:
            p.add_argument(
                "--map-side",
                type=count_in(1, 200),
                default=None,
                help="N: N x N MSOM units, or N^2 Hopfield units or clones (default 10; 20 for the clone HMM)",
            )

    def record(p: argparse.ArgumentParser) -> None:
        p.add_argument("--record", type=Path, metavar="PATH.rrd", help="write a rerun recording of the run")

    def outputs(p: argparse.ArgumentParser, progress: bool = True) -> None:
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        if progress:
            p.add_argument("--quiet", action="store_true", help="no progress bar")

    def checkpoints(p: argparse.ArgumentParser, folder: str) -> None:
        p.add_argument("--resume", type=Path, metavar="DIR", help=f"continue the interrupted run in this {folder}")
        p.add_argument(
            "--checkpoint-every",
            type=real_in(0.0, 1e7),
            default=CHECKPOINT_EVERY,
            help="seconds between checkpoints (120; 0: after every step)",
        )

    ex = sub.add_parser("explore", help="explore an object and score the learner's place code")
    common(ex)
    ex.add_argument("--landmarks", type=landmark_count, default=0, help="tactile landmarks: a count or 'all'")
    ex.add_argument("--steps", type=positive_count, default=20_000, help="exploration steps (default 20000)")
    ex.add_argument("--seed", type=seed_number, default=0, help="first seed (default 0)")
    ex.add_argument(
        "--seeds", type=count_in(1, MAX_SEEDS), default=1, help="number of seeds from --seed on (default 1)"
    )
    ex.add_argument("--world", default="reference", help=f"one of {', '.join(WORLDS)} (default reference)")
    ex.add_argument("--window", type=positive_count, default=1_000, help="P_max sliding window phi (default 1000)")
    ex.add_argument("--heldout-steps", type=non_negative_count, default=1_000, help="held-out steps (default 1000)")
    ex.add_argument(
        "--nu", type=real_in(0.0, 1000.0, low_open=True), default=10.0, help="MSOM activity sharpness nu (default 10)"
    )
    ex.add_argument(
        "--object-pose", metavar="random|X,Y,Z,RX,RY,RZ", help="stand the object here (m, degrees; mujoco world)"
    )
    ex.add_argument(
        "--heldout-pose", metavar="same|random|X,Y,Z,RX,RY,RZ", help="the held-out phase's pose (default: same)"
    )
    ex.add_argument(
        "--frame",
        default="object",
        choices=("object", "world"),
        help="x(t) as felt (object, default), or plus the palm's world-frame position (world: a control)",
    )
    learner(ex)
    ex.add_argument("--out", type=Path, help="also write the JSON result to this file")
    ex.add_argument(
        "--checkpoint",
        metavar="DIR|none",
        help=f"checkpoint into DIR (none: never; default: a folder of {EXPLORE_CHECKPOINTS}/ for runs on the mujoco "
        f"world of {LONG_EXPLORE} seed-steps or more)",
    )
    checkpoints(ex, "checkpoint folder")
    ex.add_argument(
        "--workers",
        type=count_in(1, 1024),
        help="processes the seeds are split over, one per core at most (default 1); the same figures, "
        "no recording and no checkpoint",
    )
    record(ex)
    outputs(ex)
    ex.set_defaults(run=cmd_explore)

    gr = sub.add_parser("graph", help="the reference state graph reachable from the RL start")
    common(gr)
    outputs(gr)
    gr.set_defaults(run=cmd_graph)

    re = sub.add_parser("reach", help="goal-oriented learning on the learner (Algorithm 1) against the baseline")
    re.add_argument("--object", default="cube", help=OBJECT_HELP)
    mesh_scale(re)
    re.add_argument("--world", default="reference", help=f"one of {', '.join(WORLDS)} (default reference)")
    re.add_argument("--landmarks", type=landmark_count, default=0, help="tactile landmarks: a count or 'all'")
    re.add_argument("--mode", default="paper", choices=MODES, help="default paper")
    re.add_argument("--seeds", type=count_in(1, MAX_SEEDS), default=30, help="number of seeds (default 30)")
    re.add_argument("--seed", type=seed_number, default=0, help="first seed (default 0)")
    re.add_argument("--epochs", type=positive_count, default=50_000, help="epochs, stage 1 included (default 50000)")
    re.add_argument("--representation-epochs", type=non_negative_count, default=50, help="stage 1 epochs (default 50)")
    learner(re)
    re.add_argument("--out", type=Path, help="output folder (default runs/reach/...)")
    checkpoints(re, "output folder")
    record(re)
    outputs(re)
    re.set_defaults(run=cmd_reach)

    ck = sub.add_parser("check-physics", help="agreement of the MuJoCo hand with the reference rules")
    common(ck)
    ck.add_argument("--walk", type=non_negative_count, default=2_000, help="random-walk actions (default 2000)")
    ck.add_argument("--seed", type=seed_number, default=0, help="seed of the walk (default 0)")
    record(ck)
    outputs(ck)
    ck.set_defaults(run=cmd_check_physics)

    co = sub.add_parser("compile", help="run every state-action pair through MuJoCo into a cached table")
    common(co)
    co.add_argument(
        "--runs", type=count_in(1, 1000), default=3, help="runs per pair: the nominal start, then perturbed"
    )
    co.add_argument("--seed", type=seed_number, default=0, help="seed of the perturbations (default 0)")
    co.add_argument("--out", type=Path, help="table file (default: the cache that --world table reads)")
    outputs(co)
    co.set_defaults(run=cmd_compile)

    rp = sub.add_parser("reproduce", help="the paper's experiments in one sweep, with REPORT.md")
    rp.add_argument("--quick", action="store_true", help="10 seeds, short runs: the same code paths in minutes")
    rp.add_argument("--out", type=Path, help="output folder (default runs/reproduce or runs/reproduce-quick)")
    rp.add_argument("--ray", metavar="ADDRESS|local", help="run on Ray: a cluster's address (or auto), or local")
    rp.add_argument("--workers", type=count_in(1, 1024), help="parallel runs (default: all cores)")
    rp.add_argument("--quiet", action="store_true", help="no progress bar")
    learner(rp, side=False)
    rp.set_defaults(run=cmd_reproduce)

    mi = sub.add_parser("mesh-info", help="what the project will do with a mesh file")
    mi.add_argument("mesh", type=Path, metavar="PATH", help="STL, OBJ, PLY, OFF, GLB/glTF or an MJCF object model")
    mesh_scale(mi)
    mi.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    mi.add_argument(
        "--png",
        type=Path,
        metavar="OUT",
        help="draw the object as the hand will know it: its locations, landmarks, collision parts, what repair changed",
    )
    mi.add_argument(
        "--landmarks", type=count_in(0, 100_000), default=4, help="landmarks drawn in the picture (default 4)"
    )
    mi.add_argument("--seed", type=seed_number, default=0, help="seed of the landmarks drawn (default 0)")
    mi.set_defaults(run=cmd_mesh_info)

    idf = sub.add_parser("identify", help="learn a set of objects, then tell which one is under the hand")
    idf.add_argument(
        "--set",
        default="distinct",
        choices=("distinct", "similar", "corpus77", "corpus-aside"),
        help="object set (default distinct; docs/identify.md lists them)",
    )
    idf.add_argument("--objects", nargs="+", metavar="OBJECT", help="objects instead of a set (" + OBJECT_HELP + ")")
    idf.add_argument("--hand", default="articulated", choices=sorted(HANDS), help="default articulated")
    idf.add_argument("--world", default="table", choices=WORLDS, help="default table (the physics-checked tables)")
    idf.add_argument(
        "--trial-world", choices=WORLDS, help="the trials' world (default --world's): mujoco for the live physics"
    )
    idf.add_argument(
        "--pose", default="random", choices=("random", "same"), help="mujoco trials: each object's pose (random)"
    )
    idf.add_argument(
        "--landmarks", type=count_in(0, 100_000), default=4, help="tactile landmarks per object (default 4)"
    )
    idf.add_argument("--trials", type=count_in(1, 100_000), default=30, help="trials per object (default 30)")
    idf.add_argument(
        "--trial-seed", type=seed_number, default=0, help="first trial seed (default 0: seeds 0 .. trials - 1)"
    )
    idf.add_argument("--policy", default="both", choices=("random", "active", "both"), help="default both")
    idf.add_argument("--learner", default="clone", choices=LEARNERS, help="the objects' models (default clone)")
    idf.add_argument("--explore-steps", type=positive_count, default=3_000, help="steps exploring each object (3000)")
    idf.add_argument(
        "--calibration-steps", type=positive_count, default=50_000, help="tries counting outcomes per object (50000)"
    )
    idf.add_argument(
        "--threshold",
        type=real_in(0.0, 1.0, True, True),
        default=0.9999,
        help="belief at which a trial decides (0.9999)",
    )
    idf.add_argument(
        "--evidence",
        type=real_in(0.0, 1.0, low_open=True),
        default=0.5,
        help="weight of one try's evidence in the belief, in (0, 1] (0.5; 1: Bayes)",
    )
    idf.add_argument(
        "--localisation",
        type=real_in(0.0, 1.0),
        default=0.5,
        help="share of the learner's prediction against the object's outcome frequencies, in [0, 1] (0.5)",
    )
    idf.add_argument(
        "--max-steps",
        type=count_in(1, 1_000_000),
        default=300,
        help="tries at most per trial, and between fresh starts of the calibration walk (300)",
    )
    idf.add_argument(
        "--lift-every",
        type=count_in(0, 1_000_000),
        default=50,
        metavar="K",
        help="lift the hand and put it down elsewhere every K tries (50; 0: only at dead ends)",
    )
    idf.add_argument("--model-seed", type=seed_number, default=0, help="seed of the objects' landmarks and models")
    idf.add_argument(
        "--noise",
        type=real_in(0.0, 1000.0),
        default=0.0,
        metavar="LEVEL",
        help="noise on what the hand senses on the mujoco world, in levels of haptics.physics.noise.UNIT (0)",
    )
    idf.add_argument(
        "--workers",
        type=count_in(1, 4096),
        help="processes learning the objects' models, an object each (default: this process's cores)",
    )
    idf.add_argument(
        "--ray", metavar="ADDRESS", help="learn the models as Ray tasks: a cluster's HOST:PORT, auto, or local"
    )
    idf.add_argument("--models", type=Path, help=f"models' folder (default {IDENTIFY_MODELS})")
    idf.add_argument("--no-cache", action="store_true", help="learn the models afresh and keep them nowhere")
    idf.add_argument("--out", type=Path, help="write the result as JSON here")
    idf.add_argument("--figure", type=Path, metavar="PNG", help="draw accuracy against tries here")
    record(idf)
    idf.add_argument(
        "--record-object", metavar="OBJECT", help="the object whose first trial is recorded (default the first)"
    )
    outputs(idf)
    idf.set_defaults(run=cmd_identify)

    pl = sub.add_parser("plot", help="a PNG summary of a recording (hit map, unit-location map, curves)")
    pl.add_argument("recording", type=Path, metavar="PATH.rrd", help="a recording made with --record")
    pl.add_argument("--out", type=Path, help="the PNG (default: PATH.png)")
    pl.set_defaults(run=cmd_plot)
    return parser


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt


def _warn(command: str, message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as one line in the tool's words: ``haptics COMMAND: warning: ...``."""
    text = " ".join(str(message).split())
    print(f"haptics {command}: warning: {text}", file=sys.stderr if file is None else file)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    import torch

    from haptics.objects.repair import ignore_trimesh_arithmetic

    torch.set_num_threads(int(os.environ.get(THREADS_ENV, "1")))
    # SIGTERM ends a run as Ctrl-C does: files are closed whole. A job started in the background
    # by a non-interactive shell inherits SIGINT ignored, and Python then never raises
    # KeyboardInterrupt; a run must stop cleanly on SIGINT all the same.
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGTERM, signal.SIGINT)}
    signal.signal(signal.SIGTERM, _terminate)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = functools.partial(_warn, args.command)
            ignore_trimesh_arithmetic()
            return args.run(args)
    except (UsageError, *USER_ERRORS) as e:
        print(f"haptics {args.command}: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"haptics {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:  # as they were (main may be called in a process that goes on: a test, a notebook)
        for sig, handler in previous.items():
            signal.signal(sig, handler)


if __name__ == "__main__":
    sys.exit(main())
