"""Results before and after a change of the code's shape: the same fixed set of commands run on
two source trees, their JSON compared.

The commands cover every world with each learner (explore on the reference rules, the
physics-checked table and live MuJoCo, a posed object, a curved mesh), goal-oriented learning
in each mode, check-physics, compile, graph, mesh-info on a polycube and a sphere, and a short
reproduction sweep. Each tree runs with its own cache folder, so that it compiles its own
physics tables. Two runs are the same when their JSON is identical except for wall times and
package versions; a result's ``config`` may be laid out anew (the learner's configuration as
one ``{"name", ...}`` field where it was a name beside one sub-configuration per learner) and
may gain or lose descriptive keys, which are listed, never hidden.

    python scripts/same_results.py run TREE OUT     # run the commands on the checkout TREE
    python scripts/same_results.py compare A B      # compare two OUT folders; exit 1 if they differ

For example, before and after a redesign::

    git worktree add /tmp/before <commit>
    python scripts/same_results.py run /tmp/before runs/same/before
    python scripts/same_results.py run . runs/same/after
    python scripts/same_results.py compare runs/same/before runs/same/after
"""

from __future__ import annotations

import argparse
import gzip
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

EXPLORE = ["--landmarks", "4", "--window", "300", "--json", "--quiet"]
MESHES = ("L.stl", "sphere.stl")
COMMANDS: dict[str, list[str]] = {
    "explore-reference-msom": ["explore", "--seeds", "3", "--steps", "1500", "--heldout-steps", "300", *EXPLORE],
    "explore-reference-hopfield": ["explore", "--learner", "hopfield", "--seeds", "3", "--steps", "1500",
                                   "--heldout-steps", "300", *EXPLORE],
    "explore-reference-clone": ["explore", "--learner", "clone", "--seeds", "2", "--steps", "2600",
                                "--heldout-steps", "300", *EXPLORE],
    "explore-reference-palm-cuboid": ["explore", "--object", "cuboid", "--hand", "unarticulated", "--seeds", "3",
                                      "--steps", "1500", "--heldout-steps", "300", *EXPLORE],
    "explore-table-msom": ["explore", "--world", "table", "--seeds", "3", "--steps", "1500",
                           "--heldout-steps", "300", *EXPLORE],
    "explore-table-hopfield": ["explore", "--world", "table", "--learner", "hopfield", "--seeds", "2",
                               "--steps", "1500", "--heldout-steps", "300", *EXPLORE],
    "explore-table-clone": ["explore", "--world", "table", "--object", "cuboid", "--learner", "clone", "--seeds", "2",
                            "--steps", "2600", "--heldout-steps", "300", *EXPLORE],
    "explore-mujoco-msom": ["explore", "--world", "mujoco", "--seeds", "2", "--steps", "400", "--heldout-steps", "100",
                            *EXPLORE],
    "explore-mujoco-hopfield-posed": ["explore", "--world", "mujoco", "--learner", "hopfield", "--seeds", "2",
                                      "--steps", "400", "--heldout-steps", "100", "--object-pose", "random",
                                      "--heldout-pose", "random", *EXPLORE],
    "explore-mujoco-clone-world-frame": ["explore", "--world", "mujoco", "--learner", "clone", "--seeds", "1",
                                         "--steps", "1300", "--heldout-steps", "100", "--object-pose", "random",
                                         "--frame", "world", *EXPLORE],
    "explore-mujoco-sphere": ["explore", "--object", "{meshes}/sphere.stl", "--world", "mujoco", "--seeds", "2",
                              "--steps", "200", "--heldout-steps", "50", *EXPLORE],
    "explore-mujoco-polycube": ["explore", "--object", "{meshes}/L.stl", "--world", "mujoco", "--seeds", "2",
                                "--steps", "300", "--heldout-steps", "50", *EXPLORE],
    "reach-paper": ["reach", "--seeds", "3", "--epochs", "300", "--representation-epochs", "20", "--out",
                    "{out}/reach-paper", "--json", "--quiet"],
    "reach-paper-literal": ["reach", "--mode", "paper-literal", "--seeds", "3", "--epochs", "300",
                            "--representation-epochs", "20", "--out", "{out}/reach-paper-literal", "--json", "--quiet"],
    "reach-improved-table": ["reach", "--mode", "improved", "--world", "table", "--landmarks", "4", "--seeds", "3",
                             "--epochs", "300", "--representation-epochs", "20", "--out", "{out}/reach-improved-table",
                             "--json", "--quiet"],
    "reach-improved-hopfield": ["reach", "--mode", "improved", "--learner", "hopfield", "--seeds", "2", "--epochs",
                                "120", "--representation-epochs", "20", "--out", "{out}/reach-improved-hopfield",
                                "--json", "--quiet"],
    "check-physics-cube": ["check-physics", "--walk", "300", "--json", "--quiet"],
    "check-physics-L": ["check-physics", "--object", "{meshes}/L.stl", "--walk", "100", "--json", "--quiet"],
    "compile-1x1x1": ["compile", "--object", "1x1x1", "--runs", "2", "--out", "{out}/table-1x1x1.json", "--json",
                      "--quiet"],
    "graph-cube": ["graph", "--object", "cube", "--json"],
    "graph-cuboid-palm": ["graph", "--object", "cuboid", "--hand", "unarticulated", "--json"],
    "mesh-info-polycube": ["mesh-info", "{meshes}/L.stl", "--json"],
    "mesh-info-sphere": ["mesh-info", "{meshes}/sphere.stl", "--json"],
}  # fmt: skip
"""Each command's name and arguments (``{out}``: the run's folder; ``{meshes}``: the mesh files)."""
REPRODUCE = (
    "import sys\nfrom {package}.reproduce import Scale, reproduce\n"
    "scale = Scale(seeds=3, steps=800, heldout=200, epochs=150, reach_landmarks=(0, 4), representation_epochs=10)\n"
    "reproduce(sys.argv[1], scale, 'local', 2, log=lambda m: None)\n"
)
"""A short reproduction sweep (the same code paths as ``haptics reproduce``, at a small scale)."""
IGNORED = {"wall_s", "pairs_wall_s", "cpu_s", "versions"}
"""Keys whose values differ between any two runs (times) or describe the machine (versions)."""
CITATION = re.compile(r"\(\S+\.md section (\d+)\)")
"""A citation of the model's document in a result's prose, such as a claim's reason; the document
may move (it moved into the repository), so citations compare by their section alone."""
LEARNERS = ("msom", "hopfield", "clone")


