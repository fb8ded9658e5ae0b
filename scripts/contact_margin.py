"""Touch margins of the physical hand's placements, checked against the rules.

Every reachable state of an object is placed ``--runs`` times, as ``haptics.physics.compile``
places it for a physics-checked table: run 0 at the nominal pose, the others jittered
(``MotionConfig.jitter_position``/``jitter_rotation``; ``--all-jittered`` jitters run 0 too).
For each placement the sensed touch bits, bent bit and landmark bits (every square a landmark)
are compared with the rules' (``table.contacts``, ``table.bent``, ``table.touched``). The touch
forces are those the placement's touch bits were read from, ``PhysicalHands.touch_placed`` (the
mean over the last ``MotionConfig.read_time`` of the settle). Reported: the placements whose bits
disagree, counted by bit; per pad, the smallest touch force where the rules say it touches, as a
multiple of ``MotionConfig.touch_threshold``, and the largest force where it should not touch.

Candidate settings can be tried without editing the repository: ``--set motion.finger_bias=0.01``
(any field of ``PhysicsConfig``'s ``scene``, ``motion`` or ``slip``, or ``early_check``),
``--hand-xml PATH`` (a modified copy of ``assets/mjcf/hand.xml``), and ``--check-pairs`` runs
``haptics.physics.check.check_pairs`` with the same settings. Usage:
    python scripts/contact_margin.py [--object cube|cuboid|XxYxZ|L|T|U|stairs ...] [--runs 10] [--seed 0]
        [--hand articulated|unarticulated] [--all-jittered] [--set motion.finger_bias=0.01 ...]
        [--hand-xml /tmp/hand.xml] [--check-pairs]
        [--json OUT]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np

from haptics.objects import parse_object
from haptics.physics import scene as scene_module
from haptics.physics.check import check_pairs
from haptics.physics.hands import PhysicsConfig
from haptics.physics.kinds import physical_hands
from haptics.rules import compile_rules, rules_for

PADS = ("palm", "finger")
BITS = ("contacts", "bent", "landmarks")


def make_config(settings: list[str]) -> PhysicsConfig:
    """``PhysicsConfig()`` with ``section.field=value`` settings (``early_check=value`` at the top)."""
    config = PhysicsConfig()
    for item in settings:
        key, _, value = item.partition("=")
        section, _, field = key.rpartition(".")
        if not section:
            config = dataclasses.replace(config, **{field: type(getattr(config, field))(value)})
            continue
        part = getattr(config, section)
        part = dataclasses.replace(part, **{field: type(getattr(part, field))(value)})
        config = dataclasses.replace(config, **{section: part})
    return config


def use_hand_xml(path: str | None) -> None:
    """Build scenes from another hand model (``scene.build_spec`` reads the module's ``HAND_XML``)."""
    if path:
        scene_module.HAND_XML = Path(path).resolve()


def margins(
    obj, runs: int, seed: int, config: PhysicsConfig, all_jittered: bool = False, log=print, hand: str = "articulated"
) -> dict:
    """Place every reachable state of the ``hand`` ``runs`` times: disagreements with the rules and
    touch margins."""
    table = compile_rules(rules_for(hand, obj))
    n_s = table.n_states
    every = tuple(range(obj.n_locations))  # landmark bit j is square j: the bits name the squares touched
    hands = physical_hands(hand)(obj, [every] * n_s, config)
    threshold = config.motion.touch_threshold
    rng = np.random.default_rng(seed)
    forces = np.zeros((runs, n_s, hands.n_pads))
    settled = np.zeros((runs, n_s, 3))
    disagreements = []
    started = time.perf_counter()
    for run in range(runs):
        jitter = rng if (all_jittered or run > 0) else None
        obs = hands.place(list(table.states), jitter=jitter)
        forces[run] = hands.touch_placed
        settled[run] = hands.settled
        for s, o in enumerate(obs):
            want = {
                "contacts": [int(x) for x in table.contacts[s]],
                "bent": None if table.bent is None else int(table.bent[s]),
                "landmarks": sorted(int(x) for x in table.touched[s] if x >= 0),
            }
            got = {"contacts": [int(x) for x in o.contacts], "bent": o.bent, "landmarks": list(o.landmarks)}
            bad = [k for k in BITS if want[k] != got[k]]
            if bad:
                disagreements.append(
                    {
                        "run": run,
                        "state": s,
                        "kind": table.kind[s],
                        "describe": table.states[s].describe(),
                        "bits": bad,
                        "expected": want,
                        "got": got,
                        "force": forces[run, s].round(4).tolist(),
                    }
                )
        log(
            f"  run {run + 1}/{runs} ({'jittered' if jitter is not None else 'nominal'}): "
            f"{sum(x['run'] == run for x in disagreements)} placements disagree "
            f"({time.perf_counter() - started:.1f} s)"
        )
    should = np.broadcast_to(table.contacts[None].astype(bool), forces.shape)
    ratio = forces / threshold
    pads = {}
    for j, pad in enumerate(PADS[: hands.n_pads]):
        on, off = should[..., j], ~should[..., j]
        r = ratio[..., j]
        entry = {
            "should_touch": int(on[0].sum()),
            "should_not_touch": int(off[0].sum()),
            "lost": sum(x["expected"]["contacts"][j] > x["got"]["contacts"][j] for x in disagreements),
            "spurious": sum(x["expected"]["contacts"][j] < x["got"]["contacts"][j] for x in disagreements),
        }
        if on.any():
            k = np.argwhere(on & (r == r[on].min()))[0]
            entry["min_ratio"] = float(r[on].min())
            entry["min_at"] = {"run": int(k[0]), "state": int(k[1]), "describe": table.states[k[1]].describe()}
            entry["min_ratio_nominal_run"] = float(r[0][on[0]].min())
            entry["quantiles_ratio"] = np.quantile(r[on], [0.0, 0.01, 0.05, 0.5]).round(3).tolist()
            entry["states_under_3x"] = [int(s) for s in np.flatnonzero(on[0] & (r.min(axis=0) < 3))]
        if off.any():
            entry["max_force_not_touching"] = float(forces[..., j][off].max())
        pads[pad] = entry
    by_state: dict[int, list[str]] = {}
    for x in disagreements:
        by_state.setdefault(x["state"], [])
        by_state[x["state"]] += [b for b in x["bits"] if b not in by_state[x["state"]]]
    return {
        "object": obj.name,
        "hand": hand,
        "states": n_s,
        "runs": runs,
        "seed": seed,
        "run0": "jittered" if all_jittered else "nominal",
        "threshold": threshold,
        "placements": runs * n_s,
        "disagreeing_placements": len(disagreements),
        "disagreeing_by_bit": {b: sum(b in x["bits"] for x in disagreements) for b in BITS},
        "disagreeing_states": {str(s): bits for s, bits in sorted(by_state.items())},
        "pads": pads,
        "max_settled_error": settled.max(axis=(0, 1)).round(5).tolist(),
        "disagreements": disagreements,
        "wall_s": time.perf_counter() - started,
    }


def pairs(obj, config: PhysicsConfig, hand: str = "articulated") -> dict:
    result = check_pairs(obj, config, hand=hand)
    kinds: dict[str, int] = {}
    for dis in result.disagreements:
        kinds[dis.action] = kinds.get(dis.action, 0) + 1
    return {
        "agreement": result.agree / result.n,
        "n": result.n,
        "disagree": len(result.disagreements),
        "by_action": kinds,
        "disagreements": [dis.as_dict() for dis in result.disagreements[:50]],
    }


def report(r: dict) -> None:
    """Print one object's result."""
    head = f"{r['name']} = {r['object']}, {r['hand']} hand ({r['states']} states, {r['placements']} placements"
    print(f"{head}, seed {r['seed']}, run 0 {r['run0']}):")
    by_bit = ", ".join(f"{b} {n}" for b, n in r["disagreeing_by_bit"].items())
    print(f"  placements disagreeing: {r['disagreeing_placements']} of {r['placements']} (by bit: {by_bit})")
    for s, bits in r["disagreeing_states"].items():
        rows = [x for x in r["disagreements"] if x["state"] == int(s)]
        print(f"    state {s} {rows[0]['kind']} ({rows[0]['describe']}) {bits}: {len(rows)} of {r['runs']} runs")
    for pad, e in r["pads"].items():
        line = f"  {pad}: contact lost {e['lost']}, spurious {e['spurious']}; "
        if "min_ratio" in e:
            at, under = e["min_at"], len(e["states_under_3x"])
            line += (
                f"min touch where it should touch {e['min_ratio']:.2f} x threshold (state {at['state']}, "
                f"run {at['run']}; nominal run {e['min_ratio_nominal_run']:.2f}; "
                f"quantiles 0/1/5/50 % {e['quantiles_ratio']}; states under 3x: {under})"
            )
        if "max_force_not_touching" in e:
            line += f"; max force where it should not touch {e['max_force_not_touching']:.4f} N"
        print(line)
    if "check_pairs" in r:
        c = r["check_pairs"]
        print(f"  check_pairs: agreement {c['agreement']:.4f} ({c['disagree']} of {c['n']} disagree) {c['by_action']}")
    print(f"  wall {r['wall_s']:.1f} s", flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--object",
        action="append",
        help="cube, cuboid, XxYxZ, or a named polycube: L, T, U or stairs (haptics.objects.parse); "
        "repeat for several (default: cube and cuboid)",
    )
    parser.add_argument("--runs", type=int, default=10, help="placements per state (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the jitter (default 0)")
    parser.add_argument("--all-jittered", action="store_true", help="jitter run 0 too (default: nominal, as compile)")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a PhysicsConfig setting, e.g. motion.finger_bias=0.01 (repeatable)",
    )
    parser.add_argument("--hand", default="articulated", choices=("articulated", "unarticulated"))
    parser.add_argument("--hand-xml", help="a modified copy of assets/mjcf/hand.xml to build the scenes from")
    parser.add_argument("--check-pairs", action="store_true", help="also run check_pairs with these settings")
    parser.add_argument("--json", type=Path, metavar="OUT", help="write the full result as JSON")
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error("--runs must be at least 1")
    use_hand_xml(args.hand_xml)
    config = make_config(args.set)
    log = lambda msg: print(msg, file=sys.stderr, flush=True)  # noqa: E731
    results = []
    for name in args.object or ["cube", "cuboid"]:
        obj = parse_object(name)
        log(f"{name}: placing every state {args.runs} times ({', '.join(args.set) or 'default settings'})")
        r = margins(obj, args.runs, args.seed, config, args.all_jittered, log, args.hand)
        r["name"], r["settings"] = name, args.set
        r["hand_xml"] = args.hand_xml
        if args.check_pairs:
            log(f"{name}: check_pairs")
            r["check_pairs"] = pairs(obj, config, args.hand)
        results.append(r)
        report(r)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
        log(f"written to {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
