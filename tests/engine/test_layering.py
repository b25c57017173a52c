"""Which way the imports point: the engine and the primitive sets know no problem, and the
foraging world knows nothing of its compiled loop (the loop imports the world)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def imported_modules(path: Path) -> set[str]:
    """Every module a file imports, anywhere in it (function-level imports too)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found |= {f"{node.module}.{alias.name}" for alias in node.names}
    return found


@pytest.mark.parametrize("package", ["evoforage/engine", "primitives"])
def test_engine_and_primitive_sets_import_no_problem(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files
    for path in files:
        bad = sorted(m for m in imported_modules(path) if m.startswith("evoforage.problems"))
        assert not bad, f"{path.relative_to(ROOT)} imports {bad}"


def test_the_world_does_not_import_its_compiled_loop():
    world = ROOT / "evoforage/problems/foraging/world.py"
    assert not any("compiled_episode" in m for m in imported_modules(world))
    loop = ROOT / "evoforage/problems/foraging/compiled_episode.py"
    assert "evoforage.problems.foraging.world" in imported_modules(loop)
