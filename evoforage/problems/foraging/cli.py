"""Foraging's own commands: ``evoforage simulate`` (also ``evoforage foraging simulate``)."""

from __future__ import annotations

import sys
from pathlib import Path

from evoforage.argtypes import positive_int, seed as seed_type
from evoforage.errors import ConfigError, StoreError


def replay_best_team(store, run_id: int, exp):
    """The run's best recorded team (by team fitness), with the episode seed it was evaluated
    under and its recorded team fitness: replaying it gives that episode again."""
    from evoforage.problems.foraging.config import morphology_from_text
    from evoforage.problems.foraging.controllers import TreeTeamController

    from evoforage.problems import get_problem

    best, members = get_problem("foraging").best_recorded(store, run_id, exp, "team_fitness")
    team = [str(trees[0]) for trees in members]
    morph = morphology_from_text(exp.morphology_yaml, exp.morphology_name)
    # a homogeneous team's one genotype, or a heterogeneous team, over every robot
    team = [team[i % len(team)] for i in range(exp.task.robots)]
    controller = TreeTeamController(morph, team, max_depth=exp.gp.max_depth,
                                    pset_options=exp.primitives.model_dump())
    return controller, int(best["seed"]), best["team_fitness"]


def cmd_simulate(args) -> int:
    from evoforage.problems import get_problem
    from evoforage.problems.foraging.config import (
        load_morphology, load_task, morphology_from_text, with_overrides,
    )
    from evoforage.problems.foraging.controllers import make_controller
    from evoforage.problems.foraging.render import run_and_render
    from evoforage.problems.foraging.world import ForagingWorld
    from evoforage.progress import print_json
    from evoforage.store.db import RunStore

    if args.render and Path(args.render).suffix.lower() not in (".png", ".gif"):
        raise ConfigError("--render", None, "", f"{args.render}: give a .png (the last step) "
                          "or a .gif (the episode)")
    if not (args.controller in ("random", "heuristic") or args.controller.startswith("run:")):
        raise ConfigError("--controller", None, "", f"unknown controller {args.controller!r} "
                          "(random, heuristic, run:RUN_ID)")
    seed = args.seed
    recorded = None
    if args.controller.startswith("run:"):
        try:
            run_id = int(args.controller.split(":", 1)[1])
        except ValueError:
            raise ConfigError("--controller", None, "", f"expected run:RUN_ID, got "
                              f"{args.controller!r}") from None
        with RunStore(args.db, read_only=True) as store:
            run = store.run(run_id)
            if run["problem"] != "foraging":
                raise StoreError(f"run {run_id} is a {run['problem']} run, not a foraging run")
            exp = get_problem("foraging").from_stored(run["config"])
            controller, best_seed, recorded = replay_best_team(store, run_id, exp)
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
    seed = 1 if seed is None else seed
    task = with_overrides(task, steps=args.steps, robots=args.robots)
    if args.controller.startswith("run:") and len(controller.tree_strings) != task.robots:
        controller.set_trees([controller.tree_strings[i % len(controller.tree_strings)]
                              for i in range(task.robots)])
    world = ForagingWorld(task, morph)
    result = run_and_render(world, controller, seed, args.render)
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


def add_simulate(sub, default_db: str) -> None:
    sim = sub.add_parser("simulate", help="run one foraging episode with a fixed or replayed "
                                          "controller")
    sim.add_argument("morphology", nargs="?", help="morphology YAML (or a shipped name, e.g. 3U)")
    sim.add_argument("--task", help="small | medium | large | TASK.yaml (default small, or the "
                                     "run's task for run:RUN_ID)")
    sim.add_argument("--controller", default="heuristic",
                     help="random | heuristic | run:RUN_ID (the run's best recorded team) "
                          "(default heuristic)")
    sim.add_argument("--seed", type=seed_type, default=None,
                     help="episode seed (default 1, or the recorded episode's seed for "
                          "run:RUN_ID)")
    sim.add_argument("--steps", type=positive_int, help="step limit (default: the task's)")
    sim.add_argument("--robots", type=positive_int, help="robots (default: the task's)")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.add_argument("--render", metavar="OUT.png|OUT.gif", help="draw the last step (PNG) or "
                                                                 "the episode (GIF)")
    sim.add_argument("--db", default=default_db, help=f"run database for run:RUN_ID (default "
                                                      f"{default_db})")
    sim.set_defaults(func=cmd_simulate)


def register(subparsers) -> None:
    from evoforage.store import DEFAULT_DB

    add_simulate(subparsers, DEFAULT_DB)
