"""Foraging's own commands: ``evoforage foraging simulate`` (also ``evoforage simulate``),
``evoforage foraging table`` (the study's Figures 11 / 12 as a table, ``--claims`` the report's
claims checked), ``evoforage foraging plot study`` (the same as bars), ``evoforage foraging
cost`` (a study's projected wall time) and ``evoforage foraging ablation`` (a study with
factors, cell by cell)."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

from evoforage.argtypes import (SEED_DEFAULT, WORKERS_CEILING, add_output_argument, bounded_int,
                                positive_int, seed as seed_type)
from evoforage.errors import ConfigError
from evoforage.outputs import check_writable, save_figure
# the foraging plugin's replay hook imports it from here
from evoforage.problems.foraging.replay import replay_best_team  # noqa: F401


def cmd_simulate(args) -> int:
    from evoforage.problems.foraging.config import (
        load_morphology, load_task, morphology_from_text, with_overrides,
    )
    from evoforage.problems.foraging.controllers import make_controller
    from evoforage.problems.foraging.render import run_and_render
    from evoforage.problems.foraging.replay import best_team_of
    from evoforage.problems.foraging.world import ForagingWorld
    from evoforage.problems.runref import is_run_ref
    from evoforage.progress import print_json

    if args.render and Path(args.render).suffix.lower() not in (".png", ".gif"):
        raise ConfigError("--render", None, "", f"{args.render}: give a .png (the last step) "
                          "or a .gif (the episode)")
    replaying = is_run_ref(args.controller)
    if not (args.controller in ("random", "heuristic") or replaying):
        raise ConfigError("--controller", None, "", f"unknown controller {args.controller!r} "
                          "(random, heuristic, run:RUN_ID[@DB])")
    seed = args.seed
    recorded = None
    if replaying:
        exp, controller, best_seed, recorded = best_team_of(args.controller, args.db)
        morph = morphology_from_text(exp.morphology_yaml, exp.morphology_name)
        task = load_task(args.task) if args.task else exp.task
        if seed is None:
            seed = best_seed
        if args.morphology:
            other = load_morphology(args.morphology)
            if other.source_text != morph.source_text:
                print(f"note: replaying with the run's morphology {morph.name}", file=sys.stderr)
    else:
        if not args.morphology:
            raise ConfigError("<command line>", None, "MORPHOLOGY", "a morphology file is required")
        morph = load_morphology(args.morphology)
        task = load_task(args.task or "small")
        controller = make_controller(args.controller, morph)
    seed = SEED_DEFAULT if seed is None else seed
    task = with_overrides(task, steps=args.steps, robots=args.robots)
    if replaying and len(controller.tree_strings) != task.robots:
        controller.set_trees([controller.tree_strings[i % len(controller.tree_strings)]
                              for i in range(task.robots)])
    world = ForagingWorld(task, morph)
    inputs = [args.db, args.morphology, getattr(args, "task", None)]
    result = run_and_render(world, controller, seed, args.render, inputs=inputs)
    out = result.to_dict()
    if args.json:
        out.pop("events")
        out.update({"morphology": morph.name, "task": task.name, "controller": args.controller,
                    "seed": seed, "events": len(result.events)})
        if recorded is not None:
            out["recorded_team_fitness"] = recorded
        print_json(out)
    else:
        total = sum(task.resources.values())
        got = sum(result.collected.values())
        print(f"{morph.name} on {task.name}, controller {args.controller}, seed {seed}"
              + (" (the recorded episode's seed)" if recorded is not None and args.seed is None
                 else ""))
        print(f"  steps {result.steps}{' (all collected)' if result.finished else ''}")
        print(f"  collected {got}/{total}  {result.collected}   knocked out {result.knocked_out}")
        print(f"  team fitness {result.team_fitness:.2f}   "
              f"individual fitness max {max(result.individual_fitness):.2f} "
              f"sum {sum(result.individual_fitness):.2f}")
        if recorded is not None:
            print(f"  recorded team fitness {recorded:.2f}")
        if args.render:
            print(f"  rendered to {args.render}")
    return 0


def cmd_table(args) -> int:
    from evoforage.analysis.data import open_db
    from evoforage.problems.foraging.results import by_large_task, format_study_table, study_table
    from evoforage.progress import print_json

    if args.claims:
        from evoforage.problems.foraging.claims import check_claims, format_claims
        from evoforage.problems.foraging.last_generation import one_study_last_generations

        last = one_study_last_generations(args.db)
        claims = check_claims(last, args.statistic)
        if args.json:
            print_json([{**c.to_dict(), "statistic": args.statistic} for c in claims])
        else:
            print(format_claims(claims, args.statistic))
        return 0
    table = by_large_task(study_table(open_db(args.db)))
    if args.json:
        print_json(table.to_dict(orient="records"))
    else:
        print("the last generation's team fitness: the maximum, mean and median over its "
              "episodes, each as mean ± sd over seeds (no spread for one seed); individual: "
              "the maximum (morphologies sorted by the large task's maximum team fitness)")
        print(format_study_table(table))
    return 0


def cmd_plot(args) -> int:
    import matplotlib

    matplotlib.use("Agg")  # a file is written: no display needed
    from evoforage.analysis.data import open_db
    from evoforage.problems.foraging.results import study_bars
    from evoforage.store.db import RunStore

    check_writable(args.output, [args.db])
    with RunStore(args.db, read_only=True) as store:  # a bad database is one line, exit 2
        for run_id in args.run or []:
            store.run(run_id)  # an unknown run is an error, not an empty picture
    fig = study_bars(open_db(args.db), args.run, args.statistic)
    save_figure(fig, args.output, [args.db], dpi=110)
    print(f"wrote {args.output}")
    return 0


def cmd_cost(args) -> int:
    from evoforage.analysis.data import open_db
    from evoforage.problems import load_study_file
    from evoforage.problems.foraging.cost import measure, project
    from evoforage.progress import print_json

    plugin, name, experiments = load_study_file(args.study, "foraging")
    if plugin.name != "foraging":
        raise ConfigError(args.study, None, "problem", "`foraging cost` projects foraging "
                          "studies only")
    try:
        measured = measure(open_db(args.db), args.run)
    except ValueError as err:
        raise ConfigError(args.db, None, "", str(err)) from None
    costed = measured  # what the projection takes a step to cost
    if args.us_per_step is not None:  # the episode lengths measured, the cost given
        if not 0 < args.us_per_step <= 1e6:
            raise ConfigError("--us-per-step", None, "", f"must be in (0, 1000000] µs, not "
                              f"{args.us_per_step:g}")
        costed = replace(measured,
                         wall_seconds=args.us_per_step * 1e-6 * measured.critical_steps)
    from evoforage.engine.evaluators import default_in_flight
    from evoforage.problems.foraging.problem import ForagingProblem

    per_generation = ForagingProblem(experiments[0]).tasks_per_generation(
        experiments[0].gp.population)
    projections = []
    for w in args.workers or [2, 64]:
        projections.append(project(costed, experiments, w))
        flight = args.runs_in_flight or default_in_flight(w, per_generation)
        if flight > 1 and len(experiments) > 1:
            projections.append(project(costed, experiments, w, in_flight=flight))
    if args.json:
        print_json({"measured": measured.to_dict(), "us_per_step_given": args.us_per_step,
                    "study": name, "projected": projections})
        return 0
    m = measured
    print(f"measured in {args.db}{' (the runs given)' if args.run else ''}: {m.runs} runs, "
          f"{m.evaluations:,} evaluations, {m.world_steps:,} world steps in "
          f"{m.wall_seconds / 60:.1f} min of wall time: {1e6 * m.seconds_per_step:.1f} µs a "
          f"world step on one worker, everything included"
          + (f"; projected at {args.us_per_step:g} µs a step" if args.us_per_step else ""))
    first = projections[0]
    print(f"projected {args.study} ({name}: {first['runs']} runs, {first['evaluations']:,} "
          f"evaluations, {per_generation} a generation):")
    for p in projections:
        how = ("one run after another" if p["in_flight"] == 1
               else f"{p['in_flight']} runs in flight")
        print(f"  {p['workers']:>4} workers: {p['hours']:8.1f} h  ({how})")
    if first["tasks_at_full_length"]:
        print(f"  (episodes of {', '.join(first['tasks_at_full_length'])} taken at full length: "
              f"the database never ran that task)")
    return 0


STATISTIC_CHOICES = ("max", "mean", "median")


def cmd_ablation(args) -> int:
    from evoforage.problems.foraging.ablation import study_ablation
    from evoforage.problems.foraging.claims import format_ablation
    from evoforage.progress import print_json

    results = study_ablation(args.study, args.db, args.statistic)
    if args.json:
        print_json({"study": args.study, "statistic": args.statistic,
                    "cells": [r.to_dict() for r in results]})
    else:
        print(format_ablation(results, args.statistic))
    return 0


def add_ablation(sub, default_db: str) -> None:
    a = sub.add_parser("ablation", help="a study with factors, cell by cell: the ultrasonic "
                                        "over typed-only gap per task, and each cell against "
                                        "the baseline",
                       description="Each cell of STUDY.yaml's factors, from the finished runs "
                                   "in the database (a cell still running shows how many "
                                   "have finished): the ultrasonic-only morphologies against "
                                   "the typed-only ones per task, and the cell against the "
                                   "baseline per morphology and task, one-sided Mann-Whitney "
                                   "U tests, Holm-corrected.")
    a.add_argument("study", metavar="STUDY.yaml", help="the study with factors")
    a.add_argument("--statistic", choices=STATISTIC_CHOICES, default="max",
                   help="the last generation's maximum team fitness over its episodes (the "
                        "report's), or their mean or median (default max)")
    a.add_argument("--db", default=default_db, help=f"study database (default {default_db})")
    a.add_argument("--json", action="store_true", help="print one JSON object")
    a.set_defaults(func=cmd_ablation)


def add_table(sub, default_db: str) -> None:
    t = sub.add_parser("table", help="the foraging study's Figures 11 / 12 as a table: "
                                     "morphology x task")
    t.add_argument("--claims", action="store_true",
                   help="the report's claims about morphologies instead, each checked with "
                        "Mann-Whitney U tests (Holm-corrected)")
    t.add_argument("--statistic", choices=STATISTIC_CHOICES, default="max",
                   help="--claims on the last generation's maximum team fitness over its "
                        "episodes (the report's), or their mean or median (default max)")
    t.add_argument("--db", default=default_db, help=f"study database (default {default_db})")
    t.add_argument("--json", action="store_true", help="print the rows as JSON")
    t.set_defaults(func=cmd_table)


def add_plot(sub, default_db: str) -> None:
    p = sub.add_parser("plot", help="the foraging study's figures: study (Figures 11 / 12 as bars)",
                       description="study: the last generation's best team and individual "
                                   "fitness per morphology and task, median over seeds with "
                                   "interquartile ranges (the report's Figures 11 / 12).")
    p.add_argument("kind", choices=["study"])
    p.add_argument("--db", default=default_db, help=f"study database (default {default_db})")
    p.add_argument("--run", type=positive_int, action="append", metavar="RUN_ID",
                   help="limit to these runs (repeatable)")
    p.add_argument("--statistic", choices=STATISTIC_CHOICES, default="max",
                   help="bars of the last generation's maximum fitness (the report's), or its "
                        "mean or median (default max)")
    add_output_argument(p, required=True, aliases=("--out",), metavar="OUT.png",
                        help="the picture to write")
    p.set_defaults(func=cmd_plot)


def add_cost(sub, default_db: str) -> None:
    c = sub.add_parser("cost", help="a study database's measured cost per world step, and the "
                                    "projected wall time of STUDY.yaml's runs")
    c.add_argument("study", metavar="STUDY.yaml", help="the foraging study to project")
    c.add_argument("--workers", type=bounded_int(1, WORKERS_CEILING), action="append", metavar="N",
                   help="project on N workers (repeatable; default 2 and 64)")
    c.add_argument("--runs-in-flight", type=bounded_int(1, 256), default=None,
                   dest="runs_in_flight", metavar="K",
                   help="also project K runs at once, as `sweep --runs-in-flight K` (default: "
                        "the sweep's own default for each worker count)")
    c.add_argument("--us-per-step", type=float, default=None, dest="us_per_step", metavar="US",
                   help="project at this cost per world step (µs, one worker) instead of the "
                        "measured one; the episode lengths are still the database's")
    c.add_argument("--run", type=positive_int, action="append", metavar="RUN_ID",
                   help="measure these runs only (repeatable; default all)")
    c.add_argument("--db", default=default_db, help=f"study database (default {default_db})")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.set_defaults(func=cmd_cost)


def add_simulate(sub, default_db: str) -> None:
    sim = sub.add_parser("simulate", help="run one foraging episode with a fixed or replayed "
                                          "controller")
    sim.add_argument("morphology", nargs="?", help="morphology YAML (or a shipped name, e.g. 3U)")
    sim.add_argument("--task", help="small | medium | large | TASK.yaml (default small, or the "
                                     "run's task for run:RUN_ID)")
    sim.add_argument("--controller", default="heuristic",
                     help="random | heuristic | run:RUN_ID[@DB] (the run's best recorded "
                          "team) (default heuristic)")
    sim.add_argument("--seed", type=seed_type, default=None,
                     help="episode seed (default 1, or the recorded episode's seed for "
                          "run:RUN_ID)")
    sim.add_argument("--steps", type=positive_int, help="step limit (default: the task's)")
    sim.add_argument("--robots", type=positive_int, help="robots (default: the task's)")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.add_argument("--render", metavar="OUT.png|OUT.gif",
                     help="a picture of the episode: its last step (PNG) or every step (GIF)")
    sim.add_argument("--db", default=default_db, help=f"run database for run:RUN_ID (default "
                                                      f"{default_db})")
    sim.set_defaults(func=cmd_simulate)


def register(subparsers) -> None:
    """``simulate``, ``table``, ``plot`` and ``cost`` under ``evoforage foraging``."""
    from evoforage.store import DEFAULT_DB

    add_simulate(subparsers, DEFAULT_DB)
    add_table(subparsers, DEFAULT_DB)
    add_plot(subparsers, DEFAULT_DB)
    add_cost(subparsers, DEFAULT_DB)
    add_ablation(subparsers, DEFAULT_DB)


def register_top_level(subparsers) -> None:
    """``evoforage simulate``: the default problem's command kept at the top level."""
    from evoforage.store import DEFAULT_DB

    add_simulate(subparsers, DEFAULT_DB)
