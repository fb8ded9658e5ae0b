"""One mesh run: its package's own size, its import (timed), and a short live exploration by the physical hand.

``run_item`` takes a mesh through ``studies.describe.mesh_info`` (the import, timed in CPU
seconds) and, when it is taken, a short live exploration by the physical hand on the MuJoCo
world (the world alone timed first, in actions per CPU second, against the 2x2x2 cube timed the
same way at the start of the run: ``box_benchmark``). Its size is compared with the size its own
package gives the object (``package_size``), worked out without the importer. A ``BadObject``
(``BadMesh``...) is a refusal with its one-line message; any other exception is recorded as
``ERROR <type>: <message>`` (a bug to fix).
"""

from __future__ import annotations

import contextlib
import dataclasses
import resource
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

from haptics.objects.box import BadObject
from haptics.objects.repair import ignore_trimesh_arithmetic
from studies.corpus.catalogue import BadReference, Reference
from studies.corpus.size import package_size
from studies.corpus.table import Row, _short

BENCH_ACTIONS = 100
"""Actions of the world alone, timed, before the exploration (actions per CPU second)."""
BOX = "cube"
"""The object every mesh's actions per second are compared with: the 2x2x2 box of 5 cm cells."""


@dataclasses.dataclass(frozen=True)
class Item:
    """A mesh to run: its name, where it came from, its file, and what the corpus says of it."""

    name: str
    source: str
    path: Path | None
    kind: str = ""
    problem: str = ""
    """Why there is no file (it could not be fetched)."""
    part: str = ""
    """``tuned``, ``held-out``, or empty (a mesh of a folder)."""
    reference: str = ""
    """How its package's own size is got (``Reference``); empty: no package."""
    same_as: str = ""
    """A held-out entry whose meshes are a tuned entry's: that entry's name."""


def run_item(
    item: Item,
    steps: int,
    landmarks: int = 4,
    log: Callable[[str], None] = lambda msg: None,
    stage: Callable[[str, Row], None] = lambda name, row: None,
) -> Row:
    """One mesh: its package's own size worked out, then imported (``mesh_info``, timed), then
    explored ``steps`` steps by the physical hand; every failure recorded in the row. ``stage``
    is told of each stage as it starts (``importing``, ``exploring``) with the row as it stands."""
    row = Row(item.name, item.source, item.kind, str(item.path) if item.path else "", item.part, item.same_as)
    row.reference = item.reference
    if item.path is None:
        row.status, row.why = "not fetched", item.problem
        return row
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ignore_trimesh_arithmetic()  # as the command line does: what a user would see
        try:
            _package(item, row)
            stage("importing", row)
            _import(item, row, log)
            if row.status == "taken" and steps > 0:
                row.warnings = list(dict.fromkeys(_short(str(w.message), 300) for w in caught))
                stage("exploring", row)
                _explore(item, row, steps, landmarks, log)
        finally:
            row.warnings = list(dict.fromkeys(_short(str(w.message), 300) for w in caught))
    return row


def _package(item: Item, row: Row) -> None:
    """The package's own size of the item, into the row (or why there is none)."""
    if not item.reference:
        row.reference_note = "no package"
        return
    try:
        size = package_size(item.path, Reference.parse(item.reference))
    except BadReference as e:
        row.reference_note = str(e).replace(str(item.path), item.path.name)
        return
    row.package_size_cm = [round(float(x) * 100, 2) for x in size]
    row.package_cm = max(row.package_size_cm)


def _failure(e: BaseException, path: Path) -> tuple[str, str]:
    """``(status, why)`` of an exception: a refusal (``BadObject``) or an error (a bug)."""
    message = str(e).strip().splitlines()[0] if str(e).strip() else ""
    message = message.replace(str(path), path.name)
    if isinstance(e, BadObject):
        return "refused", message
    return "error", f"ERROR {type(e).__name__}: {message}"


