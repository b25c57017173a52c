"""The bounty package's layering: the method catalogue imports neither the simulator nor the
GP side, and the configuration and experiments load without numba."""

from __future__ import annotations

import subprocess
import sys

from tests.test_import_graph import graph as project_graph

PACKAGE = "evoforage.problems.bounty."


def graph() -> dict[str, set[str]]:
    """The package's modules and which of them each imports (the project-wide graph, read
    from the source, cut down to the package; cycles are checked project-wide)."""
    return {m[len(PACKAGE):]: {t[len(PACKAGE):] for t in ts if t.startswith(PACKAGE)}
            for m, ts in project_graph().items() if m.startswith(PACKAGE)}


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
