"""The mesh corpus: real meshes from public PyPI packages (pybullet_data, robosuite's object
models), fetched into the cache folder, each imported (``haptics mesh-info``) and explored a
little by the physical hand; one markdown row per mesh (``studies.corpus``, docs/corpus.md).

Writes OUT/corpus.md and OUT/corpus.json, and prints the table as it goes. Usage:
    python scripts/mesh_corpus.py [--out runs/corpus] [--steps 200] [--only NAME ...]
        [--folder DIR] [--find-links DIR] [--timeout S] [--list]
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "disable")

from studies.corpus import CORPUS, TIMEOUT, BadCorpus, folder_items, run_corpus


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("runs/corpus"), help="output folder (default runs/corpus)")
    p.add_argument("--steps", type=int, default=200, help="exploration steps per mesh (default 200; 0: import only)")
    p.add_argument("--only", nargs="+", default=(), metavar="NAME", help="these corpus meshes only")
    p.add_argument("--folder", type=Path, help="run the meshes of this folder instead of the corpus")
    p.add_argument("--find-links", type=Path, action="append", default=[], help="a folder of wheels to look in first")
    p.add_argument("--timeout", type=float, default=TIMEOUT, help=f"seconds per mesh (default {TIMEOUT:.0f}; 0: none)")
    p.add_argument("--list", action="store_true", help="list the corpus (name, kind, source, licence) and stop")
    args = p.parse_args(argv)
    signal.signal(signal.SIGTERM, signal.default_int_handler)  # stopped: the mesh running is stopped with it
    if args.list:
        for e in CORPUS:
            print(f"{e.name:16s} {e.kind:11s} {e.source.label}: {e.member}  [{e.source.licence.split(' ')[0]}]")
        return 0
    try:
        rows = run_corpus(
            args.out,
            steps=args.steps,
            only=args.only,
            items=folder_items(args.folder) if args.folder else None,
            find_links=args.find_links,
            timeout=args.timeout or None,
        )
    except BadCorpus as e:
        print(f"mesh_corpus: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"mesh_corpus: interrupted; the rows so far are in {args.out}/corpus.md", file=sys.stderr)
        return 130
    print(f"written to {args.out}: corpus.md, corpus.json", file=sys.stderr)
    return 0 if rows else 1


if __name__ == "__main__":
    sys.exit(main())
