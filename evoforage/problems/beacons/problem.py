"""Evolving the beacon robots' policy with the typed GP engine.

An individual is two trees of ``primitives/beacons.py``: when to deploy a beacon (rule 6) and
what to do with the beacon a robot stands at (rule 4: keep, move or remove it); every robot
runs the same pair (homogeneous), and everything else is the hand-written rules of
:mod:`.reference` (the update, following the gradient, exploring). An evaluation is one
episode of the task's world from reset for ``steps`` steps in the compiled world; its fitness
is the food delivered (higher is better). An individual's fitness is the mean over its
``seeds`` worlds; every individual of a generation meets the same worlds (seeds from
:func:`evoforage.engine.rng.evaluation_seed`), so they are compared fairly, and no training
world is a seed below :data:`HELD_OUT_SEEDS`, the seeds the comparison with the hand-written
rules is made on (``evoforage beacons policy``).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from evoforage.engine.records import EvaluationRecord, GenerationRecords, assign_each_alone
from evoforage.engine.rng import evaluation_seed
from evoforage.problems import ExperimentBase
from evoforage.problems.settings import MAX_HORIZON, MAX_WORLDS, task_loader
from evoforage.primitives.beacons import build_psets

from .config import BeaconsTask, load_task

#: seeds below this are the comparison's; training worlds never use them
HELD_OUT_SEEDS = 1 << 20
#: offsets of the world seeds in evaluation_seed's index (clear of the individuals' indices)
WORLD_SEED_INDEX = 1_000_000

PRESETS = {
    "smoke": {"task": "small", "steps": 400, "seeds": 1,
              "gp": {"population": 8, "generations": 2, "max_depth": 5, "init_max_depth": 3}},
    "quick": {"task": "small", "steps": 1500, "seeds": 2,
              "gp": {"population": 24, "generations": 8, "max_depth": 6}},
    "paper": {"task": "default", "steps": 5000, "seeds": 2,
              "gp": {"population": 100, "generations": 30}},
}


class BeaconsExperiment(ExperimentBase):
    """A resolved beacons evolution, as stored in the run database (the task in full, so a
    run replays without its task file)."""

    task: Annotated[BeaconsTask, task_loader(load_task)] = Field(
        default_factory=BeaconsTask, description="the world: a task file, a shipped task's "
        "name (default, open, small, explore) or its fields")
    steps: int = Field(1500, ge=1, le=MAX_HORIZON, description="horizon of each evaluation")
    seeds: int = Field(1, ge=1, le=MAX_WORLDS, description="worlds per individual and generation")


def training_seed(run_seed: int, generation: int, world: int) -> int:
    """World ``world`` of a generation: :func:`~evoforage.engine.rng.evaluation_seed`, moved up
    by :data:`HELD_OUT_SEEDS` if it falls below it."""
    seed = evaluation_seed(run_seed, generation, WORLD_SEED_INDEX + world)
    return seed if seed >= HELD_OUT_SEEDS else seed + HELD_OUT_SEEDS


class BeaconsProblem:
    name = "beacons"

    def __init__(self, experiment: BeaconsExperiment):
        self.experiment = experiment
        self.psets = build_psets(experiment.gp.max_depth)
        self.evaluate = evaluate_beacons

    def tasks_per_generation(self, population_size: int) -> int:
        return population_size * self.experiment.seeds

    def make_tasks(self, population, generation, rng) -> list[dict]:
        exp = self.experiment
        task = exp.task.model_dump(mode="json")
        worlds = [training_seed(exp.seed, generation, s) for s in range(exp.seeds)]
        return [{"trees": ind.to_strings(), "task": task, "steps": exp.steps, "seed": seed,
                 "members": [i]} for i, ind in enumerate(population) for seed in worlds]

    def assign(self, population, tasks, outcomes) -> GenerationRecords:
        """An individual's fitness is the mean food delivered over its worlds."""
        def record(k, task, out):
            res = out.value
            return EvaluationRecord(
                k, task["seed"], tuple(task["members"]), fitness=float(res["delivered"]),
                metrics={"steps": task["steps"], "task": task["task"]["name"],
                         "beacons": res["beacons"], **res["counts"]},
                attempts=out.attempts, error=out.error)

        return assign_each_alone(population, tasks, outcomes, record)


def run_episode(task: BeaconsTask, policy, seed: int, steps: int) -> dict:
    """One episode in the compiled world: food delivered, beacons out at the end, the counts
    and the trail both ways at the end (``None``: none)."""
    from .trails import trail
    from .world import BeaconWorld

    world = BeaconWorld(task, policy)
    world.reset(int(seed))
    world.run(int(steps))
    b = world.beacon_arrays()
    return {"delivered": world.delivered, "beacons": int(b["alive"].sum()),
            "counts": world.counts,
            "to_food": trail(task, b["alive"], b["xy"], b["pheromones"], "food")[0],
            "to_nest": trail(task, b["alive"], b["xy"], b["pheromones"], "nest")[0]}


def evaluate_beacons(task: dict) -> dict:
    """One episode with every robot run by ``task["trees"]``; plain data in and out."""
    from .policy import RobotPolicy

    out = run_episode(BeaconsTask.model_validate(task["task"]), RobotPolicy(task["trees"]),
                      task["seed"], task["steps"])
    return {k: out[k] for k in ("delivered", "beacons", "counts")}


__all__ = ["BeaconsExperiment", "BeaconsProblem", "HELD_OUT_SEEDS", "PRESETS",
           "evaluate_beacons", "run_episode", "training_seed"]
