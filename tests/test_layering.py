"""The shape of the code: three floors with imports going one way, and no import cycles.

The world (``haptics``) imports nothing of the learner or the studies; the learner (``learning``)
imports the world's interface (``haptics.interface``) and nothing else of it; the studies
(``studies``) may import both. Every import counts, those made inside functions included: they
are parsed from the source with ``ast``, not observed at run time.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FLOORS = ("haptics", "learning", "studies")
"""Packages from the bottom floor up."""
LEARNER_DOOR = {"haptics.interface"}
"""All that the learner may import of the world."""


def modules() -> dict[str, Path]:
    out = {}
    for package in FLOORS:
        for path in (ROOT / package).rglob("*.py"):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            out[name.removesuffix(".__init__")] = path
    return out


def imports(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The project modules ``name`` imports anywhere in its source, resolved to module names
    (``from a.b import c`` is ``a.b.c`` when that is a module, else ``a.b``)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parts, base] if base else parts)
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names]
        else:
            continue
        for target in targets:
            while target and target not in known:
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


def graph() -> dict[str, set[str]]:
    known = modules()
    return {name: imports(name, path, known) for name, path in known.items()}


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def floor(module: str) -> int:
    return FLOORS.index(module.split(".")[0])


def test_there_are_no_import_cycles_counting_imports_inside_functions():
    assert cycles(graph()) == []


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_imports_go_down_the_floors_only():
    upward = [(m, t) for m, targets in graph().items() for t in targets if floor(t) > floor(m)]
    assert upward == []


def test_the_learner_imports_only_the_world_interface():
    seen = {(m, t) for m, targets in graph().items() if floor(m) == 1 for t in targets if floor(t) == 0}
    assert {t for _, t in seen} <= LEARNER_DOOR, sorted(seen)


def test_the_world_interface_imports_nothing_of_the_project():
    assert graph()["haptics.interface"] == set()


@pytest.mark.parametrize("package", FLOORS)
def test_argument_parsing_lives_only_in_entry_points(package):
    """The command line (``studies/cli.py`` and its argument types, ``studies/arguments.py``) and
    the scripts parse arguments; libraries take dataclasses."""
    for path in sorted((ROOT / package).rglob("*.py")):
        if path in (ROOT / "studies" / "cli.py", ROOT / "studies" / "arguments.py"):
            continue
        tree = ast.parse(path.read_text())
        names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        names |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
        assert "argparse" not in names, path


def test_nothing_refers_to_files_outside_the_repository():
    """A clone carries every definition its code and documents cite (``docs/model.md``)."""
    folders = ("haptics", "learning", "studies", "scripts", "docs", "assets")
    kinds = (".py", ".md", ".c", ".xml", ".sh")
    places = [ROOT / "README.md", *(p for d in folders for p in (ROOT / d).rglob("*") if p.suffix in kinds)]
    for path in places:
        text = path.read_text()
        for outside in ("shared/", "MODEL.md", "PHYSICS.md", "STYLE.md", "../paper"):
            assert outside not in text, f"{path.relative_to(ROOT)} mentions {outside}"
