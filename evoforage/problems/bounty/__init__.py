"""Bounty-hunting task allocation (Wicke, Freelan & Luke, "Bounty hunters and multiagent task
allocation", AAMAS 2015).

Light to import: the numba engine is loaded on first use of a name below.

    from evoforage.problems.bounty import make_experiment, simulate, scored
    cfg = make_experiment("static", steps=200_000)
    result = simulate(cfg, "complexp", seed=0)        # RunResult
    result.last10_total_bounty

CLI: :func:`evoforage.problems.bounty.cli.register`.
"""

from __future__ import annotations

from typing import Any

_EXPORTS = {
    "BountyConfig": "simulator",
    "RunResult": "simulator",
    "simulate": "simulator",
    "warmup": "simulator",
    "FEATURES": "simulator",
    "MethodSpec": "methods",
    "get_method": "methods",
    "scored": "methods",
    "METHODS": "methods",
    "METHOD_RESOLVERS": "methods",
    "ALL_METHODS": "methods",
    "TABLE_METHODS": "methods",
    "EXPERIMENTS": "experiments",
    "make_experiment": "experiments",
    "evaluate": "stats",
    "MethodStats": "stats",
    "register": "cli",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f"{__name__}.{mod}"), name)
    globals()[name] = value
    return value
