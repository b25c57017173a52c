"""The ``evoforage`` command line: parse, load configuration, call a problem, print.

Exit codes: 0 success, 1 an unexpected error, 2 bad input (a configuration error names the
file, line and field).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from evoforage.errors import ConfigError, StoreError

DEFAULT_DB = "runs/evoforage.db"


from evoforage.progress import fmt as _fmt, print_json as _print_json  # noqa: E402


# ---------------------------------------------------------------------------- simulate
def _replay_controller(spec: str, db: str):
    """``run:ID``: the best team the run evaluated (or its best individual, cloned)."""
    from evoforage.problems.foraging.controllers import TreeTeamController
    from evoforage.problems.foraging.problem import ForagingExperiment
    from evoforage.problems.foraging.config import morphology_from_text
    from evoforage.store.db import RunStore

    try:
        run_id = int(spec.split(":", 1)[1])
    except ValueError:
        raise ConfigError("--controller", None, "", f"expected run:RUN_ID, got {spec!r}") from None
    with RunStore(db, read_only=True) as store:
        run = store.run(run_id)
        exp = ForagingExperiment.from_stored(run["config"])
        row = store.conn.execute(
            "SELECT generation, members FROM evaluations WHERE run_id = ? AND failed = 0"
            " ORDER BY team_fitness DESC, generation DESC LIMIT 1", (run_id,)).fetchone()
        if row is None:
            raise StoreError(f"run {run_id} has no successful evaluation to replay")
        members = json.loads(row["members"])
        trees = {r["idx"]: r["tree"] for r in store.conn.execute(
            "SELECT idx, tree FROM individuals WHERE run_id = ? AND generation = ?",
            (run_id, row["generation"]))}
    team = [trees[m] for m in members]
    morph = morphology_from_text(exp.morphology_yaml, exp.morphology_name)
    return TreeTeamController(morph, team, max_depth=exp.gp.max_depth,
                              pset_options=exp.primitives.model_dump()), exp, morph


def cmd_simulate(args) -> int:
    from evoforage.problems.foraging.config import load_morphology, load_task, with_overrides
    from evoforage.problems.foraging.controllers import make_controller
    from evoforage.problems.foraging.render import GifRecorder, render_png
    from evoforage.problems.foraging.world import ForagingWorld

    if args.controller.startswith("run:"):
        controller, exp, morph = _replay_controller(args.controller, args.db)
        task = load_task(args.task) if args.task else exp.task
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
    task = with_overrides(task, steps=args.steps, robots=args.robots)
    if args.controller.startswith("run:") and len(controller.tree_strings) > 1:
        controller.set_trees([controller.tree_strings[i % len(controller.tree_strings)]
                              for i in range(task.robots)])
    world = ForagingWorld(task, morph)
    recorder = None
    if args.render and args.render.lower().endswith(".gif"):
        recorder = GifRecorder(every=max(1, task.steps // 150))
    result = world.run_episode(controller, seed=args.seed, on_step=recorder)
    if args.render:
        Path(args.render).parent.mkdir(parents=True, exist_ok=True)
        if recorder is not None:
            recorder.save(args.render)
        else:
            render_png(world, args.render)
    out = result.to_dict()
    if args.json:
        out.pop("events")
        out.update({"morphology": morph.name, "task": task.name, "controller": args.controller,
                    "events": len(result.events)})
        _print_json(out)
    else:
        total = sum(task.resources.values())
        got = sum(result.collected.values())
        print(f"{morph.name} on {task.name}, controller {args.controller}, seed {args.seed}")
        print(f"  steps {result.steps}{' (all collected)' if result.finished else ''}")
        print(f"  collected {got}/{total}  {result.collected}   knocked out {result.knocked_out}")
        print(f"  team fitness {result.team_fitness:.2f}   "
              f"individual fitness max {max(result.individual_fitness):.2f} "
              f"sum {sum(result.individual_fitness):.2f}")
        if args.render:
            print(f"  rendered to {args.render}")
    return 0


# ---------------------------------------------------------------------------- evolve
def cmd_evolve(args) -> int:
    from evoforage.driver import check_resumable
    from evoforage.progress import evolve_with_progress, print_run_summary
    from evoforage.problems.foraging.problem import (ForagingExperiment, ForagingProblem,
                                                     resolve_experiment)
    from evoforage.store.db import RunStore

    if args.resume is not None:
        store = RunStore(args.db)
        run = check_resumable(store, args.resume)
        exp = ForagingExperiment.from_stored(run["config"])
        run_id = args.resume
        if args.workers or args.executor:
            exp = exp.model_copy(update={"executor": exp.executor.model_copy(update={
                k: v for k, v in (("kind", args.executor), ("workers", args.workers)) if v})})
    else:
        exp = resolve_experiment(args.config, morphology=args.morphology, task=args.task,
                                 preset=args.preset, seed=args.seed, population=args.pop,
                                 generations=args.gens, steps=args.steps, robots=args.robots,
                                 executor=args.executor, workers=args.workers,
                                 scheduler=args.scheduler, composition=args.teams,
                                 selection=args.selection)
        run_id = None
        store = RunStore(args.db)  # opened only once the configuration is known to be good
    problem = ForagingProblem(exp)
    if run_id is None:
        run_id = create_foraging_run(store, exp)
    executor = (exp.executor.kind, exp.executor.workers, exp.executor.scheduler)
    summary = evolve_with_progress(problem, exp.gp, store, run_id, executor, seed=exp.seed,
                                   resume=args.resume is not None, quiet=args.quiet)
    store.close()
    title = (f"{exp.morphology_name} on {exp.task.name}, {exp.teams.composition} teams, "
             f"{exp.teams.selection} selection, seed {exp.seed}")
    print_run_summary(summary, title, exp.gp.generations, args.json)
    return 0


def create_foraging_run(store, exp) -> int:
    from evoforage.driver import package_versions

    return store.create_run(
        problem="foraging", config=exp.stored_config(), seed=exp.seed,
        generations=exp.gp.generations, versions=package_versions(),
        morphology=exp.morphology_name, task=exp.task.name,
        team_composition=exp.teams.composition, selection_level=exp.teams.selection,
        preset=exp.preset, morphology_yaml=exp.morphology_yaml)


def cmd_sweep(args) -> int:
    from evoforage.analysis.data import open_db, study_table
    from evoforage.driver import summarise_run
    from evoforage.problems.foraging.problem import ForagingProblem
    from evoforage.problems.foraging.study import load_study, run_key
    from evoforage.progress import evolve_with_progress
    from evoforage.store.db import RunStore

    study, experiments = load_study(args.study)  # the whole grid is validated first
    store = RunStore(args.db)
    existing = {}  # per configuration: a finished run if there is one, else the latest
    for run in store.runs():
        if run["problem"] == "foraging":
            key = run_key(run["config"])
            if existing.get(key, {}).get("status") != "finished":
                existing[key] = run
    summaries = []
    for k, exp in enumerate(experiments, 1):
        if args.workers:
            exp = exp.model_copy(update={"executor": exp.executor.model_copy(
                update={"workers": args.workers})})
        run = existing.get(run_key(exp.stored_config()))
        label = (f"[{k}/{len(experiments)}] {exp.morphology_name} {exp.task.name} "
                 f"{exp.teams.composition}/{exp.teams.selection} seed {exp.seed}")
        if run is not None and run["status"] == "finished":
            print(f"{label}: finished before (run {run['run_id']}), skipped", file=sys.stderr)
            summaries.append(summarise_run(store, run["run_id"]).to_dict())
            continue
        resume = run is not None
        run_id = run["run_id"] if resume else create_foraging_run(store, exp)
        print(f"{label}: {'resuming' if resume else 'starting'} run {run_id}", file=sys.stderr)
        summary = evolve_with_progress(ForagingProblem(exp), exp.gp, store, run_id,
                                       (exp.executor.kind, exp.executor.workers,
                                        exp.executor.scheduler),
                                       seed=exp.seed, resume=resume, quiet=args.quiet,
                                       study=(k - 1, len(experiments), label))
        summaries.append(summary.to_dict())
    store.close()
    ids = [s["run_id"] for s in summaries]
    table = study_table(open_db(args.db), ids)
    if args.json:
        _print_json({"study": study.name, "runs": summaries,
                     "table": table.to_dict(orient="records")})
    else:
        print(f"study {study.name}: {len(summaries)} runs in {args.db}")
        print(table.to_string(index=False, float_format=lambda x: f"{x:.2f}"))
    return 0


# ---------------------------------------------------------------------------- report / show
def cmd_report(args) -> int:
    from evoforage.analysis.report import report_rows, group_rows
    from evoforage.store.db import RunStore

    if args.study:
        from evoforage.analysis.data import open_db, study_table

        table = study_table(open_db(args.db))
        if not table.empty:
            order = table[table.task == "large"].sort_values("team_mean", ascending=False)
            rank = {m: i for i, m in enumerate(order.morphology)}
            table = table.sort_values(["morphology", "task"], key=lambda col: col.map(
                rank).fillna(len(rank)) if col.name == "morphology" else col.map(
                {"small": 0, "medium": 1, "large": 2}).fillna(3))
        if args.json:
            _print_json(table.to_dict(orient="records"))
        else:
            print("max fitness at the last generation, mean ± std over seeds "
                  "(morphologies sorted by the large task's team fitness)")
            print(table.to_string(index=False, float_format=lambda x: f"{x:.2f}"))
        return 0
    with RunStore(args.db, read_only=True) as store:
        rows = report_rows(store)
    if args.json:
        _print_json(rows)
        return 0
    if not rows:
        print(f"no runs in {args.db}")
        return 0
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"runs in {args.db}")
    for col in ("run", "problem", "morphology", "task", "teams", "gens", "status", "best team",
                "final team", "best indiv", "final indiv"):
        table.add_column(col, justify="right" if col not in ("problem", "morphology", "task",
                                                               "teams", "status") else "left")
    for r in rows:
        table.add_row(str(r["run_id"]), r["problem"], r["morphology"] or "-", r["task"] or "-",
                      r["team_mode"] or "-", str(r["generations_done"]), r["status"],
                      _fmt(r["best_team_fitness"]), _fmt(r["final_team_fitness"]),
                      _fmt(r["best_individual_fitness"]), _fmt(r["final_individual_fitness"]))
    console = Console()
    console.print(table)
    groups = group_rows(rows)
    if groups:
        gt = Table(title="across runs of the same morphology and task (best fitness)")
        for col in ("problem", "morphology", "task", "teams", "runs", "team mean ± std",
                    "individual mean ± std"):
            gt.add_column(col)
        for g in groups:
            gt.add_row(g["problem"], g["morphology"] or "-", g["task"] or "-", g["team_mode"] or "-",
                       str(g["runs"]), f"{_fmt(g['team_mean'])} ± {_fmt(g['team_std'])}",
                       f"{_fmt(g['individual_mean'])} ± {_fmt(g['individual_std'])}")
        console.print(gt)
    return 0


def cmd_show(args) -> int:
    from evoforage.analysis.report import pretty_tree
    from evoforage.store.db import RunStore

    with RunStore(args.db, read_only=True) as store:
        run = store.run(args.run_id)
        best = store.best_individual(args.run_id)
    if best is None:
        print(f"run {args.run_id} has no evaluated individual", file=sys.stderr)
        return 2
    if args.json:
        _print_json({"run_id": args.run_id, "generation": best["generation"], "index": best["idx"],
                     "fitness": best["fitness"], "tree": best["tree"]})
        return 0
    print(f"run {args.run_id} ({run['problem']}, {run['morphology'] or ''} {run['task'] or ''}): "
          f"best individual, generation {best['generation']} #{best['idx']}, "
          f"fitness {_fmt(best['fitness'])}, {best['size']} nodes, height {best['height']}")
    print(pretty_tree(best["tree"]))
    return 0


def cmd_plot(args) -> int:
    from evoforage.analysis import plots
    from evoforage.analysis.data import open_db

    try:
        conn = open_db(args.db)
    except FileNotFoundError as err:
        raise StoreError(str(err)) from None
    if args.kind == "tree":
        if not args.run or len(args.run) != 1:
            raise ConfigError("<command line>", None, "--run", "plot tree needs exactly one --run RUN_ID")
        fig = plots.best_tree(conn, args.run[0])
    else:
        fig = plots.KINDS[args.kind](conn, args.run)
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.output, dpi=110)
    print(f"wrote {args.output}")
    return 0


# ---------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="evoforage", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    sim = sub.add_parser("simulate", help="run one episode with a fixed or replayed controller")
    sim.add_argument("morphology", nargs="?", help="morphology YAML (or a shipped name, e.g. 3U)")
    sim.add_argument("--task", help="small | medium | large | TASK.yaml (default small)")
    sim.add_argument("--controller", default="heuristic", help="random | heuristic | run:RUN_ID")
    sim.add_argument("--seed", type=int, default=1)
    sim.add_argument("--steps", type=_positive)
    sim.add_argument("--robots", type=_positive)
    sim.add_argument("--json", action="store_true")
    sim.add_argument("--render", metavar="OUT.png|OUT.gif")
    sim.add_argument("--db", default=DEFAULT_DB, help="run database for run:RUN_ID")
    sim.set_defaults(func=cmd_simulate)

    evo = sub.add_parser("evolve", help="evolve foraging controllers into the run database")
    evo.add_argument("morphology", nargs="?", help="morphology YAML (or a shipped name)")
    evo.add_argument("--config", metavar="EXPERIMENT.yaml", help="experiment file; flags override it")
    evo.add_argument("--task", help="small | medium | large | TASK.yaml")
    evo.add_argument("--preset", choices=["smoke", "quick", "paper"])
    evo.add_argument("--pop", type=_positive)
    evo.add_argument("--gens", type=_positive)
    evo.add_argument("--steps", type=_positive)
    evo.add_argument("--robots", type=_positive)
    evo.add_argument("--seed", type=int)
    evo.add_argument("--teams", choices=["heterogeneous", "homogeneous"])
    evo.add_argument("--selection", choices=["individual", "team"])
    evo.add_argument("--workers", type=_positive)
    evo.add_argument("--executor", choices=["serial", "process", "dask"])
    evo.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="dask scheduler address")
    evo.add_argument("--db", default=DEFAULT_DB)
    evo.add_argument("--resume", type=int, metavar="RUN_ID")
    evo.add_argument("--json", action="store_true")
    evo.add_argument("--quiet", action="store_true", help="no progress bar")
    evo.set_defaults(func=cmd_evolve)

    rep = sub.add_parser("report", help="one row per run, and means across runs")
    rep.add_argument("--db", default=DEFAULT_DB)
    rep.add_argument("--json", action="store_true")
    rep.add_argument("--study", action="store_true",
                     help="the document's Figure 11/12 as a table: morphology x task")
    rep.set_defaults(func=cmd_report)

    show = sub.add_parser("show", help="the best tree of a run")
    show.add_argument("run_id", type=int)
    show.add_argument("--db", default=DEFAULT_DB)
    show.add_argument("--json", action="store_true")
    show.set_defaults(func=cmd_show)

    sweep = sub.add_parser("sweep", help="a study: a grid of runs into one database (resumable)")
    sweep.add_argument("study", help="STUDY.yaml")
    sweep.add_argument("--db", default=DEFAULT_DB)
    sweep.add_argument("--workers", type=_positive)
    sweep.add_argument("--json", action="store_true")
    sweep.add_argument("--quiet", action="store_true")
    sweep.set_defaults(func=cmd_sweep)

    plot = sub.add_parser("plot", help="plots over a run database")
    plot.add_argument("kind", choices=["fitness", "cooperation", "study", "size", "tree"])
    plot.add_argument("--db", default=DEFAULT_DB)
    plot.add_argument("--run", type=int, action="append", metavar="RUN_ID",
                      help="limit to these runs (repeatable); `tree` takes one")
    plot.add_argument("-o", "--output", required=True, metavar="OUT.png")
    plot.set_defaults(func=cmd_plot)

    try:
        from evoforage.problems.bounty.cli import register as register_bounty
    except ImportError:  # pragma: no cover - the bounty problem is optional at import time
        register_bounty = None
    if register_bounty is not None:
        register_bounty(sub)
    from evoforage.bench import register as register_bench
    register_bench(sub)
    return parser


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {value}")
    return value


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except StoreError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: resume with `evoforage evolve --resume RUN_ID`", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
