"""The beacon world as a plugin: its ``evoforage beacons ...`` commands, its benchmark
(``evoforage bench --problem beacons``) and the evolution of the robots' beacon decisions
(``evoforage evolve --problem beacons``, :mod:`.problem`)."""

from __future__ import annotations

import json

from evoforage.argtypes import bounded_int
from evoforage.problems import ProblemPlugin
from evoforage.problems.beacons.problem import PRESETS, BeaconsExperiment, BeaconsProblem
from evoforage.problems.settings import add_world_arguments
from evoforage.problems.stored import best_recorded


class BeaconsPlugin(ProblemPlugin):
    name = "beacons"
    summary = ("two-pheromone foraging on movable beacons (Hrolenok, Luke, Sullivan & Vo "
               "2010), evolved deploy and maintain decisions")
    experiment_model = BeaconsExperiment
    presets = PRESETS
    default_preset = "quick"

    def add_arguments(self, parser) -> None:
        add_world_arguments(parser, "default, open, small, explore")

    def labels(self, exp: BeaconsExperiment) -> dict[str, str]:
        return {"task": exp.task.name}

    def title(self, exp: BeaconsExperiment) -> str:
        return (f"beacons: evolved deploy and maintain trees for all {exp.task.robots} robots, "
                f"task {exp.task.name}, food delivered in {exp.steps} steps, seed {exp.seed}")

    def make_problem(self, exp: BeaconsExperiment) -> BeaconsProblem:
        return BeaconsProblem(exp)

    def replay(self, store, run_id: int, exp: BeaconsExperiment) -> dict:
        """Re-run the run's best recorded evaluation (its trees, world and seed)."""
        from evoforage.problems.beacons.problem import evaluate_beacons

        best, members = best_recorded(self, store, run_id, exp)
        trees = [str(t) for t in members[0]]
        steps = int(best["metrics"].get("steps", exp.steps))
        result = evaluate_beacons({"trees": trees, "task": exp.task.model_dump(mode="json"),
                                   "steps": steps, "seed": best["seed"]})
        return {"run_id": run_id, "seed": best["seed"], "generation": best["generation"],
                "trees": trees, "steps": steps, "recorded_fitness": best["fitness"],
                "replayed_fitness": float(result["delivered"]), **result}

    def register_commands(self, subparsers) -> None:
        from evoforage.problems.beacons.cli import register

        register(subparsers)

    def add_bench_arguments(self, parser) -> bool:
        parser.add_argument("--steps", type=bounded_int(1, 100_000), default=1000,
                            help="timed steps per size, 1 .. 100000 (default 1000)")
        parser.add_argument("--warm", type=bounded_int(0, 100_000), default=2000,
                            help="untimed steps from reset first, 0 .. 100000 (default 2000)")
        parser.add_argument("--robots", type=bounded_int(1, 100_000), action="append",
                            help="robots per size, 1 .. 100000, repeatable (default 100 and "
                                 "1000)")
        parser.add_argument("--repeats", type=bounded_int(1, 100), default=3,
                            help="repetitions per size, best kept, 1 .. 100 (default 3)")
        parser.add_argument("--json", action="store_true", help="print one JSON object")
        parser.set_defaults(func=cmd_bench)
        return True


def cmd_bench(args) -> int:
    from evoforage.problems.beacons.bench import bench

    out = bench(sizes=tuple(args.robots or (100, 1000)), steps=args.steps, warm=args.warm,
                repeats=args.repeats)
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"evoforage bench --problem beacons: task {out['task']}, {args.warm} warm-up steps, "
          f"best of {args.repeats}")
    for r in out["rows"]:
        cpu = r["cpu_robot_steps_per_s"]
        print(f"  {r['robots']:6d} robots, {r['beacons']:4d} beacons: "
              f"{r['robot_steps_per_s']:12.0f} robot-steps/s wall, "
              f"{cpu:12.0f} CPU ({r['ns_per_robot_step']:.0f} ns/robot-step wall)")
    return 0