def write_meshes(folder: Path) -> None:
    """An L of five 5 cm cells and a sphere 20 cm across, the same files for both trees."""
    import numpy as np
    import trimesh

    folder.mkdir(parents=True, exist_ok=True)
    cells = {(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 0, 1), (0, 0, 2)}
    unit = trimesh.creation.box(extents=(1.0, 1.0, 1.0))  # its faces, each cell's outward square twice
    vertices, faces = [], []
    for cell in sorted(cells):
        for tri, normal in zip(unit.triangles, unit.face_normals, strict=True):
            beyond = tuple(int(c + n) for c, n in zip(cell, normal.round(), strict=True))
            if beyond not in cells:  # a face no other cell covers
                faces.append([len(vertices), len(vertices) + 1, len(vertices) + 2])
                vertices += [(v + 0.5 + np.asarray(cell)) * 0.05 for v in tri]
    mesh = trimesh.Trimesh(vertices, faces)
    mesh.merge_vertices()
    mesh.export(folder / "L.stl")
    trimesh.creation.icosphere(subdivisions=4, radius=0.1).export(folder / "sphere.stl")


def command_line(tree: Path) -> list[str]:
    """How to start the tree's own ``haptics`` command, whichever package holds it."""
    module = "studies.cli" if (tree / "studies" / "cli.py").exists() else "haptics.cli"
    return [sys.executable, "-c", f"import sys; from {module} import main; sys.exit(main(sys.argv[1:]))"]


def run(tree: Path, out: Path, meshes: Path) -> int:
    tree, out = tree.resolve(), out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    if not all((meshes / m).exists() for m in MESHES):
        write_meshes(meshes)
    env = {**os.environ, "PYTHONPATH": str(tree), "MUJOCO_GL": "disable", "HAPTICS_CACHE": str(out / "cache")}
    failures = 0
    for name, args in COMMANDS.items():
        args = [a.format(out=out, meshes=meshes.resolve()) for a in args]
        started = time.perf_counter()
        r = subprocess.run([*command_line(tree), *args], cwd=tree, env=env, capture_output=True, text=True)
        took = time.perf_counter() - started
        if r.returncode != 0:
            failures += 1
            print(f"{name}: FAILED ({r.returncode}): {r.stderr.strip().splitlines()[-1:]}")
            continue
        (out / f"{name}.json").write_text(r.stdout)
        print(f"{name}: {took:.0f} s")
    package = "studies" if (tree / "studies").is_dir() else "haptics"
    started = time.perf_counter()
    r = subprocess.run(
        [sys.executable, "-c", REPRODUCE.format(package=package), str(out / "reproduce")],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
    )
    failures += r.returncode != 0
    failed = "FAILED " + r.stderr.strip()[-300:] + " " if r.returncode else ""
    print(f"reproduce: {failed}{time.perf_counter() - started:.0f} s")
    return 1 if failures else 0


