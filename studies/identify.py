"""The identification study (issue 20): learn each object of a set, then put the hand on one it
is not told and see how soon, and how often rightly, it says which (``learning.identify``).

Each object ``i`` of a set carries its own landmarks, drawn from ``streams(model_seed + i)``,
and is learnt by one exploration of its own from that seed. A trial puts one hand on object
``i`` at a random start (the random pose of a table world: what the hand feels is
object-centred), with its generator ``default_rng([trial seed, i])``. An observer scores the
trials: accuracy against steps (the most believed object after each try, with Wilson 95 %
intervals), the accuracy and steps of the decisions, the confusion matrix.

**What can be told apart at all** (table worlds, which are automata): two hand states, on one
object or on two, are indistinguishable when no sequence of tries from them is ever felt
differently (Moore's partition refinement on the union of the objects' automata, feelings
compared by what x(t) holds, refused tries included). A trial starting in a state whose class
also holds states of other objects can at best be guessed: the **ceiling** is the accuracy of
an observer that knows every automaton and tries everything, ``sum over classes of max over
objects of P(object, class)``, with objects equally likely and the start uniform over each
object's states.
"""

from __future__ import annotations

import dataclasses
import json
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from haptics.objects.landmarks import draw_landmarks
from haptics.physics.placement import Placement
from haptics.worlds.factory import WorldFactory, WorldSpec
from learning.identify import BadIdentify, Identifier, IdentifyConfig, ObjectModel, Trials, identify, learn_object
from learning.learners import as_dict
from learning.seeding import streams
from studies.structure import Structure, minimal_quotient
from studies.sweep import Run, run_sweep

CORPUS = "corpus:"
"""An object named ``corpus:NAME`` is the mesh corpus's entry NAME (``studies.corpus``: fetched
from its package once, read at its real size)."""
SHAPES = ("1x1x1", "2x1x1", "3x1x1", "4x1x1", "2x2x1", "3x3x1", "cube", "cuboid", "4x3x2", "3x3x3")
SHAPES += ("L", "L4", "T", "T4", "U", "P", "stairs")
CORPUS_SETS = {
    "corpus77": (
        "a1-calf", "alphabet-soup", "basin-faucet", "basket", "bbq-sauce", "bigger-akita-bowl",
        "bigger-alphabet-soup", "black-book", "black-book-small", "black-bowl", "bottle", "bread", "cereal",
        "cheetah-abad", "chocolate-pudding", "cream-cheese", "cube-toy", "cylinder-toy", "desk-caddy",
        "diff-carrier", "diff-pinion", "diff-shaft", "diff-side", "diff-spider", "dining-set", "domino",
        "gripper-finger", "ketchup", "kuka-link-0", "kuka-link-3", "kuka-link-7", "laikago-hip", "lemon",
        "libero-mug", "macaroni-and-cheese", "milk", "mug", "panda-hand", "panda-link-0", "panda-link-6", "plate",
        "porcelain-mug", "racecar-wheel", "random-002", "random-004", "random-006", "random-007", "realsense",
        "red-ramekin", "red-sticker", "salad-dressing", "shape-sorter", "simple-rack", "sphere-small",
        "square-nut", "wine-rack", "wooden-tray", "wsg50-body", "xavier", "yellow-moka-pot",
    ),
    "corpus-aside": (
        "bigger-milk", "bowl-drainer", "can", "duck", "gripper-tip", "hokuyo", "jenga", "laikago-chassis",
        "laikago-leg", "lego", "minitaur-motor", "orange-juice", "panda-finger", "plate-with-hole", "prism",
        "random-000", "random-001", "random-003", "random-005", "round-nut", "servo", "stone", "teddy",
        "tomato-sauce", "tray", "two-layer-shelf", "white-bowl", "wine-rack-stand", "wooden-shelf", "wsg50-guide",
        "wsg50-tip",
    ),
}  # fmt: skip
"""The corpus's tuned meshes that import as curved objects at most 60 cm across (hand-sized: not
the 1 to 2 m bunny, torus, spheres and open box), their ``-scan`` copies left out (the same
meshes), sorted by name and split by a permutation of seed 0, fixed before any run: 60 for
``corpus77``, 31 set aside, on which nothing is chosen (docs/identify.md)."""
SETS: dict[str, tuple[str, ...]] = {
    "distinct": ("1x1x1", "2x1x1", "2x2x1", "cube", "cuboid", "3x3x1", "3x3x3", "L", "T", "U"),
    "similar": ("3x1x1", "4x1x1", "L4", "L", "U", "T4", "T", "2x1x2", "P", "stairs"),
    "corpus77": tuple(CORPUS + n for n in CORPUS_SETS["corpus77"]) + SHAPES,
    "corpus-aside": tuple(CORPUS + n for n in CORPUS_SETS["corpus-aside"]),
}
"""The object sets by name: ten distinct boxes and polycubes (the default), ten that differ
from another of the set by one cell (3x1x1 and 4x1x1; L4 and L, U; T4 and T; 2x1x2, P, stairs),
77 objects (60 real meshes of the corpus at their real sizes and 17 boxes and polycubes), and the
31 corpus meshes set aside."""
MODEL_FORMAT = "haptics-object-model/3"
TRIAL_NOISE = 1_000_000
"""Trial ``seed``'s sensor noise on object ``i`` is seeded ``TRIAL_NOISE + seed * objects + i``,
apart from the models' (``model_seed + i``)."""
POSES = {"random": " (each trial's object at a random pose)", "same": " (the objects at the origin)"}


