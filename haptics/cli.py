"""The ``haptics`` command: the one place where command lines become configurations."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import signal
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from haptics.box import BadObject, Box, parse_object
from haptics.compile import BadTable
from haptics.patches import PatchedMesh
from haptics.physics import HandTooLarge
from haptics.rules import HANDS, rules_for
from haptics.scene import BadScene
from haptics.table import compile_rules
from haptics.worlds import PHYSICAL_HANDS, WORLDS, world_factory
from learning.checkpoint import BadCheckpoint
from learning.clone import CloneConfig
from learning.hopfield import HopfieldConfig
from learning.learner import LEARNERS

EXIT_USAGE = 2
"""Exit code for bad input (as argparse uses)."""


class UsageError(Exception):
    """Bad command-line input, reported in one line with exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage dump
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _whole(text: str, minimum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
    return value


def _positive(text: str) -> int:
    return _whole(text, 1)


def _non_negative(text: str) -> int:
    return _whole(text, 0)


def _landmark_count(text: str) -> int | str:
    return "all" if text.strip().lower() == "all" else _non_negative(text)


def _box(spec: str, scale: float | None = None, units: str | None = None) -> Box | PatchedMesh:
    try:
        return parse_object(spec, scale=scale, units=units)
    except BadObject as e:
        raise UsageError(str(e)) from e


def _ruled(box: Box | PatchedMesh, command: str) -> Box:
    """``box`` for a command that needs the reference rules, which curved objects do not have."""
    if isinstance(box, PatchedMesh):
        raise UsageError(
            f"the {box.name} object is curved: it has no reference rules, so `haptics {command}` does not apply "
            "to it; explore it with `haptics explore --world mujoco`"
        )
    return box


def _resolve_landmarks(box: Box, k: int | str) -> int:
    if k == "all":
        return box.n_locations
    assert isinstance(k, int)
    if k > box.n_locations:
        raise UsageError(f"--landmarks {k} is more than the {box.n_locations} locations of the {box.name} box")
    return k


@contextlib.contextmanager
def _progress(total: int, desc: str, enabled: bool) -> Iterator:
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit="step", disable=not enabled or None, file=sys.stderr, leave=False)
    try:
        yield bar.update
    finally:
        bar.close()


def _recorder(args: argparse.Namespace, command: str, properties: dict):
    """The run's ``Recorder`` when ``--record`` is given (its path checked now, before the run)."""
    if getattr(args, "record", None) is None:
        return None
    from haptics.recording import BadRecordingPath, Recorder

    try:
        return Recorder(args.record, command, properties)
    except BadRecordingPath as e:
        raise UsageError(str(e)) from e


@contextlib.contextmanager
def _recording(recorder) -> Iterator[None]:
    """Close the recording whole however the run ends (Ctrl-C and SIGTERM included)."""
    try:
        yield
    finally:
        if recorder is not None:
            recorder.close()


