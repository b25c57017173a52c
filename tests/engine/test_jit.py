"""Kernels specialised from a template: the bound functions are the ones called, the
fingerprint follows their source files, and the result is cached on disk like any numba
function (a closure over a dispatcher would be compiled afresh in every process)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

TEMPLATE = '''
def loop_template(x, n):
    for i in range(n):
        x = step(x, i)
    return x
'''

STEPS = '''
from numba import njit

@njit(inline="always")
def double(x, i):
    return 2.0 * x

@njit(inline="always")
def add_index(x, i):
    return x + i
'''

RUN = '''
import sys
sys.path.insert(0, {path!r})
from evoforage.engine.jit import specialise
import steps, template
double = specialise(template.loop_template, "double", step=steps.double)
add = specialise(template.loop_template, "add", step=steps.add_index)
print(double(1.0, 3), add(1.0, 4), double.fingerprint, add.fingerprint,
      sum(double.stats.cache_hits.values()), sum(add.stats.cache_hits.values()))
'''


@pytest.fixture
def modules(tmp_path):
    (tmp_path / "template.py").write_text(TEMPLATE)
    (tmp_path / "steps.py").write_text(STEPS)
    return tmp_path


def run(path) -> list[str]:
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(RUN.format(path=str(path)))],
                         capture_output=True, text=True, check=True)
    return out.stdout.split()


def test_specialisations_call_their_bindings_and_are_cached_on_disk(modules):
    first = run(modules)
    assert first[:2] == ["8.0", "7.0"]  # 1 * 2 ** 3; 1 + 0 + 1 + 2 + 3
    assert first[2] != first[3]
    assert first[4:] == ["0", "0"]  # compiled
    second = run(modules)
    assert second[:4] == first[:4]
    assert second[4:] == ["1", "1"]  # loaded from the cache


def test_editing_a_bound_functions_file_changes_the_fingerprint(modules):
    before = run(modules)
    (modules / "steps.py").write_text(STEPS.replace("2.0 * x", "3.0 * x"))
    after = run(modules)
    assert after[0] == "27.0" and after[2] != before[2]  # compiled anew, not loaded stale
    assert after[4] == "0"
