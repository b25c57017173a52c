"""``evoforage beacons ...`` subcommands: ``trail`` (the trail found from nothing, its length
over time against the shortest path, and a picture of the beacon graph at several times),
``adapt`` (the food moves or an obstacle appears), ``failures`` (delivered food against
beacon and robot failure rates), ``policy`` (a robot policy against the hand-written rules)
and ``episode`` (a GIF). The beacon world against the grid ants is ``evoforage compare
beacons-grid`` (:mod:`evoforage.comparisons.cli`).

Each handler is ``(args) -> int``; bad input prints one line on stderr and returns 2. Heavy
imports (numba, matplotlib) happen inside the handlers. Tested in
``tests/beacons/test_beacons_cli.py``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from evoforage.analysis.stats import mean_pm
from evoforage.argtypes import (MAX_SEED, BadInput, add_output_argument, add_world_flags,
                                check_png, int_option, seed_range, world_options)

MAX_SEEDS = 1000
MAX_CHECKPOINTS = 64
MAX_PANELS = 8
MAX_RATES = 32
MAX_FRAMES = 200
DEFAULT_AT = (250, 500, 1000, 2000, 3000, 5000)


def register(sub: Any) -> None:
    """Add ``trail``, ``adapt`` and ``failures`` under ``evoforage beacons``."""
    s = sub.add_parser("trail", help="a trail found from nothing: its length over time "
                                     "against the shortest path",
                       description="Run the beacon world from no beacons for each seed; at "
                                   "each checkpoint the trail a follower would take (nest to "
                                   "food and back), its length against the shortest path "
                                   "round the obstacles, beacons out and food delivered.")
    s.add_argument("task", nargs="?", default=None, metavar="TASK.yaml",
                   help="task file, or a shipped task (default, open, small, explore); "
                        "default: default")
    s.add_argument("--seeds", default=5, help=f"number of seeds, 1 .. {MAX_SEEDS} (default 5)")
    s.add_argument("--seed", default=0, help="first seed, 0 .. 2**63-1 (default 0)")
    s.add_argument("--at", default=None, metavar="STEP,STEP,...",
                   help=f"checkpoints, increasing, at most {MAX_CHECKPOINTS} (default "
                        f"{','.join(map(str, DEFAULT_AT))} up to the task's steps)")
    s.add_argument("--panels", default=None, metavar="STEP,STEP,...",
                   help=f"the steps drawn by -o, at most {MAX_PANELS} (default: four of the "
                        f"checkpoints)")
    s.add_argument("--pheromone", choices=["food", "nest"], default="food",
                   help="the pheromone drawn (default food)")
    add_output_argument(s, metavar="GRAPH.png",
                        help="write the first seed's beacon graph with its gradient at the "
                             "--panels steps")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.set_defaults(func=cmd_trail)


    a = sub.add_parser("adapt", help="the food moves or an obstacle appears: does the trail "
                                     "come back?",
                       description="Run the beacon world; after step --change-at move the "
                                   "food (--food-to) and/or add an obstacle (--obstacle); every "
                                   "--every steps the trail both ways on the changed world, the "
                                   "delivery rate, and when a trail both ways is back.")
    add_world_flags(a, "default, open, small, explore", MAX_SEEDS)
    a.add_argument("--change-at", default=None, help="the change comes after this step "
                                                      "(default: half the steps)")
    a.add_argument("--food-to", default=None, metavar="X,Y", help="where the food goes")
    a.add_argument("--obstacle", default=None, metavar="X0,Y0,X1,Y1",
                   help="the obstacle that appears")
    a.add_argument("--every", default=250, help="checkpoint spacing in steps (default 250)")
    a.add_argument("--window", default=200, help="the delivery rate's window in steps "
                                                  "(default 200)")
    add_output_argument(a, metavar="RATE.png", help="write the delivery rate over time "
                                                    "(mean and ±1 std band over the seeds)")
    a.add_argument("--json", action="store_true", help="print one JSON object")
    a.set_defaults(func=cmd_adapt)

    f = sub.add_parser("failures", help="delivered food against beacon and robot failure "
                                        "rates", description="Run the beacon world under "
                       "each beacon failure rate alone and each robot failure rate alone "
                       "(probabilities a step); food delivered, trails, beacons and robots "
                       "left at the end.")
    add_world_flags(f, "default, open, small, explore", MAX_SEEDS)
    f.add_argument("--beacon-rates", default="0,0.0001,0.0003,0.001,0.003",
                   help="beacon failure rates, comma-separated, each in [0, 1], at most "
                        f"{MAX_RATES} (default 0,0.0001,0.0003,0.001,0.003)")
    f.add_argument("--robot-rates", default="0.0001,0.0003,0.001",
                   help="robot failure rates, likewise (default 0.0001,0.0003,0.001)")
    add_output_argument(f, metavar="FAILURES.png", help="write delivered food against the "
                                                        "failure rate")
    f.add_argument("--json", action="store_true", help="print one JSON object")
    f.set_defaults(func=cmd_failures)

    p = sub.add_parser("policy", help="a robot policy (evolved trees) against the hand-written "
                                      "rules on the same seeds",
                       description="Run the beacon world under the hand-written rules and "
                                   "under --policy on the same seeds (by default seeds the "
                                   "evolution never trains on): food delivered, beacons, "
                                   "moves and removals, trails, and a rank test.")
    p.add_argument("task", nargs="?", default=None, metavar="TASK.yaml",
                   help="task file, or a shipped task (default: the run's task for run:ID, "
                        "else default)")
    p.add_argument("--policy", required=True, metavar="POLICY",
                   help="run:ID[@DB] (an evolution's best individual), 'DEPLOY ; MAINTAIN' "
                        "(two trees of primitives/beacons.py), or rules")
    p.add_argument("--db", default=None, help="run database of run:ID (default "
                                              "runs/evoforage.db)")
    p.add_argument("--seeds", default=10, help=f"number of seeds, 1 .. {MAX_SEEDS} (default "
                                               f"10)")
    p.add_argument("--seed", default=0, help="first seed, 0 .. 2**63-1 (default 0)")
    p.add_argument("--steps", default=None, help="steps per episode (default: the run's "
                                                 "horizon for run:ID, else the task's)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_policy)

    e = sub.add_parser("episode", help="one episode as a GIF: beacons coloured by their "
                                       "pheromone, robots, the trail",
                       description="Run one episode and write it as an animated GIF "
                                   "(--frames evenly spaced steps), or its last step as a PNG.")
    e.add_argument("task", nargs="?", default=None, metavar="TASK.yaml",
                   help="task file, or a shipped task (default, open, small, explore)")
    e.add_argument("--seed", default=0, help="seed, 0 .. 2**63-1 (default 0)")
    e.add_argument("--steps", default=None, help="steps (default: the task's)")
    e.add_argument("--frames", default=40, help=f"frames of the GIF, 1 .. {MAX_FRAMES} "
                                                f"(default 40)")
    e.add_argument("--fps", default=8, help="frames a second, 1 .. 50 (default 8)")
    e.add_argument("--pheromone", choices=["food", "nest"], default="food",
                   help="the pheromone drawn (default food)")
    e.add_argument("--policy", default="rules", metavar="POLICY",
                   help="rules (default), run:ID[@DB] or 'DEPLOY ; MAINTAIN'")
    e.add_argument("--db", default=None, help="run database of run:ID")
    add_output_argument(e, metavar="EPISODE.gif", required=True,
                        help="the GIF (.gif) or the last step's picture (.png)")
    e.set_defaults(func=cmd_episode)


def _numbers(text: str, flag: str, count: int, lo: float, hi: float) -> list[float]:
    try:
        values = [float(v) for v in str(text).split(",") if v.strip()]
    except ValueError:
        raise BadInput(f"{flag} must be numbers separated by commas (got {text!r})") from None
    if count and len(values) != count:
        raise BadInput(f"{flag} takes {count} numbers (got {text!r})")
    if any(not lo <= v <= hi for v in values):
        raise BadInput(f"{flag} values must be between {lo:g} and {hi:g} (got {text!r})")
    return values


def _fmt(mean, std, digits=1) -> str:
    return mean_pm(mean, std, digits, missing="—")


def cmd_adapt(args: argparse.Namespace) -> int:
    """``evoforage beacons adapt``."""
    from evoforage.config import ConfigError

    from .config import MAX_STEPS, load_task
    from .reference import check_obstacle, check_site

    try:
        seeds, task, steps = world_options(args, load_task, MAX_SEEDS, MAX_STEPS, min_steps=2)
        change_at = (steps // 2 if args.change_at is None
                     else int_option(args.change_at, "--change-at", 1, steps - 1))
        every = int_option(args.every, "--every", 1, steps)
        if steps // every > 10_000:
            raise BadInput(f"--every {every} gives over 10000 checkpoints in {steps} steps")
        window = int_option(args.window, "--window", 1, steps)
        if args.food_to is None and args.obstacle is None:
            raise BadInput("say the change: --food-to X,Y and/or --obstacle X0,Y0,X1,Y1")
        obstacle = food_to = None
        if args.obstacle is not None:
            obstacle = check_obstacle(task, (task.nest, task.food),
                                      _numbers(args.obstacle, "--obstacle", 4, -1e9, 1e9))
        if args.food_to is not None:
            where = task.obstacles + ((obstacle,) if obstacle else ())
            food_to = check_site(task, where, "food", _numbers(args.food_to, "--food-to", 2,
                                                               -1e9, 1e9))
            if obstacle is not None:
                check_obstacle(task, (task.nest, food_to), obstacle)
    except ValueError as err:  # BadInput and ConfigError included
        return _fail(str(err))

    from .experiments import change_experiment

    t0 = time.perf_counter()
    out = change_experiment(task, seeds, change_at, steps, food_to=food_to, obstacle=obstacle,
                            every=every, window=window)
    result = {k: v for k, v in out.items() if k != "runs"}
    result["per_seed"] = [{"seed": r["seed"], "regained_at": r["regained_at"]}
                          for r in out["runs"]]
    if args.output is not None:
        from .render import plot_rate
        try:
            plot_rate(result, args.output, inputs=[args.task])
        except ConfigError as err:
            return _fail(str(err))
        result["picture"] = str(args.output)
    result["wall_seconds"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps(result))
        return 0
    n = result["n"]
    change = " and ".join(x for x in (
        f"food to {tuple(food_to)}" if food_to else "",
        f"obstacle {list(obstacle)}" if obstacle else "") if x)
    lines = [f"beacons adapt: task {task.name}, n = {n} seed{'s' if n != 1 else ''}, after "
             f"step {change_at}: {change}; shortest path {result['shortest_before']:.1f} "
             f"before, {result['shortest_after']:.1f} after",
             f"trail both ways back in {result['regained_n']}/{n} seeds, "
             f"{_fmt(result['regained_mean'], result['regained_std'], 0)} steps after the "
             f"change (checkpoints every {every})",
             f"| step | nest → food trail (seeds) | food → nest trail (seeds) | deliveries / "
             f"step (last {window}) |", "|---|---|---|---|"]
    for r in result["table"]:
        lines.append(f"| {r['step']} | {_fmt(r['to_food_mean'], r['to_food_std'])} "
                     f"({r['to_food_n']}/{n}) | {_fmt(r['to_nest_mean'], r['to_nest_std'])} "
                     f"({r['to_nest_n']}/{n}) | {_fmt(r['rate_mean'], r['rate_std'], 3)} |")
    if "picture" in result:
        lines.append(f"picture: {result['picture']}")
    print("\n".join(lines))
    return 0


def cmd_failures(args: argparse.Namespace) -> int:
    """``evoforage beacons failures``."""
    from evoforage.config import ConfigError

    from .config import MAX_STEPS, load_task

    try:
        seeds, task, steps = world_options(args, load_task, MAX_SEEDS, MAX_STEPS)
        beacon_rates = _numbers(args.beacon_rates, "--beacon-rates", 0, 0.0, 1.0)
        robot_rates = _numbers(args.robot_rates, "--robot-rates", 0, 0.0, 1.0)
        if not 1 <= len(beacon_rates) + len(robot_rates) <= MAX_RATES:
            raise BadInput(f"give 1 .. {MAX_RATES} rates in all")
    except ValueError as err:
        return _fail(str(err))

    from .experiments import failure_experiment

    t0 = time.perf_counter()
    result = failure_experiment(task, seeds, beacon_rates, robot_rates, steps)
    if args.output is not None:
        from .render import plot_failures
        try:
            plot_failures(result, args.output, inputs=[args.task])
        except ConfigError as err:
            return _fail(str(err))
        result["picture"] = str(args.output)
    result["wall_seconds"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps(result))
        return 0
    n = len(seeds)
    lines = [f"beacons failures: task {task.name}, {steps} steps, n = {n} seed"
             f"{'s' if n != 1 else ''} per rate",
             "| failing | rate / step | delivered | trail both ways at the end | beacons out "
             "| robots working |", "|---|---|---|---|---|---|"]
    for r in result["rows"]:
        lines.append(f"| {r['failing']}s | {r['rate']:g} | "
                     f"{_fmt(r['delivered_mean'], r['delivered_std'])} | "
                     f"{round(r['trail_share'] * n)}/{n} | {r['beacons_mean']:.1f} | "
                     f"{r['robots_working_mean']:.1f} |")
    if "picture" in result:
        lines.append(f"picture: {result['picture']}")
    print("\n".join(lines))
    return 0


def _fail(msg: str) -> int:
    print(f"evoforage beacons: error: {msg}", file=sys.stderr)
    return 2


def _steps_list(text: str, flag: str, limit: int, most: int) -> list[int]:
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise BadInput(f"{flag} must be whole numbers separated by commas (got {text!r})") \
            from None
    if not values or len(values) > most:
        raise BadInput(f"{flag} takes 1 .. {most} steps (got {len(values)})")
    if any(not 1 <= v <= limit for v in values):
        raise BadInput(f"{flag} steps must be between 1 and {limit} (got {text!r})")
    if values != sorted(set(values)):
        raise BadInput(f"{flag} steps must increase (got {text!r})")
    return values


def cmd_trail(args: argparse.Namespace) -> int:
    """``evoforage beacons trail``."""
    from evoforage.config import ConfigError

    from .config import MAX_STEPS, load_task

    try:
        seeds = seed_range(args.seeds, args.seed, MAX_SEEDS)
        check_png(args.output, [args.task])
        task = load_task(args.task)
        at = (_steps_list(args.at, "--at", MAX_STEPS, MAX_CHECKPOINTS) if args.at
              else [s for s in DEFAULT_AT if s < task.steps] + [task.steps])
        if args.panels:
            panels = _steps_list(args.panels, "--panels", at[-1], MAX_PANELS)
        else:
            pick = sorted({at[round(i * (len(at) - 1) / 3)] for i in range(4)})
            panels = pick
    except ConfigError as err:  # BadInput included
        return _fail(str(err))

    from .experiments import trail_experiment

    t0 = time.perf_counter()
    keep = panels if args.output is not None else ()
    out = trail_experiment(task, list(seeds), at, keep=keep)
    kept = out["runs"][0]["kept"]
    result = {k: v for k, v in out.items() if k != "runs"}
    result["per_seed"] = [{"seed": r["seed"], "rows": r["rows"]} for r in out["runs"]]
    if args.output is not None:
        from .render import draw_graphs
        try:
            draw_graphs(task, kept, args.output, args.pheromone, inputs=[args.task])
        except ConfigError as err:  # outputs.OutputError
            return _fail(str(err))
        result["picture"] = str(args.output)
    result["wall_seconds"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps(result))
        return 0
    print("\n".join(table_lines(result)))
    return 0


def _cell(mean, std, n, total) -> str:
    if mean is None:
        return f"no trail (0/{total})"
    spread = f" ± {std:.1f}" if std is not None else ""
    return f"{mean:.1f}{spread} ({n}/{total})"


def table_lines(result: dict) -> list[str]:
    n = result["n"]
    lines = [f"beacons trail: task {result['task']}, n = {n} seed{'s' if n != 1 else ''} "
             f"({result['seeds'][0]}..{result['seeds'][-1]}), shortest path "
             f"{result['shortest']:.1f}",
             "| step | nest → food trail (seeds with one) | ratio | food → nest trail | ratio "
             "| beacons | delivered |",
             "|---|---|---|---|---|---|---|"]
    for r in result["table"]:
        ratio_f = "—" if r["to_food_ratio"] is None else f"{r['to_food_ratio']:.3f}"
        ratio_n = "—" if r["to_nest_ratio"] is None else f"{r['to_nest_ratio']:.3f}"
        spread_b = f" ± {r['beacons_std']:.1f}" if r["beacons_std"] is not None else ""
        spread_d = f" ± {r['delivered_std']:.1f}" if r["delivered_std"] is not None else ""
        lines.append(f"| {r['step']} | {_cell(r['to_food_mean'], r['to_food_std'], r['to_food_n'], n)} "
                     f"| {ratio_f} | {_cell(r['to_nest_mean'], r['to_nest_std'], r['to_nest_n'], n)} "
                     f"| {ratio_n} | {r['beacons_mean']:.1f}{spread_b} "
                     f"| {r['delivered_mean']:.1f}{spread_d} |")
    lines.append("mean ± sample std over the seeds with a trail; ratio: mean trail / shortest")
    if "picture" in result:
        lines.append(f"picture: {result['picture']}")
    return lines


def cmd_policy(args: argparse.Namespace) -> int:
    """``evoforage beacons policy``."""
    from .config import MAX_STEPS, load_task
    from .policy import policy_from_spec

    try:
        seeds = list(seed_range(args.seeds, args.seed, MAX_SEEDS))
        policy = policy_from_spec(args.policy, args.db)
        run_task = run_steps = None
        if str(args.policy).strip().lower().startswith("run:"):
            from evoforage.problems import runref
            best = runref.best_of_run(args.policy, "beacons", flag="--policy", db=args.db)
            run_task = best.experiment.task
            run_steps = best.experiment.steps
        task = load_task(args.task) if args.task is not None or run_task is None else run_task
        steps = (int_option(args.steps, "--steps", 1, MAX_STEPS) if args.steps is not None
                 else run_steps if run_steps is not None and args.task is None else task.steps)
    except ValueError as err:
        return _fail(str(err).splitlines()[0])

    from .experiments import policy_experiment

    t0 = time.perf_counter()
    result = policy_experiment(task, policy, seeds, steps)
    result["wall_seconds"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps(result))
        return 0
    print("\n".join(policy_lines(result)))
    return 0


def policy_lines(result: dict) -> list[str]:
    n = result["n"]
    lines = [f"beacons policy: task {result['task']}, {result['steps']} steps, n = {n} seed"
             f"{'s' if n != 1 else ''} ({result['seeds'][0]}..{result['seeds'][-1]}), the "
             f"same for both"]
    if result["trees"]:
        lines += [f"  deploy:   {result['trees'][0]}", f"  maintain: {result['trees'][1]}"]
    lines += ["| robots run by | delivered | trail both ways at the end | beacons out | "
              "deployed | moved | removed |", "|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        lines.append(f"| {r['policy']} | {_fmt(r['delivered_mean'], r['delivered_std'])} | "
                     f"{r['trails']}/{n} | {_fmt(r['beacons_mean'], r['beacons_std'])} | "
                     f"{r['deployed_mean']:.1f} | {r['moved_mean']:.1f} | "
                     f"{r['removed_mean']:.1f} |")
    lines.append(f"mean ± sample std over the seeds; delivered, two-sided Mann-Whitney: "
                 f"p = {result['p']:.3g}")
    return lines


def cmd_episode(args: argparse.Namespace) -> int:
    """``evoforage beacons episode``."""
    from evoforage.config import ConfigError
    from evoforage.outputs import check_writable

    from .config import MAX_STEPS, load_task
    from .policy import policy_from_spec

    try:
        seed = int_option(args.seed, "--seed", 0, MAX_SEED)
        suffix = str(args.output).lower().rsplit(".", 1)[-1]
        if suffix not in ("gif", "png"):
            raise BadInput(f"-o must end in .gif or .png (got {args.output!r})")
        check_writable(args.output, [args.task], "-o")
        task = load_task(args.task)
        steps = task.steps if args.steps is None else int_option(args.steps, "--steps", 1,
                                                                 MAX_STEPS)
        frames = int_option(args.frames, "--frames", 1, MAX_FRAMES)
        fps = int_option(args.fps, "--fps", 1, 50)
        policy = policy_from_spec(args.policy, args.db)
    except ValueError as err:
        return _fail(str(err).splitlines()[0])

    from .render import episode_picture

    try:
        out = episode_picture(task, seed, steps, args.output, frames=frames if suffix == "gif"
                              else 1, fps=fps, pheromone=args.pheromone, policy=policy,
                              inputs=[args.task])
    except ConfigError as err:
        return _fail(str(err))
    print(f"beacons episode: task {task.name}, seed {seed}, {steps} steps, policy "
          f"{policy.name}: {out['delivered']} delivered, {out['beacons']} beacons out; "
          f"{out['frames']} frame{'s' if out['frames'] != 1 else ''} written to {args.output}")
    return 0


__all__ = ["cmd_episode", "cmd_policy", "cmd_trail", "policy_lines", "register", "table_lines"]
