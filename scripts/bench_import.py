"""Benchmark: importing a concave mesh (``haptics mesh-info``), cold and cached, against a box.

The import timed is ``studies.describe.mesh_info(path)``: it reads and repairs the file, cuts its
patches, works out its convex parts (CoACD in a child process, or the fallback) and checks where
the palm rests. Cold is a fresh cache folder, cached the same folder again. Times are CPU seconds
of this process (``time.process_time``) and of its children once joined (``RUSAGE_CHILDREN``:
CoACD's child), and wall seconds; the ratio is against importing a box mesh in the same run.
``--busy`` runs a CPU burner on every core during a second cold import and says whether its
parts are the same, byte for byte, as the first's. The default mesh is generated: a torus
22 cm across of 20 000 faces, its surface roughened by 0.3 mm (seed 0) as a scan's is.
Targets (issue 35): at most 60 s of CPU cold, at most 3 s cached, the same parts busy as idle.
Usage:
    python scripts/bench_import.py [PATH] [--units cm | --scale S] [--busy]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

os.environ.setdefault("MUJOCO_GL", "disable")

from haptics.files import CACHE_ENV
from studies.describe import mesh_info

TARGET_COLD = 60.0
"""CPU seconds a 20 000-face mesh may take to import cold (issue 35)."""
TARGET_CACHED = 3.0
"""CPU seconds it may take cached."""


def rough_torus(folder: Path) -> Path:
    """A torus 22 cm across (major radius 8 cm, tube 3 cm), 200 x 50 sections (20 000 faces),
    each vertex moved along its normal by up to 0.3 mm (seed 0): concave, and rough as a scan."""
    torus = trimesh.creation.torus(major_radius=0.08, minor_radius=0.03, major_sections=200, minor_sections=50)
    rng = np.random.default_rng(0)
    torus.vertices += torus.vertex_normals * rng.uniform(-0.0003, 0.0003, size=(len(torus.vertices), 1))
    path = folder / "rough_torus.stl"
    torus.export(path)
    return path


def box(folder: Path) -> Path:
    """A 10 cm cube (2 x 2 x 2 cells): the baseline."""
    path = folder / "box.stl"
    trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(path)
    return path


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed(path: Path, cache: Path, units: str | None, scale: float | None = None) -> tuple[float, float, float, object]:
    """(own CPU s, children's CPU s, wall s, report) of one import into the cache folder ``cache``."""
    os.environ[CACHE_ENV] = str(cache)
    own, children, wall = time.process_time(), children_cpu(), time.perf_counter()
    report = mesh_info(path, scale=scale, units=units)
    return time.process_time() - own, children_cpu() - children, time.perf_counter() - wall, report


def parts_of(cache: Path) -> list[bytes]:
    """The cached convex parts in ``cache``, as bytes (empty when the mesh is convex or a box)."""
    out = []
    for file in sorted((cache / "coacd").glob("*.npz")):
        with np.load(file) as z:
            out += [z[f"{kind}{i}"].tobytes() for i in range(int(z["n"])) for kind in "vf"]
    return out


def line(label: str, own: float, children: float, wall: float, baseline: float | None = None) -> str:
    cpu = own + children
    ratio = f"  {cpu / baseline:6.1f} x box" if baseline else ""
    return f"{label:<22} CPU {cpu:7.2f} s (own {own:6.2f}, children {children:6.2f})  wall {wall:7.2f} s{ratio}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("path", nargs="?", type=Path, help="a mesh file (default: a generated rough torus)")
    parser.add_argument("--units", default=None, help="the file's units, as mesh-info --units takes them")
    parser.add_argument("--scale", type=float, default=None, help="cells per unit of the file, as mesh-info --scale")
    parser.add_argument("--busy", action="store_true", help="a second cold import with every core busy")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_import_") as tmp:
        folder = Path(tmp)
        path = args.path or rough_torus(folder)
        timed(box(folder), folder / "cache-warm", None)  # first imports of modules, not timed
        base = timed(box(folder), folder / "cache-box", None)
        print(line("box (cold)", *base[:3]))
        baseline = base[0] + base[1]
        cold = timed(path, folder / "cache-cold", args.units, args.scale)
        report = cold[3]
        print(f"{path.name}: {report.faces} faces, {report.final_faces} after repair; {report.collision}")
        print(line("cold", *cold[:3], baseline))
        cached = timed(path, folder / "cache-cold", args.units, args.scale)
        print(line("cached", *cached[:3], baseline))
        ok = cold[0] + cold[1] <= TARGET_COLD and cached[0] + cached[1] <= TARGET_CACHED
        if args.busy:
            burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(os.cpu_count() or 1)]
            try:
                busy = timed(path, folder / "cache-busy", args.units, args.scale)
            finally:  # reaped after the import is measured: their CPU is not the import's
                for burner in burners:
                    burner.kill()
                    burner.wait()
            same = parts_of(folder / "cache-busy") == parts_of(folder / "cache-cold")
            print(line(f"cold, {len(burners)} cores busy", *busy[:3], baseline))
            print(f"parts busy and idle: {'identical' if same else 'DIFFERENT'}")
            ok = ok and same
        print(f"targets (cold <= {TARGET_COLD:g} s CPU, cached <= {TARGET_CACHED:g} s): {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
