"""Running a problem's evolution into the run database, and resuming it.

The driver is the only writer: workers return results, and each finished generation is written
in one transaction together with its checkpoint. Generic over problems (foraging, bounty, ...).
"""

from __future__ import annotations

import json
import platform
import time
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from typing import Callable

from evoforage.engine.algorithm import (
    GPParams, GenerationRecord, initial_state, run_generations, state_from_checkpoint,
)
from evoforage.store.db import RunStore, StoreError


def package_versions() -> dict:
    out = {"python": platform.python_version()}
    for name in ("evoforage", "deap", "pymunk", "numpy", "numba", "pydantic"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


@dataclass
class RunSummary:
    run_id: int
    generations_done: int
    status: str
    best_individual_fitness: float | None
    best_team_fitness: float | None
    db_path: str
    wall_seconds: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def tree_text(ind) -> str:
    """One tree as its string; several as a JSON list of strings."""
    strings = ind.to_strings()
    return strings[0] if len(strings) == 1 else json.dumps(strings)


def _write(store: RunStore, run_id: int, record: GenerationRecord, wall: float) -> dict:
    rec = record.problem_records
    summary = {"best_individual_fitness": record.summary["best_fitness"],
               "mean_individual_fitness": record.summary["mean_fitness"],
               "median_individual_fitness": record.summary["median_fitness"],
               "best_team_fitness": rec.get("best_team_fitness"),
               "mean_team_fitness": rec.get("mean_team_fitness"),
               "mean_size": record.summary["mean_size"], "max_size": record.summary["max_size"],
               "mean_height": record.summary["mean_height"],
               "evaluations": rec.get("evaluations_count", len(record.tasks)),
               "failed_evaluations": rec.get("failed_evaluations", 0)}
    individuals = [(ind.index, tree_text(ind), ind.fitness, ind.size, ind.height, ind.origin,
                    list(ind.parents)) for ind in record.population]
    store.write_generation(run_id, record.generation, summary, individuals,
                           rec.get("evaluations", []), record.checkpoint, wall)
    return summary


def evolve_into_store(problem, params: GPParams, store: RunStore, run_id: int, executor, *,
                      seed: int, resume: bool = False,
                      on_generation: Callable[[int, dict], None] | None = None,
                      on_evaluated: Callable[[int], None] | None = None) -> RunSummary:
    """Run (or continue) ``run_id`` to its last generation; returns the run's summary."""
    checkpoint = store.checkpoint(run_id) if resume else None
    if checkpoint is None:  # a new run, or one killed before its first generation finished
        state, resumed = initial_state(problem, params, seed), False
    else:
        state, resumed = state_from_checkpoint(checkpoint, problem), True
    store.set_status(run_id, "running")
    try:
        started = time.perf_counter()
        for record in run_generations(problem, params, state, executor, resumed=resumed,
                                      on_evaluated=on_evaluated):
            wall = time.perf_counter() - started
            summary = _write(store, run_id, record, wall)
            started = time.perf_counter()
            if on_generation:
                on_generation(record.generation, summary)
    except KeyboardInterrupt:
        store.set_status(run_id, "interrupted")
        raise
    except Exception as err:
        store.set_status(run_id, "failed", error=repr(err))
        raise
    store.set_status(run_id, "finished")
    return summarise_run(store, run_id)


def summarise_run(store: RunStore, run_id: int) -> RunSummary:
    run = store.run(run_id)
    gens = store.generations(run_id)
    minimise = run["config"].get("direction") == "min"
    pick = min if minimise else max

    def best(col):
        values = [g[col] for g in gens if g[col] is not None]
        return pick(values) if values else None

    return RunSummary(run_id, run["generations_done"], run["status"],
                      best("best_individual_fitness"), best("best_team_fitness"),
                      str(store.path), run["wall_seconds"])


def check_resumable(store: RunStore, run_id: int) -> dict:
    run = store.run(run_id)
    if run["status"] == "finished":
        raise StoreError(f"run {run_id} has already finished ({run['generations_done']} generations)")
    return run