@dataclasses.dataclass(frozen=True)
class IdentifySpec:
    """An identification study as a user names it."""

    objects: tuple[str, ...] = SETS["distinct"]
    hand: str = "articulated"
    world: str = "table"
    landmarks: int = 4
    trials: int = 30
    """Trials per object (trial seeds ``trial_seed`` on)."""
    model_seed: int = 0
    config: IdentifyConfig = dataclasses.field(default_factory=IdentifyConfig)
    trial_world: str | None = None
    """The world of the trials (None: ``world``, where the models were learnt): ``mujoco`` puts
    the hand on the live physics, each trial's object at a pose of its own (``pose``)."""
    pose: str = "random"
    """On the MuJoCo world: ``random`` (each trial's own, drawn from ``[trial seed, object, 1]``)
    or ``same`` (the object at the origin)."""
    trial_seed: int = 0
    """The first trial seed: the trials are seeds ``trial_seed .. trial_seed + trials - 1`` (seeds
    kept apart from the reported ones for choosing settings)."""
    noise: float = 0.0
    """Noise on what the hand senses on the MuJoCo world, models and trials alike (a level of
    ``haptics.physics.noise.UNIT``; each trial its own draws)."""

    def __post_init__(self) -> None:
        if len(self.objects) < 2:
            raise BadIdentify(f"a set needs two objects or more to tell apart, got {list(self.objects)}")
        if len(set(self.objects)) != len(self.objects):
            raise BadIdentify(f"an object is named twice in the set: {list(self.objects)}")
        if self.trials < 1:
            raise BadIdentify(f"trials must be at least 1, got {self.trials}")
        if self.trial_seed < 0:
            raise BadIdentify(f"trial_seed must be at least 0, got {self.trial_seed}")
        if self.pose not in ("random", "same"):
            raise BadIdentify(f"pose must be 'random' or 'same', got {self.pose!r}")
        if self.noise and "mujoco" not in (self.world, self.trial_world):
            raise BadIdentify("sensor noise needs the live physics: give --world mujoco or --trial-world mujoco")

    @property
    def posed(self) -> bool:
        """Whether each trial stands its object at a pose of its own (the MuJoCo world)."""
        return self.trial_world == "mujoco" and self.pose == "random"

    def facts(self, i: int) -> dict:
        """What object ``i``'s model was made from (a saved model is reused only if they match)."""
        c = self.config
        return {
            "format": MODEL_FORMAT, "object": self.objects[i], "index": i, "hand": self.hand, "world": self.world,
            "landmarks": self.landmarks, "seed": self.model_seed + i, "learner": as_dict(c.learner),
            "explore_steps": c.explore_steps, "calibration_steps": c.calibration_steps,
            "calibration_restart": c.calibration_restart,
            **({"noise": self.noise} if self.noise and self.world == "mujoco" else {}),
        }  # fmt: skip


