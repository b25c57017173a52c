"""Pheromone foraging as a plugin: MASON's ``antsforage`` ants on a grid, their simulation
and benchmark, and GP-evolved ant moves (``evoforage evolve --problem ants``)."""

from __future__ import annotations

from evoforage.problems import ProblemPlugin
from evoforage.problems.settings import add_world_arguments
from evoforage.problems.stored import best_recorded
from evoforage.problems.ants.problem import PRESETS, AntsExperiment, AntsProblem


class AntsPlugin(ProblemPlugin):
    name = "ants"
    summary = ("two-pheromone ant foraging on a grid (MASON's antsforage demo, Panait & Luke's "
               "utility model), evolved moves")
    experiment_model = AntsExperiment
    presets = PRESETS
    default_preset = "quick"

    def add_arguments(self, parser) -> None:
        add_world_arguments(parser, "default, small, one-pheromone; utility, utility-trail, "
                                    "...: the utility model, whose own primitive set the "
                                    "trees then use")

    def labels(self, exp: AntsExperiment) -> dict[str, str]:
        return {"task": exp.task.name}

    def title(self, exp: AntsExperiment) -> str:
        return (f"ants: one evolved move for all {exp.task.ants} ants, task {exp.task.name}, "
                f"food delivered in {exp.steps} steps, seed {exp.seed}")

    def make_problem(self, exp: AntsExperiment) -> AntsProblem:
        return AntsProblem(exp)

    def replay(self, store, run_id: int, exp: AntsExperiment) -> dict:
        """Re-run the run's best recorded evaluation (its tree, world and seed)."""
        from evoforage.problems.ants.problem import evaluate_ants

        best, members = best_recorded(self, store, run_id, exp)
        (parsed,) = members[0]
        steps = int(best["metrics"].get("steps", exp.steps))
        result = evaluate_ants({"tree": str(parsed), "task": exp.task.model_dump(mode="json"),
                                "steps": steps, "seed": best["seed"]})
        return {"run_id": run_id, "seed": best["seed"], "generation": best["generation"],
                "tree": str(parsed), "steps": steps, "recorded_fitness": best["fitness"],
                "replayed_fitness": float(result["delivered"]), **result}

    def register_commands(self, subparsers) -> None:
        from evoforage.problems.ants.cli import register

        register(subparsers)

    def add_bench_arguments(self, parser) -> None:
        from evoforage.problems.ants.bench import add_arguments

        add_arguments(parser)
