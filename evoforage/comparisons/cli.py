"""``evoforage compare ...`` subcommands: ``beacons-grid`` (the beacon world against the grid
ants on the same layout, :mod:`.beacons_grid`).

Wire into the main parser with::

    from evoforage.comparisons.cli import register
    register(subparsers)          # adds "compare" with "beacons-grid"

Each handler is ``(args) -> int``; bad input prints one line on stderr and returns 2. Heavy
imports (numba, matplotlib) happen inside the handlers. Tested in
``tests/comparisons/test_beacons_grid.py``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from evoforage.analysis.stats import mean_pm
from evoforage.argtypes import (BadInput, add_output_argument, add_world_flags, float_option,
                                world_options)

MAX_SEEDS = 1000
MAX_GRID_CELLS = 4_000_000
COMMANDS = ("beacons-grid",)


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``compare`` command group (with ``beacons-grid``)."""
    p = subparsers.add_parser("compare", help="comparisons between problems on the same "
                                              "layout (beacons against the grid ants)",
                              description="Comparisons between problems: one world against "
                                          "another on the same layout and seeds.")
    sub = p.add_subparsers(dest="compare_command", metavar="{" + ",".join(COMMANDS) + "}")
    p.set_defaults(func=_no_subcommand)

    g = sub.add_parser("beacons-grid", help="the beacon world against the grid ants (demo "
                                            "and utility models) on the same layout",
                       description="Run the beacon world and the grid ants of "
                                   "evoforage.problems.ants on the beacon task's layout "
                                   "discretised to the grid, on the same seeds: food "
                                   "delivered, the trail both ways, beacons against marked "
                                   "cells, and rank tests.")
    add_world_flags(g, "a beacon task: default, open, small, explore", MAX_SEEDS)
    g.add_argument("--cell", default=1.0, help="the grid's cell size in world units, 0.1 .. "
                                               "100 (default 1)")
    g.add_argument("--models", default="demo,utility", help="grid models, comma-separated: "
                                                            "demo, utility (default both)")
    add_output_argument(g, metavar="VERSUS.png", help="write delivered food and trail "
                                                      "lengths per world")
    g.add_argument("--json", action="store_true", help="print one JSON object")
    g.set_defaults(func=cmd_beacons_grid)
    return p


def _no_subcommand(args: argparse.Namespace) -> int:
    return _fail(f"choose a subcommand: {', '.join(COMMANDS)}")


def _fail(msg: str) -> int:
    print(f"evoforage compare: error: {msg}", file=sys.stderr)
    return 2


def _models(text: str) -> list[str]:
    from .beacons_grid import MODELS

    models = [m.strip() for m in str(text).split(",") if m.strip()]
    bad = [m for m in models if m not in MODELS]
    if not models or bad or len(set(models)) != len(models):
        raise BadInput(f"--models takes demo and/or utility, once each (got {text!r})")
    return models


def _fmt(mean, std, digits=1) -> str:
    return mean_pm(mean, std, digits, missing="—")


def cmd_beacons_grid(args: argparse.Namespace) -> int:
    """``evoforage compare beacons-grid``."""
    from evoforage.config import ConfigError
    from evoforage.problems.beacons.config import MAX_STEPS, load_task
    from evoforage.problems.beacons.grid import grid_cells

    from .beacons_grid import grid_task

    try:
        seeds, task, steps = world_options(args, load_task, MAX_SEEDS, MAX_STEPS)
        cell = float_option(args.cell, "--cell", 0.1, 100.0)
        models = _models(args.models)
        g = grid_cells(task, cell)
        if g["width"] * g["height"] > MAX_GRID_CELLS:
            raise BadInput(f"--cell {cell:g} gives a {g['width']} x {g['height']} grid, over "
                           f"{MAX_GRID_CELLS} cells")
        if g["width"] < 3 or g["height"] < 3:
            raise BadInput(f"--cell {cell:g} gives a {g['width']} x {g['height']} grid; the "
                           f"ants need at least 3 x 3")
        for model in models:
            grid_task(task, model, cell)  # the sites must land on free, distinct cells
    except ValueError as err:  # BadInput, ConfigError and the ants task's refusals
        return _fail(str(err).splitlines()[0])

    from .beacons_grid import plot_versus_grid, versus_grid

    t0 = time.perf_counter()
    result = versus_grid(task, seeds, steps, models=models, cell=cell)
    if args.output is not None:
        try:
            plot_versus_grid(result, args.output, inputs=[args.task])
        except ConfigError as err:
            return _fail(str(err))
        result["picture"] = str(args.output)
    result["wall_seconds"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps(result))
        return 0
    print("\n".join(versus_lines(result)))
    return 0


def versus_lines(result: dict) -> list[str]:
    """The table ``compare beacons-grid`` prints: one row per world, then the tests."""
    n = result["n"]
    g = result["grid"]
    lines = [f"compare beacons-grid: task {result['task']}, {result['steps']} steps, n = {n} "
             f"seed{'s' if n != 1 else ''} ({result['seeds'][0]}..{result['seeds'][-1]}); "
             f"grid {g['width']} x {g['height']} cells of {result['cell']:g}; shortest path "
             f"{result['shortest']:.1f} in the plane, "
             + ("none" if result["grid_shortest"] is None else f"{result['grid_shortest']:.1f}")
             + " on the grid",
             "| world | delivered | nest → food trail (seeds) | food → nest trail (seeds) | "
             "beacons / marked cells |", "|---|---|---|---|---|"]
    names = {"beacons": "beacons", "demo": "grid, demo", "utility": "grid, utility"}
    for r in result["rows"]:
        cells = [f"{_fmt(r[m]['mean'], r[m]['std'])} ({r[m]['n']}/{n})"
                 for m in ("to_food", "to_nest")]
        lines.append(f"| {names[r['world']]} | {_fmt(r['delivered']['mean'], r['delivered']['std'])} "
                     f"| {cells[0]} | {cells[1]} | {_fmt(r['memory']['mean'], r['memory']['std'])} |")
    lines.append("mean ± sample std over the seeds (the trails over the seeds with one); "
                 "two-sided Mann-Whitney, beacons against each grid model, Holm over the "
                 "family:")
    for t in result["tests"]:
        lines.append(f"  {t['measure']:9s} vs {t['against']:8s} p = {t['p']:.3g}"
                     + (" (significant)" if t["significant"] else ""))
    if "picture" in result:
        lines.append(f"picture: {result['picture']}")
    return lines


__all__ = ["cmd_beacons_grid", "register", "versus_lines"]
