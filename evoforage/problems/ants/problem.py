"""Evolving the ants' move with the typed GP engine.

One tree of ``primitives/ants.py`` moves every ant (homogeneous); the deposit stays the demo's
rule (a carrier lays to-food, a non-carrier to-nest), so evolution looks for a way to follow
the pheromones, not for what to lay. On a ``model: utility`` task the tree is of the utility
model's primitive set and the model's update and state bookkeeping stay (exploring, arriving,
panic); the tree chooses every other move. An evaluation is one episode of the task's world from
reset for ``steps`` steps; its fitness is the food delivered (higher is better). An
individual's fitness is the mean over its ``seeds`` worlds; every individual of a generation
meets the same worlds (seeds from :func:`evoforage.engine.rng.evaluation_seed`), so they are
compared fairly.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field

from evoforage.engine.records import EvaluationRecord, GenerationRecords, assign_each_alone
from evoforage.engine.rng import evaluation_seed
from evoforage.problems import ExperimentBase
from evoforage.problems.settings import MAX_HORIZON, MAX_WORLDS, task_loader
from evoforage.primitives.ants import build_pset, build_utility_pset

from .config import AntsTask, load_task

PRESETS = {
    "smoke": {"task": "small", "steps": 400, "seeds": 1,
              "gp": {"population": 10, "generations": 2, "max_depth": 6}},
    "quick": {"task": "default", "steps": 2000, "seeds": 1,
              "gp": {"population": 30, "generations": 8}},
    "paper": {"task": "default", "steps": 10_000, "seeds": 2,
              "gp": {"population": 200, "generations": 50}},
}

#: offsets of the world seeds in evaluation_seed's index (clear of the individuals' indices)
WORLD_SEED_INDEX = 1_000_000


class AntsExperiment(ExperimentBase):
    """A resolved ants evolution, as stored in the run database (the task in full, so a run
    replays without its task file)."""

    task: Annotated[AntsTask, task_loader(load_task)] = Field(
        default_factory=AntsTask, description="the world: a task file, a shipped task's name "
        "(default, small, one-pheromone, utility, ...) or its fields")
    steps: int = Field(2000, ge=1, le=MAX_HORIZON, description="horizon of each evaluation")
    seeds: int = Field(1, ge=1, le=MAX_WORLDS, description="worlds per individual and generation")


class AntsProblem:
    name = "ants"
    direction = "max"

    def __init__(self, experiment: AntsExperiment):
        self.experiment = experiment
        build = build_utility_pset if experiment.task.model == "utility" else build_pset
        self.psets = [build(max_depth=experiment.gp.max_depth)]
        self.evaluate = evaluate_ants

    def tasks_per_generation(self, population_size: int) -> int:
        return population_size * self.experiment.seeds

    def make_tasks(self, population, generation, rng) -> list[dict]:
        exp = self.experiment
        task = exp.task.model_dump(mode="json")
        worlds = [evaluation_seed(exp.seed, generation, WORLD_SEED_INDEX + s)
                  for s in range(exp.seeds)]
        return [{"tree": ind.to_strings()[0], "task": task, "steps": exp.steps, "seed": seed,
                 "members": [i]} for i, ind in enumerate(population) for seed in worlds]

    def assign(self, population, tasks, outcomes) -> GenerationRecords:
        """An individual's fitness is the mean food delivered over its worlds."""
        def record(k, task, out):
            res = out.value
            return EvaluationRecord(
                k, task["seed"], tuple(task["members"]), fitness=float(res["delivered"]),
                metrics={"steps": task["steps"], "task": task["task"]["name"],
                         "first_delivery_step": res["first_delivery_step"],
                         "carrying_at_end": res["carrying_at_end"]},
                attempts=out.attempts, error=out.error)

        return assign_each_alone(population, tasks, outcomes, record)


def evaluate_ants(task: dict) -> dict:
    """One episode with every ant moved by ``task["tree"]`` (of the demo's primitive set, or
    of the utility model's on a ``model: utility`` task); plain data in and out."""
    from .world import make_world

    world = make_world(AntsTask.model_validate(task["task"]), policy="tree", tree=task["tree"])
    world.reset(int(task["seed"]))
    curve = world.run(int(task["steps"]))
    delivered = int(curve[-1])
    return {"delivered": delivered,
            "first_delivery_step": int(np.argmax(curve > 0)) + 1 if delivered else None,
            "carrying_at_end": int(world.carrying.sum())}


def move_profile(tree, task: AntsTask, seed: int = 0, warmup: int = 2000,
                 steps: int = 20) -> dict:
    """What a tree's ants do once trails may have formed: run the compiled world ``warmup``
    steps, then ``steps`` more in the reference world (the Python closures) logging every
    move. Returns the fractions of moves, among those where the followed pheromone (the one
    the ant does not lay) is sensed, that step onto a best neighbour by the followed
    pheromone, by the laid one, and straight on; and among the others, straight on. The
    climb rule scores about 0.9 on the first (its random actions take the rest)."""
    from .reference import reference_from
    from .world import AntWorld

    world = AntWorld(task, policy="tree", tree=tree)
    world.reset(seed)
    world.run(warmup)
    ref = reference_from(world)
    ref.move_log = []
    ref.run(steps)
    log = np.array(ref.move_log, dtype=bool).reshape(-1, 4)
    sensed, other = log[log[:, 0]], log[~log[:, 0]]

    def share(rows, col):
        return float(rows[:, col].mean()) if len(rows) else None

    return {"moves": len(log), "sensed_moves": len(sensed),
            "sensed_to_best_followed": share(sensed, 1), "sensed_to_best_laid": share(sensed, 2),
            "sensed_straight_on": share(sensed, 3), "unsensed_straight_on": share(other, 3)}


def utility_move_profile(tree, task: AntsTask, seed: int = 0, warmup: int = 2000,
                         steps: int = 20) -> dict:
    """What a tree's ants do under the utility model once utilities may have spread: run the
    compiled world ``warmup`` steps, then ``steps`` more in the reference world (the Python
    closures) logging every tree move of an ant not exploring. Returns, among the moves where
    the model would climb (a single highest neighbour by the sought utility, not below the
    ant's own), the share that step onto it; among those where the model would wander, the
    share onto a least walked neighbour (the highest ``U_wander``) and onto a highest
    neighbour by the sought utility; the share of all logged moves that stay; and the share
    that go where the model's own action goes. The model's tree scores 1 on the first, second
    and last."""
    from .reference import utility_reference_from
    from .world import UtilityWorld

    world = UtilityWorld(task, tree=tree)
    world.reset(seed)
    world.run(warmup)
    ref = utility_reference_from(world)
    ref.move_log = []
    ref.run(steps)
    log = np.array(ref.move_log, dtype=bool).reshape(-1, 5)
    climb, wander = log[log[:, 0]], log[~log[:, 0]]

    def share(rows, col):
        return float(rows[:, col].mean()) if len(rows) else None

    return {"moves": len(log), "climb_moves": len(climb), "wander_moves": len(wander),
            "climb_to_highest": share(climb, 1), "wander_to_least_walked": share(wander, 2),
            "wander_to_highest": share(wander, 3), "stays": share(log, 4),
            "as_the_model": share(log, 1)}


__all__ = ["AntsExperiment", "AntsProblem", "PRESETS", "evaluate_ants", "move_profile",
           "utility_move_profile"]
