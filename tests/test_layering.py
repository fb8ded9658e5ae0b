"""The shape of the code: the learner reaches the world only through the World interface."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
    return out


def test_learning_imports_only_the_world_interface_from_haptics():
    for path in sorted((ROOT / "learning").glob("*.py")):
        from_haptics = {m for m in imported_modules(path) if m == "haptics" or m.startswith("haptics.")}
        assert from_haptics <= {"haptics.world"}, f"{path.name} imports {sorted(from_haptics)}"


def test_argument_parsing_lives_only_in_entry_points():
    for package in ("haptics", "learning"):
        for path in sorted((ROOT / package).glob("*.py")):
            if path.name != "cli.py":
                assert "argparse" not in imported_modules(path), path
