"""Physics-checked tables before and after a change of the physics: the eight box objects'
tables compiled by two source trees, for both hands, and compared entry by entry.

A table (``haptics compile``) holds, per state and action, what the physical hand did (next
state, slip event, contacts, bent bit, landmarks touched, square): two trees whose physics
differ (a cheaper collision model, shorter holds) give the same hand when every one of those
entries is the same. The provenance (which names the physics settings and the scene's format)
and the wall times are left out. Each tree compiles into its own cache folder, with the
interpreter running this script and the tree first on ``PYTHONPATH``.

    python scripts/same_tables.py compile TREE OUT   # compile the 16 tables with the checkout TREE
    python scripts/same_tables.py compare A B        # compare two OUT folders; exit 1 if they differ

For example::

    git worktree add /tmp/before <commit>
    python scripts/same_tables.py compile /tmp/before runs/tables/before
    python scripts/same_tables.py compile . runs/tables/after
    python scripts/same_tables.py compare runs/tables/before runs/tables/after
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

OBJECTS = ("cube", "cuboid", "3x3x3", "4x3x2", "L", "T", "U", "stairs")
HANDS = ("articulated", "unarticulated")
LEFT_OUT = ("provenance", "report")
"""What may differ between two trees' tables: the settings they were compiled with, the wall time."""


def compile_tables(tree: Path, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "MUJOCO_GL": "disable", "HAPTICS_CACHE": str(out / "cache"), "PYTHONPATH": str(tree)}
    for obj in OBJECTS:
        for hand in HANDS:
            path = out / f"{obj}-{hand}.json"
            start = time.perf_counter()
            argv = ["compile", "--object", obj, "--hand", hand, "--out", str(path), "--quiet", "--json"]
            cmd = [sys.executable, "-c", f"import sys; from studies.cli import main; sys.exit(main({argv!r}))"]
            subprocess.run(cmd, env=env, cwd=tree, check=True, stdout=subprocess.DEVNULL)
            print(f"{obj:7s} {hand:13s} {time.perf_counter() - start:6.1f} s  {path}", flush=True)


def compare(a: Path, b: Path) -> int:
    differ = 0
    for obj in OBJECTS:
        for hand in HANDS:
            ta, tb = (json.loads((d / f"{obj}-{hand}.json").read_text()) for d in (a, b))
            keys = sorted((set(ta) | set(tb)) - set(LEFT_OUT))
            bad = [k for k in keys if ta.get(k) != tb.get(k)]
            pairs = ta["report"]["pairs"]
            print(f"{obj:7s} {hand:13s} {pairs:5d} pairs: " + ("identical" if not bad else f"differ in {bad}"))
            differ += bool(bad)
    print(f"{len(OBJECTS) * len(HANDS) - differ} of {len(OBJECTS) * len(HANDS)} tables identical")
    return int(differ > 0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    c = sub.add_parser("compile")
    c.add_argument("tree", type=Path)
    c.add_argument("out", type=Path)
    k = sub.add_parser("compare")
    k.add_argument("a", type=Path)
    k.add_argument("b", type=Path)
    args = parser.parse_args()
    if args.command == "compile":
        compile_tables(args.tree.resolve(), args.out.resolve())
    else:
        sys.exit(compare(args.a, args.b))


if __name__ == "__main__":
    main()