def cpu_seconds() -> float:
    """CPU seconds of this process and of its children that have ended (and been waited for)."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def _import(item: Item, row: Row, log) -> None:
    from studies.describe import mesh_info

    log(f"corpus: {item.name}: importing {item.path}")
    wall, cpu = time.perf_counter(), cpu_seconds()
    try:
        report = mesh_info(item.path, scale=None, units=None)
    except Exception as e:
        row.import_cpu_s, row.import_wall_s = cpu_seconds() - cpu, time.perf_counter() - wall
        row.status, row.why = _failure(e, item.path)
        row.explore_status = "-"
        return
    row.import_cpu_s, row.import_wall_s = cpu_seconds() - cpu, time.perf_counter() - wall
    kind = getattr(report, "kind", "?")
    if kind == "curved":
        row.object = f"curved, {report.locations} patches"
    else:
        row.object = f"{kind} of {report.cells} cells, {report.locations} squares"
    row.repairs = [dict(r) if isinstance(r, dict) else dataclasses.asdict(r) for r in getattr(report, "repairs", [])]
    row.deviation = getattr(report, "deviation", None)
    row.parts = getattr(report, "parts", None)
    row.parts_method = parts_method(report)
    size = getattr(report, "size_cm", None)
    row.size_cm = [float(x) for x in size] if size is not None else None
    if row.size_cm and row.package_cm:
        row.size_ratio = max(row.size_cm) / row.package_cm


PARTS_METHODS = (
    ("fallback", "fallback"),
    ("CoACD", "CoACD"),
    ("as the file gives them", "the file's"),
    ("convex: its hull is exact", "convex"),
    ("box geoms", "boxes"),
)
"""Words of a report's ``collision`` line, and the method of convex parts they name."""


def parts_method(report) -> str:
    """How the report's convex parts were had: its ``parts_method`` where it gives one, else
    read from its ``collision`` line (``PARTS_METHODS``); empty when neither says."""
    given = getattr(report, "parts_method", None)
    if given:
        return str(given)
    line = str(getattr(report, "collision", ""))
    return next((method for words, method in PARTS_METHODS if words in line), "")


def _explore(item: Item, row: Row, steps: int, landmarks: int, log) -> None:
    from haptics.worlds import WorldFactory, WorldSpec
    from learning.explore import ExploreConfig
    from studies.pipeline import run_explore
    from studies.specs import ExploreSpec

    log(f"corpus: {item.name}: exploring {steps} steps")
    started = time.perf_counter()
    try:
        factory = WorldFactory(WorldSpec(object=str(item.path), world="mujoco"))
        k = min(landmarks, factory.obj.n_locations)
        factory = factory.with_world("mujoco", landmarks=k)
        row.actions_per_s, row.actions_per_wall_s = actions_per_second(factory, min(BENCH_ACTIONS, steps))
        spec = ExploreSpec(
            factory.spec, (0,), ExploreConfig(steps=steps, window=min(steps, 1000), heldout_steps=0)
        )  # the landmarks drawn from seed 0's stream, as the command line draws them
        outcome = run_explore(spec, factory=factory)
    except Exception as e:
        status, why = _failure(e, item.path)
        row.explore_status = f"{status}: {why}" if status == "refused" else why
        row.explore_s = time.perf_counter() - started
        return
    row.explore_s = time.perf_counter() - started
    summary = outcome.summary
    row.explore_status = "ok"
    row.explored = steps  # run_explore returns a summary only for a run that went to its end
    with contextlib.suppress(KeyError, TypeError):
        row.p_max = float(summary["p_max"]["mean"])
        row.chance = float(summary["chance"]["p_max"])
    row.physics = summary.get("physics")


def actions_per_second(factory, actions: int) -> tuple[float, float]:
    """Uniformly random actions per CPU second and per wall second of the world alone (no
    learner), one hand."""
    rng = np.random.default_rng(0)
    world = factory([rng])
    world.reset("random", [rng])
    n = len(world.action_names)
    chosen = rng.integers(n, size=actions)
    wall, cpu = time.perf_counter(), time.process_time()
    for a in chosen:
        world.step(np.array([a]))
    return actions / max(time.process_time() - cpu, 1e-9), actions / max(time.perf_counter() - wall, 1e-9)


def box_benchmark(actions: int, landmarks: int = 4) -> dict:
    """The box's (``BOX``) actions per CPU and wall second on the MuJoCo world, timed as each
    mesh's are: what every mesh's speed is compared with."""
    from haptics.worlds import WorldFactory, WorldSpec

    factory = WorldFactory(WorldSpec(object=BOX, world="mujoco"))
    factory = factory.with_world("mujoco", landmarks=min(landmarks, factory.obj.n_locations))
    cpu, wall = actions_per_second(factory, actions)
    return {"object": BOX, "actions": actions, "actions_per_s": cpu, "actions_per_wall_s": wall}
