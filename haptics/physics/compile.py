"""Physics-checked transition tables: every (state, action) pair run through MuJoCo, cached.

Each pair is run from several starts (the nominal pose, then slightly perturbed ones); the
table keeps the majority outcome, flags pairs where the runs disagree among themselves or
with the rules, and records its provenance. ``TableWorld`` then runs any learner on it at
reference-world speed: that is how runs of millions of steps use the physics.
"""

from __future__ import annotations

import dataclasses
import fcntl
import hashlib
import json
import time
from collections import Counter
from pathlib import Path

import mujoco
import numpy as np

from haptics.files import atomic_write, cache_dir
from haptics.objects.box import Box
from haptics.physics.hands import PhysicsConfig
from haptics.physics.kinds import physical_hands
from haptics.physics.scene import HAND_XML, PALM_SKIN_CONTACTS
from haptics.physics.slip import NONE
from haptics.rules.hands import HandState, rules_for
from haptics.rules.table import REFUSED, TransitionTable, compile_rules

FORMAT = "haptics-table/2"
"""The cache file format's name and version."""


class BadTable(ValueError):
    """A table file that cannot be used (corrupt, another format, another object)."""


def provenance(obj: Box, config: PhysicsConfig, runs: int, seed: int, hand: str = "articulated") -> dict:
    """Everything the table's outcomes depend on."""
    return {
        "format": FORMAT,
        "object": obj.name,
        "hand": hand,
        "controller": physical_hands(hand).__name__,
        "runs": runs,
        "seed": seed,
        "placed": "once per state and run",
        "physics": dataclasses.asdict(config),
        "hand_xml_sha256": hashlib.sha256(HAND_XML.read_bytes()).hexdigest(),
        **({"palm_skin_contacts": PALM_SKIN_CONTACTS} if hand == "unarticulated" else {}),
        "mujoco": mujoco.__version__,
    }


def cache_path(prov: dict) -> Path:
    digest = hashlib.sha256(json.dumps(prov, sort_keys=True).encode()).hexdigest()[:16]
    return cache_dir("tables") / f"{prov['object']}-{prov['hand']}-{digest}.json"


def _vote(values: list) -> tuple:
    """The most common value and whether all runs agreed."""
    (value, count), *_ = Counter(values).most_common(1)
    return value, count == len(values)


