"""Pheromone foraging as a plugin: MASON's ``antsforage`` ants on a grid, their simulation
and benchmark (an evolved ant policy is yet to come)."""

from __future__ import annotations

import json

from evoforage.argtypes import positive_int
from evoforage.problems import ProblemPlugin


class AntsPlugin(ProblemPlugin):
    name = "ants"
    summary = "two-pheromone ant foraging on a grid (MASON's antsforage demo)"
    label_names = ("task",)

    def register_commands(self, subparsers) -> None:
        from evoforage.problems.ants.cli import register

        register(subparsers)

    def add_bench_arguments(self, parser) -> bool:
        parser.add_argument("--steps", type=positive_int, default=10_000,
                            help="steps of the default world (default 10000)")
        parser.add_argument("--ants", type=positive_int, default=1000,
                            help="ants in the default world (default 1000)")
        parser.add_argument("--evaporation", choices=["sweep", "lazy", "scaled"],
                            default="sweep", help="evaporation mode (default sweep)")
        parser.add_argument("--no-scaling", action="store_true",
                            help="skip the 10 000 and 100 000 ants scaling runs")
        parser.add_argument("--json", action="store_true", help="print one JSON object")
        parser.set_defaults(func=cmd_bench)
        return True


def cmd_bench(args) -> int:
    from evoforage.problems.ants.simulate import bench

    out = bench(steps=args.steps, ants=args.ants, scaling=not args.no_scaling,
                evaporation=args.evaporation)
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"evoforage bench --problem ants: {args.ants} ants, {args.steps} steps, "
          f"evaporation {args.evaporation}")
    for key, value in out.items():
        if isinstance(value, (int, float)):
            print(f"  {key:24s} {value:14.2f}")
    for row in out.get("scaling", []):
        print("  scaling: " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                        for k, v in row.items()))
    return 0