def factories(spec: IdentifySpec, world: str | None = None, placement: Placement | None = None) -> list[WorldFactory]:
    """A checked world factory per object (an object that cannot have these landmarks says so),
    on ``world`` (default the models' world) with the object at ``placement``."""
    return [_factory(spec, i, world, placement) for i in range(len(spec.objects))]


def _factory(spec: IdentifySpec, i: int, world: str | None = None, placement: Placement | None = None) -> WorldFactory:
    """Object ``i``'s checked world factory on ``world`` (default the models'), the object at
    ``placement``; on the MuJoCo world with the spec's sensor noise, seeded as the model's."""
    world = spec.world if world is None else world
    noise = spec.noise if world == "mujoco" else 0.0
    ws = WorldSpec(
        object=object_file(spec.objects[i]),
        hand=spec.hand,
        world=world,
        landmarks=spec.landmarks,
        placement=placement,
        noise=noise,
        noise_seed=spec.model_seed + i,
    )
    return WorldFactory(ws)


def object_file(name: str) -> str:
    """What ``WorldSpec.object`` is for a set's object: ``corpus:NAME``'s file (fetched once), or
    the name itself."""
    if not name.startswith(CORPUS):
        return name
    from studies.corpus import BadCorpus, entries, fetch

    entry = name.removeprefix(CORPUS)
    try:
        found = fetch(entries([entry]))[entry]
    except BadCorpus as e:
        raise BadIdentify(f"{name}: {e}") from None
    if not isinstance(found, Path):
        raise BadIdentify(f"{name}: the corpus could not give its file ({found})")
    return str(found)


def landmarks_of(spec: IdentifySpec, factory: WorldFactory, i: int) -> np.ndarray:
    return draw_landmarks(factory.obj.n_locations, factory.landmarks, streams(spec.model_seed + i).landmarks)


def _model_path(directory: Path, i: int, name: str) -> Path:
    return directory / f"{i:02d}-{name.replace('/', '_')}.npz"


def load_model(path: Path, facts: dict) -> ObjectModel | None:
    """The model saved at ``path`` if it was made from ``facts``; None if there is none or it was
    made otherwise; ``BadIdentify`` naming the file if it cannot be read."""
    if not path.exists():
        return None
    try:
        with np.load(path) as data:
            arrays = {k: data[k] for k in data.files}
        saved = json.loads(bytes(arrays.pop("facts")).decode())
    except Exception as err:  # any damage to the file is reported the same way
        message = f"{path}: not a readable object model ({type(err).__name__}: {err}); delete it to relearn"
        raise BadIdentify(message) from err
    if saved != json.loads(json.dumps(facts)):
        return None
    return ObjectModel.from_arrays(facts["object"], arrays)