def compile_physics(
    obj: Box,
    runs: int = 3,
    seed: int = 0,
    config: PhysicsConfig | None = None,
    progress=None,
    hand: str = "articulated",
) -> tuple[TransitionTable, dict]:
    """Run every reachable (state, action) pair of the ``hand`` ``runs`` times; the table and a report."""
    if runs < 1:
        raise ValueError(f"runs must be at least 1, got {runs}")
    config = config or PhysicsConfig()
    rules = compile_rules(rules_for(hand, obj))
    index = {st: i for i, st in enumerate(rules.states)}
    n_s, n_a = rules.n_states, len(rules.actions)
    every = tuple(range(obj.n_locations))  # landmark bit j is square j: bits name the squares touched
    hands = physical_hands(hand)(obj, [every] * n_s, config)
    rng = np.random.default_rng(seed)
    started = time.perf_counter()
    nxt = [[[] for _ in range(n_a)] for _ in range(n_s)]
    slip = [[[] for _ in range(n_a)] for _ in range(n_s)]
    placed: list[list] = [[] for _ in range(n_s)]
    for run in range(runs):
        # Each state is put down once per run (nominally, then perturbed), and every action starts
        # from that settled placement: settling is most of a pair's cost.
        obs = hands.place(list(rules.states), jitter=None if run == 0 else rng)
        for s, o in enumerate(obs):
            touched = tuple(sorted(o.landmarks))
            placed[s].append((o.bent, o.contacts, touched, o.location))
        settled = hands.snapshot()
        for a in range(n_a):
            if a:
                hands.restore(settled)
            for s, out in enumerate(hands.act(np.full(n_s, a))):
                nxt[s][a].append(index.get(out.measured, -2) if out.allowed else REFUSED)
                slip[s][a].append(out.slip if out.allowed else NONE)
            if progress:
                progress(n_s)
    table_next = np.full((n_s, n_a), REFUSED, dtype=np.int64)
    table_slip = np.full((n_s, n_a), -1, dtype=np.int64)
    flags = []
    for s in range(n_s):
        for a in range(n_a):
            t, same_t = _vote(nxt[s][a])
            e, same_e = _vote(slip[s][a])
            table_next[s, a] = t if t >= 0 else REFUSED
            table_slip[s, a] = e
            want = int(rules.next[s, a])
            reasons = []
            if not (same_t and same_e):
                reasons.append("runs disagree")
            if t != want or (want != REFUSED and e != a):
                reasons.append("differs from the rules")
            if t == -2:
                reasons.append("ends in a state the rules do not know")
            if reasons:
                flags.append(
                    {
                        "state": s,
                        "action": rules.actions.names[a],
                        "outcomes": nxt[s][a],
                        "slip": slip[s][a],
                        "why": reasons,
                    }
                )
    obs = []
    for s, p in enumerate(placed):  # what the hand feels in each state, placed there
        felt, same = _vote(p)
        obs.append(felt)
        bent, contacts, _, location = felt
        bent_rules = None if rules.bent is None else int(rules.bent[s])
        want = (bent_rules, tuple(int(c) for c in rules.contacts[s]), rules.location[s])
        reasons = [] if same else ["placements disagree"]
        if (bent, tuple(contacts), location if location is not None else want[2]) != want:
            reasons.append("feels other than the rules")
        if reasons:
            flags.append({"state": s, "action": None, "placed": [list(map(_plain, o)) for o in p], "why": reasons})
    # The squares touched, as the landmark patches report them (at most two: palm and finger);
    # a table world needs only the set, to light the landmark bits.
    touched = np.full((n_s, 2), -1, dtype=np.int64)
    for s, (_, _, squares, _) in enumerate(obs):
        if len(squares) > 2:
            flags.append({"state": s, "action": None, "why": [f"touches {len(squares)} squares"]})
        touched[s, : min(2, len(squares))] = squares[:2]
    prov = provenance(obj, config, runs, seed, hand)
    table = TransitionTable(
        actions=rules.actions,
        next=table_next,
        bent=None if rules.bent is None else np.array([o[0] for o in obs], dtype=np.int64),
        contacts=np.array([o[1] for o in obs], dtype=np.int64),
        touched=touched,
        location=np.array([rules.location[s] if o[3] is None else o[3] for s, o in enumerate(obs)], dtype=np.int64),
        kind=rules.kind,
        states=rules.states,
        start=rules.start,
        goal=rules.goal,
        slip=table_slip,
        provenance=prov,
    )
    report = {
        "object": obj.name,
        "pairs": n_s * n_a,
        "runs": runs,
        "flagged": len(flags),
        "flags": flags,
        "agreement": 1 - len(flags) / (n_s * n_a),
        "wall_s": time.perf_counter() - started,
    }
    return table, report


def _plain(v):
    """A placement's observation part as JSON can hold it."""
    return list(v) if isinstance(v, tuple) else (None if v is None else int(v))


def _state_dict(s: HandState) -> dict:
    return {"normal": list(s.normal), "palm": list(s.palm), "heading": list(s.heading), "bent": s.bent}


