"""``evoforage sharing ...``: the DQN agents' study (``study``), its table (``table``) and its
figures (``plot``). Bad input is one line and exit 2 (``ConfigError``/``StoreError`` reach the
main entry); heavy imports happen inside the handlers."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from evoforage.argtypes import (
    SEED_DEFAULT, add_executor_arguments, add_output_argument, executor_of, positive_int, seed,
    workers, workers_help,
)
from evoforage.errors import ConfigError
from evoforage.outputs import check_writable, save_figure

DEFAULT_DB = "runs/sharing.db"


def _csv(kind):
    def parse(text: str):
        return tuple(kind(x.strip()) for x in text.split(",") if x.strip())
    return parse


def register(sub) -> None:
    from .study import INSERT_PRIORITIES, RESET_RULES, TD_TARGETS  # JAX-free

    s = sub.add_parser(
        "study", help="the thesis's study of the DQN agents into a run database",
        description="Every agent type x vision x task, RUNS runs of STEPS steps, into the run "
                    "database; run it again to resume a killed study at its last chunk.")
    s.add_argument("--types", default=None, metavar="T,T",
                   help="agent types (default all five: PS-None,PS-US,PS-PS,PS-PUS,PUS-PS)")
    s.add_argument("--vision", default=None, metavar="NxH,NxH",
                   help="vision settings (default all four: 3x1,3x5,9x1,9x5)")
    s.add_argument("--tasks", default=None, metavar="K,K", help="tasks (default 1,2,3)")
    s.add_argument("--runs", type=positive_int, default=50, help="runs of each configuration (default 50)")
    s.add_argument("--steps", type=positive_int, default=50_000,
                   help="steps of each run, a multiple of 100 (default 50000)")
    s.add_argument("--seed", type=seed, default=SEED_DEFAULT,
                   help=f"run i of every configuration has seed SEED + i, at most 2**32 - 1 "
                        f"(default {SEED_DEFAULT})")
    s.add_argument("--batch-size", type=positive_int, default=8, dest="batch_size",
                   help="DQN mini-batch B; the thesis gives none (default 8)")
    s.add_argument("--target-period", type=positive_int, default=100, dest="target_period",
                   help="steps between target-network copies; the thesis gives none (default 100)")
    s.add_argument("--td-target", choices=TD_TARGETS, default="double", dest="td_target",
                   help="what the DQN learns on: double, the double-DQN TD error its priorities "
                        "use (Schaul et al.); max, r + gamma max Q-target(s'), the thesis's "
                        "Eq. 2.11 (default double)")
    s.add_argument("--resets", choices=RESET_RULES, default="terminal",
                   help="the target at a step that reset the agent (a collision or the goal): "
                        "terminal, y = r, as the thesis's DQN algorithm; bootstrap, "
                        "y = r + gamma V(s') through the respawn (default terminal)")
    s.add_argument("--insert-priority", choices=INSERT_PRIORITIES, default="max",
                   dest="insert_priority",
                   help="the priority a new entry (own or received) enters the replay memory "
                        "with: max, the memory's largest (Schaul et al.); td, its |TD error| + "
                        "0.1 under the current networks (default max)")
    s.add_argument("--heatmap-steps", type=int, default=5000, dest="heatmap_steps",
                   help="greedy steps of the trained agents for the heatmaps, 0 for none (default 5000)")
    s.add_argument("--chunk", type=positive_int, default=5000,
                   help="steps between checkpoints, a multiple of 100 (default 5000)")
    s.add_argument("--workers", type=workers, default=None,
                   help=workers_help("local worker processes, each pinned to one core "
                                     "(with --executor dask: the local cluster's)"))
    # on dask, every worker must see the database's .states directory at the same path
    add_executor_arguments(s, kinds=("process", "dask"))
    s.add_argument("--group", type=positive_int, default=None,
                   help="runs vmapped together in a worker (default: 50 at input size <= 135, else 5)")
    s.add_argument("--db", default=DEFAULT_DB, help=f"run database (default {DEFAULT_DB})")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_study)

    t = sub.add_parser("table", help="the study's last-200-step rewards, tests against PS-None, "
                                     "and the thesis's findings checked",
                       description="Mean +- std over runs of every agent's mean reward over the "
                                   "last 200 steps, Mann-Whitney against PS-None of the same "
                                   "task and vision (Holm over the four), and the thesis's "
                                   "five findings, block by block.")
    t.add_argument("--db", default=DEFAULT_DB, help=f"run database (default {DEFAULT_DB})")
    form = t.add_mutually_exclusive_group()
    form.add_argument("--json", action="store_true", help="print one JSON object")
    form.add_argument("--markdown", action="store_true",
                      help="print the rewards as a Markdown table (task x vision by type)")
    t.set_defaults(func=cmd_table)

    p = sub.add_parser("plot", help="the study's figures: curves, threshold, heatmaps, "
                                    "settings",
                       description="curves: learning curves (the thesis's Figures 5.1/5.4/5.7); "
                                   "threshold: best and worst agent of each run (Figure 5.2); "
                                   "heatmaps: where trained agents go (Figure 5.3); settings: "
                                   "PS-None, PS-US and PS-PS of --db (solid) against a study "
                                   "under another setting, --against (dashed).")
    p.add_argument("kind", choices=["curves", "threshold", "heatmaps", "settings"])
    p.add_argument("--db", default=DEFAULT_DB, help=f"run database (default {DEFAULT_DB})")
    p.add_argument("--against", default=None, metavar="DB",
                   help="settings: the other study's run database")
    add_output_argument(p, required=True, aliases=("--out",), metavar="FIGURE.png",
                        help="the picture to write (.png, .pdf or .svg)")
    p.add_argument("--task", type=int, choices=[1, 2, 3], default=None,
                   help="threshold: the task (default: the first the database holds, 1 in a "
                        "whole study); settings: the task (default 1)")
    p.add_argument("--vision", default=None,
                   help="threshold: the vision NxH (default: the first the database holds, "
                        "3x1 in a whole study)")
    p.add_argument("--type", default=None, dest="agent_type",
                   help="heatmaps: the agent type (default PS-None, as the thesis, if the "
                        "database holds its heatmaps, else the first type that has them)")
    p.set_defaults(func=cmd_plot)

    from .gpcompare import cmd_gp_compare

    g = sub.add_parser("gp-compare", help="GP against the DQN agents of a study on one task and "
                                          "vision, at equal environment steps and equal wall time",
                       description="Reads the DQN runs of TASK x VISION from --db, evolves GP for "
                                   "SEEDS seeds at each budget into --gp-db (reused and resumed "
                                   "there), scores each run's last best on held-out episodes "
                                   "(last 200 of 1 000 steps) and tests every row against "
                                   "PS-None (Mann-Whitney, Holm).")
    g.add_argument("--db", required=True, metavar="DQN.db", help="the DQN study's run database")
    g.add_argument("--task", type=int, choices=[1, 2, 3], required=True, help="the task")
    g.add_argument("--vision", required=True, metavar="NxH", help="3x1, 3x5, 9x1 or 9x5")
    g.add_argument("--seeds", type=positive_int, default=10,
                   help="GP runs of each budget, seeds 1..SEEDS (default 10)")
    g.add_argument("--gp-db", default="runs/sharing-gp.db", dest="gp_db",
                   help="the GP runs' database (default runs/sharing-gp.db)")
    add_executor_arguments(g, default="serial")
    g.add_argument("--json", action="store_true", help="print one JSON object")
    g.add_argument("--quiet", action="store_true", help="no progress bars")
    g.set_defaults(func=cmd_gp_compare)


def plan_from_args(args):
    from .study import StudyPlan, parse_vision

    kwargs = {k: getattr(args, k) for k in ("runs", "steps", "seed", "batch_size",
                                            "target_period", "td_target", "resets", "insert_priority",
                                            "heatmap_steps", "chunk")}
    # an empty list is given, not absent: StudyPlan refuses it rather than run the whole grid
    if args.types is not None:
        kwargs["types"] = _csv(str)(args.types)
    if args.vision is not None:
        kwargs["visions"] = tuple(parse_vision(v) for v in _csv(str)(args.vision))
    if args.tasks is not None:
        try:
            kwargs["tasks"] = _csv(int)(args.tasks)
        except ValueError:
            raise ConfigError("--tasks", None, "", f"must be task numbers like 1,2,3, not {args.tasks!r}") from None
    if args.workers is not None:
        kwargs["workers"] = args.workers
    if args.group is not None:
        kwargs["group"] = args.group
    return StudyPlan(**kwargs)


def cmd_study(args: argparse.Namespace) -> int:
    from evoforage.problems.sharing.problem import require_jax
    from evoforage.store.db import RunStore

    from .study import run_study

    plan = plan_from_args(args)  # every flag checked before anything is written
    where = executor_of(args)  # the study's workers are --workers of the plan
    require_jax()
    store = RunStore(args.db)
    try:
        summary = run_study(store, plan, quiet=args.quiet, executor=where.kind,
                            scheduler=where.scheduler)
    except KeyboardInterrupt:
        print(f"interrupted: run the same command again to resume from the last chunk "
              f"recorded in {args.db}", file=sys.stderr)
        return 130
    finally:
        store.close()
    minutes = summary["seconds"] / 60
    print(f"sharing study: {summary['runs']} runs in {args.db} ({summary['runs_before']} "
          f"already done), {minutes:.1f} min on " + (
              f"{summary['workers']} worker{'s' if summary['workers'] != 1 else ''}"
              if args.scheduler is None else f"the dask scheduler at {args.scheduler}")
          + ", of which the "
          f"workers spent {summary['compile_seconds']:.1f} s compiling (XLA; summed over the "
          f"workers)")
    for line in summary["failed"]:
        print(f"  failed: {line}")
    if summary["failed"]:
        print("  run the same command again to retry the failed runs from their last chunk")
        return 1
    print(f"  table: evoforage sharing table --db {args.db}")
    return 0


def db_path(text: str) -> Path:
    path = Path(text)
    if not path.is_file():
        raise ConfigError("--db", None, "", f"no run database at {text}")
    return path


def cmd_table(args: argparse.Namespace) -> int:
    from evoforage.progress import print_json

    from .results import findings, load_runs, markdown_table, table

    runs = load_runs(db_path(args.db))
    out = table(runs)
    if args.markdown:
        print(markdown_table(out))
        return 0
    out["findings"] = findings(runs)
    if args.json:
        print_json(out)
        return 0
    print(f"sharing table: {args.db}, {len(runs)} finished runs; {out['setting']}")
    print("mean reward a step over the last 200 steps (mean over the 4 agents; mean +- std "
          "over runs); p: Mann-Whitney against PS-None, * significant after Holm over the "
          f"block's four comparisons at {out['alpha']}")
    block = None
    for row in out["rows"]:
        if (row["task"], row["vision"]) != block:
            block = (row["task"], row["vision"])
            print(f"  task {row['task']}, vision {row['vision']}")
        p = "" if row["p"] is None else f"p = {row['p']:.3g}{' *' if row['significant'] else ''}"
        std = "" if row["std"] != row["std"] else f" +- {row['std']:.3f}"
        print(f"    {row['type']:8s} {row['runs']:4d} runs  {row['mean']:7.3f}{std:10s}  {p}")
    print("the thesis's findings:")
    for f in out["findings"]:
        print(f"  {f['finding']}. {f['text']}")
        if not f["blocks"]:
            print("     not checked: the database lacks the configurations it needs")
        for b in f["blocks"]:
            note = f" ({b['note']})" if b.get("note") else ""
            print(f"     task {b['task']}, vision {b['vision']}: {b['verdict']}{note}")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")  # a file is written: no display needed
    from .results import load_runs, plot_curves, plot_heatmaps, plot_settings, plot_threshold
    from .study import AGENT_TYPE_NAMES, parse_vision

    out = Path(args.output)
    if out.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise ConfigError("--output", None, "", f"must end in .png, .pdf or .svg, not "
                          f"{args.output!r}")
    if not out.parent.is_dir():
        raise ConfigError("--output", None, "", f"directory {str(out.parent)!r} does not exist")
    inputs = [db_path(args.db)] + ([db_path(args.against)] if args.against else [])
    check_writable(out, inputs, "--output")
    if (args.kind == "settings") != (args.against is not None):
        raise ConfigError("--against", None, "", "is given with `sharing plot settings`, and "
                          "only there")
    vision = None
    if args.vision is not None:
        n, h = parse_vision(args.vision)
        vision = f"{n}x{h}"
    if args.agent_type is not None and args.agent_type not in AGENT_TYPE_NAMES:
        raise ConfigError("--type", None, "", f"{args.agent_type!r} is not one of {', '.join(AGENT_TYPE_NAMES)}")
    runs = load_runs(db_path(args.db))
    if not runs:
        raise ConfigError("--db", None, "", f"{args.db} holds no finished DQN study run")
    if args.kind == "settings":
        other = load_runs(db_path(args.against))
        if not other:
            raise ConfigError("--against", None, "", f"{args.against} holds no finished DQN "
                              f"study run")
        fig = plot_settings(runs, other, task=args.task or 1)
    elif args.kind == "curves":
        fig = plot_curves(runs)
    elif args.kind == "threshold":
        fig = plot_threshold(runs, task=args.task, vision=vision)
    else:
        fig = plot_heatmaps(runs, args.agent_type)
    save_figure(fig, out, inputs, "--output", dpi=110)
    print(f"wrote {out}")
    return 0