def new_layout(config: dict) -> dict:
    """A result's ``config`` with the learner's configuration as one ``{"name", ...}`` field."""
    config = dict(config)
    if isinstance(config.get("learner"), str) and any(k in config for k in LEARNERS):
        name = config["learner"]
        config["learner"] = {"name": name, **config.get(name, {})}
    elif isinstance(config.get("learner"), str) and isinstance(config.get("config"), dict):
        config["config"] = new_layout(config["config"])
    for key in LEARNERS:
        config.pop(key, None)
    config.pop("map_side", None)  # the learner's size, now in the learner's configuration
    return config


def compare_values(a, b, where: str, differences: list[str], config_keys: list[str]) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        inside_config = where.endswith("config")
        if inside_config:
            a, b = new_layout(a), new_layout(b)
        for key in sorted(set(a) | set(b)):
            if key in IGNORED:
                continue
            path = f"{where}.{key}" if where else key
            if key not in a or key not in b:
                if inside_config or ".config" in where or where.startswith("config"):
                    config_keys.append(f"{path} {'added' if key in b else 'removed'}")
                else:
                    differences.append(f"{path}: only in the {'second' if key in b else 'first'}")
                continue
            compare_values(a[key], b[key], path, differences, config_keys)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            compare_values(x, y, f"{where}[{i}]", differences, config_keys)
    elif a != b:
        differences.append(f"{where}: {str(a)[:80]} != {str(b)[:80]}")


def outputs(folder: Path) -> dict[str, object]:
    """Every JSON a run left (commands, reach folders, the table, the reproduction), and the
    reach runs' per-epoch tables, by a name relative to the folder; the folder's own path in
    them reads ``{out}``, and citations of the model's document read by section (``CITATION``)."""
    found: dict[str, object] = {}
    for path in sorted(folder.rglob("*")):
        rel = str(path.relative_to(folder))
        if rel.startswith("cache/kernels") or path.suffix == ".png" or not path.is_file():
            continue
        if path.suffix == ".json":
            text = path.read_text().strip().replace(str(folder.resolve()), "{out}")
            text = CITATION.sub(r"(the model, section \1)", text)
            found[rel] = json.loads(text) if text else None
        elif path.name.endswith(".csv.gz"):
            found[rel] = gzip.decompress(path.read_bytes()).decode().splitlines()
        elif path.suffix in (".csv", ".md"):
            found[rel] = path.read_text().splitlines()
    found.pop("reproduce/REPORT.md", None)  # prose with a wall time; claims.json holds its content
    return found


def compare(first: Path, second: Path) -> int:
    a, b = outputs(first), outputs(second)
    same = True
    for name in sorted(set(a) | set(b)):
        if name not in a or name not in b:
            same = False
            print(f"{name}: only in {first if name in a else second}")
            continue
        if name.endswith("checkpoint.json"):
            continue  # states, not results (the random generators' states and run facts)
        differences: list[str] = []
        config_keys: list[str] = []
        compare_values(a[name], b[name], "", differences, config_keys)
        if differences:
            same = False
            print(f"{name}: DIFFERS ({len(differences)}): " + "; ".join(differences[:5]))
        else:
            print(f"{name}: identical" + (f" (config: {', '.join(sorted(set(config_keys)))})" if config_keys else ""))
    print("results identical" if same else "results DIFFER")
    return 0 if same else 1


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="what", required=True)
    r = sub.add_parser("run", help="run the commands on a source tree")
    r.add_argument("tree", type=Path)
    r.add_argument("out", type=Path)
    r.add_argument("--meshes", type=Path, help="where the mesh files are (default: OUT/../meshes)")
    c = sub.add_parser("compare", help="compare two runs' outputs")
    c.add_argument("first", type=Path)
    c.add_argument("second", type=Path)
    args = p.parse_args(argv)
    if args.what == "run":
        return run(args.tree, args.out, args.meshes or args.out.resolve().parent / "meshes")
    return compare(args.first, args.second)


if __name__ == "__main__":
    sys.exit(main())