def save_table(table: TransitionTable, report: dict, path: Path) -> Path:
    """Write atomically: a reader never sees half a file, and a failure keeps the old one."""
    data = {
        "format": FORMAT,
        "provenance": table.provenance,
        "report": report,
        "actions": list(table.actions.names),
        "states": [_state_dict(s) for s in table.states],
        "kind": list(table.kind),
        "next": table.next.tolist(),
        "slip": table.slip.tolist(),
        "bent": None if table.bent is None else table.bent.tolist(),
        "contacts": table.contacts.tolist(),
        "touched": table.touched.tolist(),
        "location": table.location.tolist(),
        "start": table.start,
        "goal": table.goal,
    }
    return atomic_write(path, json.dumps(data))


def load_table(path: Path, obj: Box, hand: str = "articulated") -> tuple[TransitionTable, dict]:
    """A table file, checked against ``obj``, the ``hand`` and its rules' state list; never unpickles."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise BadTable(f"{path}: not a readable table file ({e})") from e
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise BadTable(f"{path}: not a {FORMAT} file")
    rules = compile_rules(rules_for(hand, obj))
    try:
        states = tuple(
            HandState(tuple(s["normal"]), tuple(s["palm"]), tuple(s["heading"]), bool(s["bent"]))
            for s in data["states"]
        )
        if (
            data["provenance"]["object"] != obj.name
            or data["provenance"].get("hand", "articulated") != hand
            or states != rules.states
            or tuple(data["actions"]) != rules.actions.names
        ):
            prov = data["provenance"]
            raise BadTable(
                f"{path}: the table is for another object or hand ({prov['object']}, "
                f"{prov.get('hand', 'articulated')} hand), not the {obj.name} object with the {hand} hand"
            )
        has_joint = rules.bent is not None
        keys = ("next", "slip", "contacts", "touched", "location") + (("bent",) if has_joint else ())
        arrays = {k: np.asarray(data[k], dtype=np.int64) for k in keys}
        n_s, n_a = rules.n_states, len(rules.actions)
        shapes = {
            "next": (n_s, n_a),
            "slip": (n_s, n_a),
            "contacts": (n_s, rules.contacts.shape[1]),
            "touched": (n_s, 2),
            "location": (n_s,),
        } | ({"bent": (n_s,)} if has_joint else {})
        for k, shape in shapes.items():
            if arrays[k].shape != shape:
                raise BadTable(f"{path}: '{k}' has shape {arrays[k].shape}, expected {shape}")
        if arrays["next"].min() < REFUSED or arrays["next"].max() >= n_s:
            raise BadTable(f"{path}: 'next' names states outside 0..{n_s - 1}")
        table = TransitionTable(
            actions=rules.actions,
            next=arrays["next"],
            bent=arrays.get("bent"),
            contacts=arrays["contacts"],
            touched=arrays["touched"],
            location=arrays["location"],
            kind=rules.kind,
            states=rules.states,
            start=int(data["start"]),
            goal=int(data["goal"]),
            slip=arrays["slip"],
            provenance=data["provenance"],
        )
    except (KeyError, TypeError, ValueError) as e:
        if isinstance(e, BadTable):
            raise
        raise BadTable(f"{path}: malformed table ({type(e).__name__}: {e})") from e
    return table, data.get("report", {})


def physics_table(
    obj: Box,
    runs: int = 3,
    seed: int = 0,
    config: PhysicsConfig | None = None,
    progress=None,
    log=None,
    hand: str = "articulated",
) -> tuple[TransitionTable, Path]:
    """The cached table of the ``hand`` on ``obj`` for these parameters, compiled first if there
    is none. Two processes that need the same missing table compile it once: the second waits
    for the first."""
    config = config or PhysicsConfig()
    path = cache_path(provenance(obj, config, runs, seed, hand))
    if path.exists():
        return load_table(path, obj, hand)[0], path
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_name(path.name + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if path.exists():  # compiled by another process while this one waited
            return load_table(path, obj, hand)[0], path
        if log:
            log(f"compiling the physics table of the {hand} hand on the {obj.name} object (cached at {path})")
        table, report = compile_physics(obj, runs, seed, config, progress, hand)
        save_table(table, report, path)
    return table, path
