"""The bounty package's modules import each other without a cycle (function-level imports
included), the method catalogue imports neither the simulator nor the GP side, and the
configuration and experiments load without numba."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import evoforage.problems.bounty as bounty

PACKAGE = "evoforage.problems.bounty"
ROOT = Path(bounty.__file__).parent


def imports_of(path: Path) -> set[str]:
    """Modules of the package that ``path`` imports anywhere (top level or inside functions)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level == 1:
                base = node.module
                names = [base] if base else [a.name for a in node.names]
            elif node.module and node.module.startswith(PACKAGE + "."):
                names = [node.module[len(PACKAGE) + 1:]]
            else:
                continue
            out.update(n.split(".")[0] for n in names)
        elif isinstance(node, ast.Import):
            out.update(a.name[len(PACKAGE) + 1:].split(".")[0] for a in node.names
                       if a.name.startswith(PACKAGE + "."))
    return out


def graph() -> dict[str, set[str]]:
    modules = {p.stem for p in ROOT.glob("*.py") if p.stem != "__init__"}
    return {m: imports_of(ROOT / f"{m}.py") & modules for m in modules}


def test_no_import_cycle_inside_the_package():
    g = graph()
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for n in sorted(g[m]):
            assert state.get(n) != 1, f"import cycle: {' -> '.join(path + [m, n])}"
            if n not in state:
                visit(n, path + [m])
        state[m] = 2

    for m in sorted(g):
        if m not in state:
            visit(m, [])


def test_layering():
    g = graph()
    assert g["methods"] == set()  # the catalogue: neither simulator nor problem
    assert g["config"] == set()
    assert "problem" not in g["simulator"] and "problem" not in g["loop"]
    assert {"simulator", "problem", "reference"}.isdisjoint(g["loop"] | g["policies"] | g["layout"])
    assert "simulator" in g["problem"] and "methods" in g["problem"]


def test_config_and_experiments_load_without_numba():
    code = ("import sys; from evoforage.problems.bounty.experiments import make_experiment; "
            "from evoforage.problems.bounty.methods import get_method; "
            "make_experiment('traps', 100); get_method('complexp'); "
            "assert 'numba' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