def save_model(path: Path, model: ObjectModel, facts: dict) -> None:
    """Write atomically: a file is the whole model or is not there."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    blob = np.frombuffer(json.dumps(facts).encode(), dtype=np.uint8)
    np.savez_compressed(tmp, facts=blob, **model.arrays())
    tmp.replace(path)


def learn_models(
    spec: IdentifySpec,
    models_dir: Path | None = None,
    progress: Callable[[int], None] | None = None,
    log: Callable[[str], None] | None = None,
    workers: int = 1,
    backend: str = "local",
) -> list[ObjectModel]:
    """Each object's model: read from ``models_dir`` where one was saved from the same facts,
    else learnt (and saved there). With ``workers`` above 1 (or a Ray ``backend``:
    ``studies.sweep.run_sweep``'s), the models to learn are learnt each in a process of its own.
    ``progress(n)`` is told of objects done (in this process, in fractions as each explores). A
    model depends on its object, its index and the spec, not on where it was learnt:
    the same arrays either way (tested). Appending an object to a set learns that object only."""
    out: list[ObjectModel | None] = [None] * len(spec.objects)
    todo = []
    for i, name in enumerate(spec.objects):
        path = None if models_dir is None else _model_path(models_dir, i, name)
        out[i] = None if path is None else load_model(path, spec.facts(i))
        if out[i] is None:
            todo.append(i)
        else:
            if progress is not None:
                progress(1)
            if log is not None:
                log(f"{name}: the saved model ({len(out[i].outcomes)} outcomes felt)")
    if backend == "local" and (workers <= 1 or len(todo) <= 1):
        steps = spec.config.explore_steps
        explored = None if progress is None else (lambda n: progress(n / steps))
        for i in todo:
            started = time.perf_counter()
            out[i] = _learn(spec, i, models_dir, explored)
            if log is not None:
                took = time.perf_counter() - started
                log(f"{spec.objects[i]}: learnt in {took:.0f} s, {len(out[i].outcomes)} outcomes felt")
        return out  # type: ignore[return-value]
    for i in todo:  # an object that cannot be had, or not with these landmarks, says so here and now
        _factory(spec, i)
    with tempfile.TemporaryDirectory(prefix="haptics-models-") as scratch:
        folder = Path(scratch) / "models" if models_dir is None else models_dir
        runs = [Run(f"{i:02d}", {"spec": spec, "index": i, "folder": str(folder)}) for i in todo]
        done = run_sweep(
            runs, learn_one, Path(scratch) / "runs", backend, workers, progress, log or (lambda m: None), 0
        )
        if done.failed:
            name, error = next(iter(done.failed.items()))
            raise BadIdentify(f"the model of {spec.objects[int(name)]} could not be learnt: {error}")
        for i in todo:
            facts = done.results[f"{i:02d}"]
            out[i] = load_model(_model_path(folder, i, spec.objects[i]), spec.facts(i))
            if log is not None:
                log(
                    f"{spec.objects[i]}: learnt in {facts['wall_s']:.0f} s ({facts['cpu_s']:.0f} s of CPU), "
                    f"{facts['outcomes']} outcomes felt"
                )
    return out  # type: ignore[return-value]


def _learn(
    spec: IdentifySpec, i: int, folder: Path | None, progress: Callable[[int], None] | None = None
) -> ObjectModel:
    """Object ``i``'s model, learnt here (``progress`` told of steps explored) and saved in
    ``folder`` (None: nowhere)."""
    factory = _factory(spec, i)
    world = factory.build([landmarks_of(spec, factory, i)])
    model = learn_object(spec.objects[i], world, spec.model_seed + i, spec.config, progress)
    if folder is not None:
        save_model(_model_path(folder, i, spec.objects[i]), model, spec.facts(i))
    return model


def learn_one(params: dict) -> dict:
    """One object's model learnt in this process (a sweep's run: ``params`` holds the ``spec``,
    the object's ``index`` and the ``folder`` its model is saved in), and what it cost."""
    import torch

    torch.set_num_threads(1)  # one core per process: the others are the other objects'
    spec, i, folder = params["spec"], int(params["index"]), Path(params["folder"])
    started, cpu = time.perf_counter(), time.process_time()
    model = _learn(spec, i, folder)
    wall = time.perf_counter() - started
    return {
        "object": spec.objects[i],
        "outcomes": len(model.outcomes),
        "wall_s": wall,
        "cpu_s": time.process_time() - cpu,
    }


def run_trials(
    spec: IdentifySpec,
    models: Sequence[ObjectModel],
    progress: Callable[[int], None] | None = None,
    recorder=None,
    recorded: int = 0,
) -> list[Trials]:
    """``spec.trials`` trials on each object, every model in the belief; ``recorder`` (a
    ``haptics.recording.Recorder``) records the first trial on object ``recorded``."""
    out = []
    for i, factory in enumerate(factories(spec, spec.trial_world)):
        landmarks = landmarks_of(spec, factory, i)
        seeds = range(spec.trial_seed, spec.trial_seed + spec.trials)
        rngs = [np.random.default_rng([seed, i]) for seed in seeds]
        if spec.posed:  # one world per trial, each at its own pose
            parts = []
            for k, (seed, rng) in enumerate(zip(seeds, rngs, strict=True)):
                pose = Placement.random(np.random.default_rng([seed, i, 1]))
                posed = _noise_seed(factory.with_placement(pose), spec, seed, i)
                world = posed.build([landmarks])
                watched = _watch(recorder if i == recorded and k == 0 else None, world, spec)
                parts.append(identify(world, Identifier(models, spec.config, world), [rng], watched))
                if progress is not None:
                    progress(1)
            joined = {f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in dataclasses.fields(Trials)}
            out.append(_right_places(Trials(**joined), i))
            continue
        world = _noise_seed(factory, spec, spec.trial_seed, i).build([landmarks] * spec.trials)  # hand b: seed + b
        identifier = Identifier(models, spec.config, world)
        watched = _watch(recorder if i == recorded else None, world, spec)
        out.append(_right_places(identify(world, identifier, rngs, watched), i))
        if progress is not None:
            progress(spec.trials)
    return out


def _noise_seed(factory: WorldFactory, spec: IdentifySpec, seed: int, i: int) -> WorldFactory:
    """``factory`` with trial ``seed``'s sensor noise on object ``i`` (apart from the models')."""
    if not factory.spec.noise:
        return factory
    own = dataclasses.replace(factory.spec, noise_seed=TRIAL_NOISE + seed * len(spec.objects) + i)
    return WorldFactory(own, factory.obj, factory.log)


def _watch(recorder, world, spec: IdentifySpec):
    """``recorder`` attached to ``world`` (its first hand's trial), or None."""
    if recorder is not None:
        recorder.attach(world)
        recorder.identify_objects(spec.objects)
    return recorder


def _right_places(trials: Trials, i: int) -> Trials:
    """Where the answer is not object ``i`` its place score is NaN (another object's locations)."""
    trials.place = np.where(trials.answer == i, trials.place, np.nan)
    return trials


# -- what can be told apart ----------------------------------------------------------------------


def _feelings(world) -> tuple[list[bytes], np.ndarray, np.ndarray]:
    """Per state, the bytes of what x(t) holds there (state bits and landmark bits, as wide as
    x(t) has them, so that they compare across objects), the event of every action (-1:
    refused) and the next state (-1: refused)."""
    a = world.automaton()
    bits = a.state_bits > 0.5
    n_landmarks = world.input_size - len(world.action_names) - bits.shape[1]
    marks = np.zeros((len(bits), max(1, n_landmarks)), bool)
    for pad in range(a.touched.shape[1]):
        b = a.bit[0][a.touched[:, pad]]
        marks[np.flatnonzero(b >= 0), b[b >= 0]] = True
    feel = np.concatenate([bits, marks], axis=1)
    n_actions = a.next.shape[1]
    event = np.tile(np.arange(n_actions), (len(bits), 1)) if a.slip is None else a.slip
    return [np.packbits(row).tobytes() for row in feel], np.where(a.next >= 0, event, -1), a.next


def start_classes(worlds: Sequence) -> list[np.ndarray]:
    """Per world (one hand each), the class of each state in the union's coarsest partition that
    no sequence of tries tells apart, as a start: the same refusals, events and next states'
    classes for every action (the start's own feeling is not felt before the first move)."""
    keys, events, nexts, offsets = [], [], [], [0]
    for w in worlds:
        feel, event, nxt = _feelings(w)
        keys += feel
        events.append(event)
        nexts.append(np.where(nxt >= 0, nxt + offsets[-1], -1))
        offsets.append(offsets[-1] + len(feel))
    event, nxt = np.concatenate(events), np.concatenate(nexts)
    ids: dict[bytes, int] = {}
    symbol = np.array([ids.setdefault(k, len(ids)) for k in keys], dtype=np.int64)
    union = Structure(next=nxt, event=event, symbol=symbol, location=np.zeros(len(symbol), np.int64), start=0)
    classes = minimal_quotient(union)
    after = np.where(nxt >= 0, classes[np.maximum(nxt, 0)], -1)
    _, start = np.unique(np.concatenate([event, after], axis=1), axis=0, return_inverse=True)
    start = start.ravel()
    return [start[offsets[i] : offsets[i + 1]] for i in range(len(worlds))]


def ceiling(spec: IdentifySpec) -> dict | None:
    """The accuracy no observer can beat, and which objects are confused in principle (for each
    pair, the share of the first's starts that the second can also explain). None on a world
    that is not a table (MuJoCo)."""
    fs = factories(spec)
    worlds = [f.build([landmarks_of(spec, f, i)]) for i, f in enumerate(fs)]
    if not all(callable(getattr(w, "automaton", None)) for w in worlds):
        return None
    classes = start_classes(worlds)
    n = len(worlds)
    every = np.unique(np.concatenate(classes))
    share = np.zeros((n, len(every)))
    for i, c in enumerate(classes):
        idx, counts = np.unique(c, return_counts=True)
        share[i, np.searchsorted(every, idx)] = counts / len(c)
    best = share.max(axis=0).sum() / n
    confusable = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            confusable[i, j] = share[i][share[j] > 0].sum()
    return {"accuracy": float(best), "confusable": confusable.round(6).tolist()}


# -- scoring -------------------------------------------------------------------------------------


def wilson(k: np.ndarray, n: int, z: float = 1.959963984540054) -> tuple[np.ndarray, np.ndarray]:
    """The Wilson score interval of ``k`` successes in ``n`` (95 % by default)."""
    k = np.asarray(k, dtype=np.float64)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def summarise(spec: IdentifySpec, trials: Sequence[Trials], ceiling_of: dict | None) -> dict:
    """The study's figures, JSON-ready."""
    n = len(spec.objects)
    confusion = np.zeros((n, n), dtype=np.int64)
    for i, tr in enumerate(trials):
        np.add.at(confusion[i], tr.answer, 1)
    total = n * spec.trials
    right_by_step = sum((tr.belief.argmax(axis=2) == i).sum(axis=0) for i, tr in enumerate(trials))
    low, high = wilson(right_by_step, total)
    decided = np.concatenate([tr.decided for tr in trials])
    reached = np.concatenate([tr.belief[:, -1].max(axis=1) >= spec.config.threshold for tr in trials])
    correct = int(np.trace(confusion))
    place = np.concatenate([tr.place for tr in trials])
    made = factories(spec)
    sizes = np.concatenate([np.full(spec.trials, f.obj.n_locations) for f in made])
    scored = ~np.isnan(place)
    lo, hi = wilson(np.array([correct]), total)
    return {
        "objects": list(spec.objects),
        "names": [f.obj.name for f in made],
        "hand": spec.hand,
        "world": spec.world,
        "trial_world": spec.trial_world or spec.world,
        "pose": spec.pose if spec.trial_world == "mujoco" else None,
        "noise": spec.noise,
        "landmarks": spec.landmarks,
        "trials_per_object": spec.trials,
        "trial_seeds": [spec.trial_seed, spec.trial_seed + spec.trials - 1],
        "policy": spec.config.policy,
        "learner": as_dict(spec.config.learner),
        "threshold": spec.config.threshold,
        "evidence": spec.config.evidence,
        "localisation": spec.config.localisation,
        "max_steps": spec.config.max_steps,
        "lift_every": spec.config.lift_every,
        "median_placements": float(np.median(np.concatenate([tr.placements for tr in trials]))),
        "accuracy": correct / total,
        "accuracy_ci95": [float(lo[0]), float(hi[0])],
        "decided_share": float(reached.mean()),
        "median_steps": float(np.median(decided)),
        "steps_ci": [float(np.percentile(decided, 25)), float(np.percentile(decided, 75))],
        "accuracy_by_step": (right_by_step / total).round(6).tolist(),
        "accuracy_by_step_ci95": [low.round(6).tolist(), high.round(6).tolist()],
        "confusion": confusion.tolist(),
        "place_at_answer": float(place[scored].mean()) if scored.any() else None,
        "place_chance": float((1.0 / sizes[scored]).mean()) if scored.any() else None,
        "ceiling": ceiling_of,
    }


def summary_table(summary: dict) -> str:
    """The summary for people: the headline, then the confusion matrix."""
    lo, hi = summary["accuracy_ci95"]
    ceil = summary["ceiling"]
    lines = [
        f"identify: {len(summary['objects'])} objects, {summary['trials_per_object']} trials each, "
        f"{summary['hand']} hand, models from the {summary['world']} world, trials on the {summary['trial_world']} "
        f"world{POSES.get(summary['pose'], '')}, {summary['landmarks']} landmarks, "
        f"{summary['learner']['name']} models, {summary['policy']} policy"
        + (f", sensor noise level {summary['noise']:g}" if summary.get("noise") else ""),
        f"accuracy {summary['accuracy']:.3f} (95 % CI {lo:.3f} to {hi:.3f})"
        + ("" if ceil is None else f" against a ceiling of {ceil['accuracy']:.3f}"),
        f"decided (belief >= {summary['threshold']}) in {summary['decided_share']:.0%} of trials; median "
        f"{summary['median_steps']:.0f} tries (quartiles {summary['steps_ci'][0]:.0f} to {summary['steps_ci'][1]:.0f}, "
        f"limit {summary['max_steps']})",
        f"put down again a median {summary['median_placements']:g} times per trial ("
        + (
            f"lifted every {summary['lift_every']} tries, and at dead ends)"
            if summary["lift_every"]
            else "at dead ends)"
        ),
        *(
            []
            if summary["place_at_answer"] is None
            else [
                f"where on the object, at a right answer: the most probable location right in "
                f"{summary['place_at_answer']:.3f} of trials (chance {summary['place_chance']:.3f})"
            ]
        ),
        "",
        "confusion (rows: the object under the hand; columns: the answer)",
    ]
    names = summary.get("names", summary["objects"])
    width = max(len(s) for s in names)
    lines.append(" " * (width + 1) + " ".join(f"{k:>3}" for k in range(len(names))))
    for k, (name, row) in enumerate(zip(names, summary["confusion"], strict=True)):
        lines.append(f"{name:>{width}} " + " ".join(f"{v:>3}" for v in row) + f"   ({k})")
    return "\n".join(lines)


def accuracy_figure(summaries: Sequence[tuple[str, dict]], path: Path) -> Path:
    """Accuracy against tries, one line (with its 95 % band) per summary, the ceiling dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for label, s in summaries:
        acc = np.array(s["accuracy_by_step"])
        low, high = (np.array(v) for v in s["accuracy_by_step_ci95"])
        steps = np.arange(len(acc))
        (line,) = ax.plot(steps, acc, label=label)
        ax.fill_between(steps, low, high, color=line.get_color(), alpha=0.2, linewidth=0)
    ceilings = {round(s["ceiling"]["accuracy"], 6) for _, s in summaries if s["ceiling"] is not None}
    for c in sorted(ceilings):
        ax.axhline(c, color="k", linestyle="--", linewidth=1, label=f"ceiling {c:.3f}")
    chance = 1 / len(summaries[0][1]["objects"])
    ax.axhline(chance, color="grey", linestyle=":", linewidth=1, label=f"chance {chance:.2f}")
    ax.set_xlabel("tries")
    ax.set_ylabel("accuracy (most believed object)")
    ax.set_ylim(0, 1.02)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