def _write_json(path: Path, data: dict) -> None:
    """Write atomically: a reader never sees half a file, and an old file survives a failure."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    os.replace(tmp, path)


def _check_world(world: str, hand: str, box=None) -> None:
    if isinstance(box, PatchedMesh) and world != "mujoco":
        raise UsageError(
            f"the {box.name} object is curved: there are no reference rules or tables for it, "
            "so it is explored on the physics world only; give --world mujoco"
        )
    if world not in WORLDS:
        raise UsageError(f"unknown world {world!r}; worlds are {', '.join(WORLDS)}")
    if world != "reference" and hand not in PHYSICAL_HANDS:
        raise UsageError(f"the {world} world has the {' and '.join(PHYSICAL_HANDS)} hand only, not {hand!r}")


def cmd_explore(args: argparse.Namespace) -> int:
    from learning.explore import BadConfig, ExploreConfig, explore
    from learning.msom import MSOMConfig
    from learning.report import explore_summary, explore_table

    box = _box(args.object, args.scale, args.units)
    k = _resolve_landmarks(box, args.landmarks)
    _check_world(args.world, args.hand, box)
    if args.out is not None and args.out.is_dir():
        raise UsageError(f"--out {args.out} is a directory; give a file name")
    try:
        config = ExploreConfig(
            steps=args.steps,
            window=args.window,
            heldout_steps=args.heldout_steps,
            msom=MSOMConfig(nu=args.nu, side=args.map_side),
            learner=args.learner,
            hopfield=HopfieldConfig(units=args.map_side**2),
            clone=CloneConfig(units=args.map_side**2),
        )
    except (BadConfig, ValueError) as e:
        raise UsageError(str(e)) from e
    seeds = list(range(args.seed, args.seed + args.seeds))
    made = []
    placement, heldout_placement = _placements(args)
    factory = world_factory(box, args.hand, args.world, k, placement, args.frame)
    context = {
        "object": box.name,
        "locations": box.n_locations,
        "hand": args.hand,
        "landmarks": k,
        "world": args.world,
        "frame": args.frame,
        "object_pose": None if placement is None else _pose_text(placement),
        "heldout_pose": None if heldout_placement is None else _pose_text(heldout_placement),
    }
    recorder = _recorder(args, "explore", {**context, "seeds": seeds, "config": dataclasses.asdict(config)})

    def make_world(rngs: list[np.random.Generator]):
        made.append(factory(rngs))
        if recorder is not None:
            recorder.attach(made[-1])
            recorder.chance(1.0 / box.n_locations, float(made[-1].surface.geodesic.mean()))
        return made[-1]

    started = time.perf_counter()
    total = args.steps + args.heldout_steps
    with _recording(recorder), _progress(total, f"explore {box.name} x{len(seeds)} seeds", not args.quiet) as tick:
        moved = None if heldout_placement is None else (lambda world: world.set_placement(heldout_placement))
        result = explore(make_world, seeds, config, progress=tick, observer=recorder, before_heldout=moved)
        if recorder is not None:
            recorder.snapshot(result.hit_map[recorder.hand], args.steps + args.heldout_steps - 1)
    summary = explore_summary(result, context)
    summary["wall_s"] = time.perf_counter() - started
    stats = getattr(made[0], "stats", None)
    if stats is not None:
        summary["physics"] = dataclasses.asdict(stats)
    if args.out is not None:
        _write_json(args.out, summary)
    if args.json:
        print(json.dumps(summary))
    else:
        print(explore_table(summary))
        print(f"wall time {summary['wall_s']:.1f} s" + (f"; result written to {args.out}" if args.out else ""))
        if recorder is not None:
            print(f"recording written to {recorder.path} (open it with: rerun {recorder.path})")
    return 0


def _placements(args: argparse.Namespace):
    """The object's pose (None: at the origin) and, when it differs, the held-out phase's."""
    from haptics.physics import Placement

    def read(text: str | None, draw: int):
        if text is None or text == "same":
            return None
        if text == "random":
            return Placement.random(np.random.default_rng([args.seed, draw]))
        try:
            return Placement.parse(text)
        except ValueError as e:
            raise UsageError(str(e)) from e

    if (args.object_pose or args.heldout_pose or args.frame != "object") and args.world != "mujoco":
        raise UsageError("--object-pose, --heldout-pose and --frame world need --world mujoco")
    first = read(args.object_pose, 1)
    if args.heldout_pose in (None, "same"):
        return first, None
    return first, read(args.heldout_pose, 2) or Placement()


def _pose_text(p) -> str:
    from scipy.spatial.transform import Rotation

    angles = Rotation.from_matrix(p.rot).as_euler("xyz", degrees=True)
    return ",".join(f"{v:.4f}" for v in (*p.pos, *angles))


def graph_summary(box: Box, hand: str) -> dict:
    """The reference state graph reachable from the RL start, as ``haptics graph --json`` prints it."""
    table = compile_rules(rules_for(hand, box))
    names = table.actions.names
    transitions = [
        [s, names[a], int(table.next[s, a])]
        for s in range(table.n_states)
        for a in range(len(names))
        if table.next[s, a] >= 0
    ]
    return {
        "object": box.name,
        "hand": hand,
        "actions": list(names),
        "states": [table.describe_state(s) for s in range(table.n_states)],
        "transitions": transitions,
        "locations": [{"id": loc.id, "face": loc.face, "u": loc.u, "v": loc.v} for loc in box.locations],
        "geodesic": box.geodesic().tolist(),
        "start": table.start,
        "goal": table.goal,
        "shortest": [names[a] for a in table.shortest_to_goal()],
    }


def cmd_graph(args: argparse.Namespace) -> int:
    box = _ruled(_box(args.object, args.scale, args.units), "graph")
    graph = graph_summary(box, args.hand)
    if args.json:
        print(json.dumps(graph))
        return 0
    kinds: dict[str, int] = {}
    for s in graph["states"]:
        kinds[s["kind"]] = kinds.get(s["kind"], 0) + 1
    n_pairs = len(graph["states"]) * len(graph["actions"])
    print(f"{box.name} box, {args.hand} hand: {box.n_locations} locations, {len(graph['states'])} reachable states")
    print("  states by kind: " + ", ".join(f"{k} {n}" for k, n in kinds.items()))
    print(f"  allowed state-action pairs: {len(graph['transitions'])} of {n_pairs}")
    goal = box.locations[graph["goal"]]
    print(f"  RL start: state {graph['start']} ({box.locations[graph['states'][graph['start']]['location']].name})")
    print(f"  RL goal: location {goal.id} {goal.name}")
    print(f"  shortest legal sequence ({len(graph['shortest'])} actions): {' '.join(graph['shortest'])}")
    return 0


def _default_reach_dir(box: Box, args: argparse.Namespace, k: int) -> Path:
    return Path("runs") / "reach" / f"{box.name}-{args.world}-{args.mode}-k{k}-s{args.seed}x{args.seeds}-e{args.epochs}"


def cmd_reach(args: argparse.Namespace) -> int:
    from learning import checkpoint as ckpt
    from learning.msom import MSOMConfig
    from learning.reach import BadReachConfig, ReachConfig

    if args.resume is not None:
        meta = ckpt.read_meta(args.resume)
        context, config, out = meta["context"], ckpt.config_of(meta), args.resume
        if context.get("complete"):
            raise UsageError(f"{out}: that run has finished; its results are in {out / 'summary.json'}")
        box = _ruled(_box(context["object_spec"], context.get("object_scale"), context.get("object_units")), "reach")
        k, world_name, seeds = context["landmarks"], context["world"], meta["seeds"]
    else:
        box = _ruled(_box(args.object, args.scale, args.units), "reach")
        k = _resolve_landmarks(box, args.landmarks)
        world_name, seeds = args.world, list(range(args.seed, args.seed + args.seeds))
        try:
            config = ReachConfig(
                epochs=args.epochs,
                representation_epochs=args.representation_epochs,
                mode=args.mode,
                msom=MSOMConfig(side=args.map_side, decay_steps=2_500),
                learner=args.learner,
                hopfield=HopfieldConfig(units=args.map_side**2),
                clone=CloneConfig(units=args.map_side**2),
            )
        except BadReachConfig as e:
            raise UsageError(str(e)) from e
        out = args.out or _default_reach_dir(box, args, k)
        if (out / ckpt.META).exists():
            raise UsageError(f"{out} already holds a run; resume it with --resume {out} or choose another --out")
        context = {
            "object": box.name,
            "object_spec": args.object,
            "object_scale": args.scale,
            "object_units": args.units,
            "hand": "articulated",
            "world": world_name,
            "landmarks": k,
            "mode": args.mode,
            "learner": args.learner,
            "map_side": args.map_side,
            "epochs": args.epochs,
            "representation_epochs": args.representation_epochs,
            "seeds": seeds,
        }
    _check_world(world_name, "articulated")
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / ".writable").touch()
        (out / ".writable").unlink()
    except OSError as e:
        raise UsageError(f"cannot write to {out}: {e}") from e
    recorder = _recorder(args, "reach", {**context, "config": dataclasses.asdict(config)})
    with _recording(recorder):
        return _run_reach(args, box, k, world_name, seeds, config, context, out, recorder)


def _run_reach(args, box, k, world_name, seeds, config, context, out, recorder) -> int:
    import signal

    from learning import checkpoint as ckpt
    from learning import fused
    from learning.plots import reach_figure
    from learning.reach import new_state, random_walk_with_memory, run
    from learning.report import reach_summary, reach_table
    from learning.seeding import streams

    started = time.perf_counter()
    make_world = world_factory(box, "articulated", world_name, k)
    world = make_world([streams(s).landmarks for s in seeds])
    world.reset("rl")
    if recorder is not None:
        recorder.attach(world, motions=False)
    state = new_state(world, seeds, config)
    if args.resume is not None:
        ckpt.load_into(state, world, out)
    can_save = hasattr(world, "snapshot")
    context["engine"] = "compiled" if fused.usable(world) and config.learner == "msom" else "torch"
    stopping = {"flag": False}

    def on_signal(signum, frame):
        stopping["flag"] = True

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    last_save = [time.perf_counter()]

    def maybe_save(st) -> None:
        if can_save and time.perf_counter() - last_save[0] >= args.checkpoint_every:
            ckpt.save(st, world, out, context)
            last_save[0] = time.perf_counter()

    total = len(seeds) * config.epochs
    try:
        with _progress(total, f"reach {box.name} x{len(seeds)} seeds", not args.quiet) as tick:
            tick(int(np.minimum(state.epoch, config.epochs).sum()))
            result = run(state, world, progress=tick, checkpoint=maybe_save, stop=lambda: stopping["flag"])
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if stopping["flag"]:
        if not can_save:
            print(f"haptics reach: interrupted; the {world_name} world cannot be checkpointed", file=sys.stderr)
            return 130
        ckpt.save(state, world, out, context)
        print(f"haptics reach: interrupted; resume with: haptics reach --resume {out}", file=sys.stderr)
        return 130
    walk_world = "table" if world_name == "table" else "reference"
    walk = world_factory(box, "articulated", walk_world, 0)
    empty = np.random.default_rng(0)
    base_attempts, base_reward = random_walk_with_memory(
        lambda n: walk([empty] * n), seeds, config.epochs, config.max_attempts
    )
    optimum = len(compile_rules(rules_for("articulated", box)).shortest_to_goal())
    context = {**context, "baseline_world": walk_world, "config": dataclasses.asdict(config)}
    if recorder is not None:
        recorder.reach_curves(result.attempts, result.reward, base_attempts, base_reward, optimum)
    summary = reach_summary(result.attempts, result.reward, base_attempts, optimum, context)
    summary["wall_s"] = time.perf_counter() - started
    stages = np.where(np.arange(config.epochs) < config.representation_epochs, 1, 2)
    rows = np.column_stack(
        [
            np.repeat(seeds, config.epochs),
            np.tile(np.arange(1, config.epochs + 1), len(seeds)),
            np.tile(stages, len(seeds)),
            result.attempts.ravel(),
            result.reward.ravel(),
            base_attempts.ravel(),
            base_reward.ravel(),
        ]
    )
    np.savetxt(
        out / "epochs.csv.gz",
        rows,
        fmt="%d",
        delimiter=",",
        header="seed,epoch,stage,attempts,reward,baseline_attempts,baseline_reward",
        comments="",
    )
    title = f"{box.name}, {world_name} world, {k} landmarks, {config.mode} mode, {len(seeds)} seeds"
    reach_figure(result.attempts, result.reward, base_attempts, base_reward, optimum, title, out / "reach.png")
    _write_json(out / "summary.json", summary)
    if can_save:
        ckpt.save(state, world, out, {**context, "complete": True})
    if args.json:
        print(json.dumps(summary))
    else:
        print(reach_table(summary))
        print(f"outputs in {out}: summary.json, epochs.csv.gz, reach.png")
        if recorder is not None:
            print(f"recording written to {recorder.path} (open it with: rerun {recorder.path})")
    return 0


def _physical_box(args: argparse.Namespace) -> Box:
    box = _ruled(_box(args.object, args.scale, args.units), args.command)
    if args.hand not in PHYSICAL_HANDS:
        raise UsageError(f"the physical hand is the {' or '.join(PHYSICAL_HANDS)} one, not {args.hand!r}")
    return box


def cmd_check_physics(args: argparse.Namespace) -> int:
    from haptics.check import check_physics

    box = _physical_box(args)
    pairs = len(compile_rules(rules_for("articulated", box)).states) * 10
    recorder = _recorder(args, "check-physics", {"object": box.name, "walk": args.walk, "seed": args.seed})
    with _recording(recorder), _progress(pairs + args.walk, f"check-physics {box.name}", not args.quiet) as tick:
        report = check_physics(box, args.walk, args.seed, progress=tick, recorder=recorder)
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
    from haptics.compile import cache_path, compile_physics, provenance, save_table
    from haptics.physics import PhysicsConfig

    box = _physical_box(args)
    config = PhysicsConfig()
    out = args.out or cache_path(provenance(box, config, args.runs, args.seed))
    if out.exists() and out.is_dir():
        raise UsageError(f"--out {out} is a directory; give a file name")
    pairs = len(compile_rules(rules_for("articulated", box)).states) * 10 * args.runs
    with _progress(pairs, f"compile {box.name}", not args.quiet) as tick:
        table, report = compile_physics(box, args.runs, args.seed, config, progress=tick)
    save_table(table, report, out)
    report["path"] = str(out)
    if args.json:
        print(json.dumps(report))
        return 0
    print(
        f"{box.name}: {report['pairs']} state-action pairs x {args.runs} runs,"
        f" {report['flagged']} flagged, {report['wall_s']:.1f} s"
    )
    for f in report["flags"][:20]:
        print(f"  state {f['state']} {f['action']}: {', '.join(f['why'])}")
    print(f"table written to {out}")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from haptics.recording import BadRecordingPath, plot_recording

    out = args.out or args.recording.with_suffix(".png")
    try:
        written = plot_recording(args.recording, out)
    except BadRecordingPath as e:
        raise UsageError(str(e)) from e
    print(f"summary of {args.recording} written to {written}")
    return 0


OBJECT_HELP = "cube, cuboid, XxYxZ (unit cells) or a mesh file (STL, OBJ, PLY, GLB); default cube"


def cmd_mesh_info(args: argparse.Namespace) -> int:
    from haptics.mesh import mesh_info

    try:
        report = mesh_info(args.mesh, args.scale, args.units)
    except BadObject as e:
        raise UsageError(str(e)) from e
    if args.json:
        print(json.dumps(report.as_dict()))
        return 0
    size = " x ".join(f"{s:g}" for s in report.size_cells)
    print(f"{report.path}: {report.vertices} vertices, {report.faces} faces, watertight: {report.watertight}")
    print(f"  scale: {report.cells_per_unit:g} cells per file unit; size {size} cells")
    shape = "convex" if report.convex else "concave"
    if report.kind == "curved":
        print(f"  object: curved (not made of unit cells), {shape}")
        print(f"  collision: {report.collision}")
        print(f"  locations: {report.locations} surface patches of about one cell")
        print(f"  the palm rests on {report.reachable_locations} of them (placed there in MuJoCo)")
        note = f"; {report.symmetry_note}" if report.symmetry_note else ""
        print(f"  symmetries (axis-aligned proper rotations): {report.symmetries}{note}")
        return 0
    print(f"  object: {report.kind} of {report.cells} cells, {shape}")
    print(f"  collision: {report.collision}")
    print(f"  locations: {report.locations} unit squares, {report.reachable_locations} reachable by the hand")
    print(f"  hand states from the RL start: {report.states}; symmetries (proper rotations): {report.symmetries}")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from haptics.compile import physics_table
    from haptics.reproduce import FULL, QUICK, plan, reproduce, total_cost
    from learning.sweep import BadSweep

    scale = QUICK if args.quick else FULL
    out = args.out or Path("runs") / ("reproduce-quick" if args.quick else "reproduce")
    backend = "local" if args.ray is None else ("ray-local" if args.ray == "local" else f"ray:{args.ray}")
    runs = plan(scale, args.learner)
    for name in sorted({r.params["object"] for r in runs if r.params["world"] == "table"}):
        physics_table(parse_object(name), log=lambda msg: print(f"haptics: {msg}", file=sys.stderr))
    log = (lambda msg: tqdm_write(msg)) if not args.quiet else (lambda msg: print(msg, file=sys.stderr))
    with _progress(round(total_cost(runs)), f"reproduce ({len(runs)} runs)", not args.quiet) as tick:
        try:
            path, sweep = reproduce(
                out, scale, backend, args.workers, progress=lambda c: tick(round(c)), log=log, runs=runs
            )
        except BadSweep as e:
            raise UsageError(str(e)) from e
    print(path.read_text().split("## Figures")[0].rstrip())
    print(f"\nwritten to {out}: REPORT.md, results.csv, claims.json, figures, runs/")
    return 1 if sweep.failed else 0


def tqdm_write(msg: str) -> None:
    from tqdm import tqdm

    tqdm.write(msg, file=sys.stderr)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="haptics", description="Haptic exploration of objects by a palm/finger hand.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def mesh_scale(p: argparse.ArgumentParser) -> None:
        p.add_argument("--scale", type=float, help="mesh objects: cells per file unit (default: the mesh's own grid)")
        p.add_argument("--units", choices=("m", "cm", "mm"), help="mesh objects: the file's units (a cell is 5 cm)")

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--object", default="cube", help=OBJECT_HELP)
        p.add_argument("--hand", default="articulated", choices=sorted(HANDS), help="default articulated")
        mesh_scale(p)

    def learner(p: argparse.ArgumentParser, side: bool = True) -> None:
        p.add_argument("--learner", default="msom", choices=LEARNERS, help="sequence learner (default msom)")
        if side:
            p.add_argument(
                "--map-side",
                type=_positive,
                default=None,
                help="N: N x N MSOM units, or N^2 Hopfield units or clones (default 10; 20 for the clone HMM)",
            )

    def record(p: argparse.ArgumentParser) -> None:
        p.add_argument("--record", type=Path, metavar="PATH.rrd", help="write a rerun recording of the run")

    def outputs(p: argparse.ArgumentParser, progress: bool = True) -> None:
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        if progress:
            p.add_argument("--quiet", action="store_true", help="no progress bar")

    ex = sub.add_parser("explore", help="explore an object and score the MSOM's place code")
    common(ex)
    ex.add_argument("--landmarks", type=_landmark_count, default=0, help="tactile landmarks: a count or 'all'")
    ex.add_argument("--steps", type=_positive, default=20_000, help="exploration steps (default 20000)")
    ex.add_argument("--seed", type=_non_negative, default=0, help="first seed (default 0)")
    ex.add_argument("--seeds", type=_positive, default=1, help="number of seeds from --seed on (default 1)")
    ex.add_argument("--world", default="reference", help=f"one of {', '.join(WORLDS)} (default reference)")
    ex.add_argument("--window", type=_positive, default=1_000, help="P_max sliding window phi (default 1000)")
    ex.add_argument("--heldout-steps", type=_non_negative, default=1_000, help="held-out steps (default 1000)")
    ex.add_argument("--nu", type=float, default=10.0, help="MSOM activity sharpness nu (default 10)")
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
    record(ex)
    outputs(ex)
    ex.set_defaults(run=cmd_explore)

    gr = sub.add_parser("graph", help="the reference state graph reachable from the RL start")
    common(gr)
    outputs(gr, progress=False)
    gr.set_defaults(run=cmd_graph)

    re = sub.add_parser("reach", help="goal-oriented learning on the MSOM (Algorithm 1) against the baseline")
    re.add_argument("--object", default="cube", help=OBJECT_HELP)
    mesh_scale(re)
    re.add_argument("--world", default="reference", help=f"one of {', '.join(WORLDS)} (default reference)")
    re.add_argument("--landmarks", type=_landmark_count, default=0, help="tactile landmarks: a count or 'all'")
    re.add_argument("--mode", default="paper", choices=("paper", "paper-literal", "improved"), help="default paper")
    re.add_argument("--seeds", type=_positive, default=30, help="number of seeds (default 30)")
    re.add_argument("--seed", type=_non_negative, default=0, help="first seed (default 0)")
    re.add_argument("--epochs", type=_positive, default=50_000, help="epochs, stage 1 included (default 50000)")
    re.add_argument("--representation-epochs", type=_non_negative, default=50, help="stage 1 epochs (default 50)")
    learner(re)
    re.add_argument("--out", type=Path, help="output folder (default runs/reach/...)")
    re.add_argument("--resume", type=Path, help="continue the interrupted run in this folder")
    re.add_argument("--checkpoint-every", type=float, default=120.0, help="seconds between checkpoints")
    record(re)
    outputs(re)
    re.set_defaults(run=cmd_reach)

    ck = sub.add_parser("check-physics", help="agreement of the MuJoCo hand with the reference rules")
    common(ck)
    ck.add_argument("--walk", type=_non_negative, default=2_000, help="random-walk actions (default 2000)")
    ck.add_argument("--seed", type=_non_negative, default=0, help="seed of the walk (default 0)")
    record(ck)
    outputs(ck)
    ck.set_defaults(run=cmd_check_physics)

    co = sub.add_parser("compile", help="run every state-action pair through MuJoCo into a cached table")
    common(co)
    co.add_argument("--runs", type=_positive, default=3, help="runs per pair: the nominal start, then perturbed")
    co.add_argument("--seed", type=_non_negative, default=0, help="seed of the perturbations (default 0)")
    co.add_argument("--out", type=Path, help="table file (default: the cache that --world table reads)")
    outputs(co)
    co.set_defaults(run=cmd_compile)
    rp = sub.add_parser("reproduce", help="the paper's experiments in one sweep, with REPORT.md")
    rp.add_argument("--quick", action="store_true", help="5 seeds, short runs: the same code paths in minutes")
    rp.add_argument("--out", type=Path, help="output folder (default runs/reproduce or runs/reproduce-quick)")
    rp.add_argument("--ray", metavar="ADDRESS|local", help="run on Ray: a cluster's address (or auto), or local")
    rp.add_argument("--workers", type=_positive, help="parallel runs (default: all cores)")
    rp.add_argument("--quiet", action="store_true", help="no progress bar")
    learner(rp, side=False)
    rp.set_defaults(run=cmd_reproduce)

    mi = sub.add_parser("mesh-info", help="what the project will do with a mesh file")
    mi.add_argument("mesh", type=Path, metavar="PATH", help="STL, OBJ, PLY or GLB")
    mesh_scale(mi)
    mi.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    mi.set_defaults(run=cmd_mesh_info)

    pl = sub.add_parser("plot", help="a PNG summary of a recording (hit map, unit-location map, curves)")
    pl.add_argument("recording", type=Path, metavar="PATH.rrd", help="a recording made with --record")
    pl.add_argument("--out", type=Path, help="the PNG (default: PATH.png)")
    pl.set_defaults(run=cmd_plot)
    return parser


THREADS_ENV = "HAPTICS_THREADS"
"""Environment variable for torch's intra-op threads; default 1: the batched ops are tiny and
threads cost more than they give (measured: 2000 steps x 3 seeds, 4.2 s on 1 thread, 5.6 s on 2)."""


DEFAULT_SIDE = {"clone": 20}
"""``--map-side`` when not given, by learner: the clone HMM needs about two clones per hand state."""


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "map_side", 0) is None:  # each learner's own default size
        args.map_side = DEFAULT_SIDE.get(args.learner, 10)
    import torch

    torch.set_num_threads(int(os.environ.get(THREADS_ENV, "1")))
    signal.signal(signal.SIGTERM, _terminate)  # ends a run as Ctrl-C does: files are closed whole
    # A job started in the background by a non-interactive shell inherits SIGINT ignored, and
    # Python then never raises KeyboardInterrupt; a run must stop cleanly on SIGINT all the same.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return args.run(args)
    except (UsageError, BadTable, BadScene, HandTooLarge, BadCheckpoint) as e:
        print(f"haptics {args.command}: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"haptics {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
