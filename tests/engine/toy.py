"""A tiny symbolic-regression problem for engine tests: no robots, no pymunk."""

from __future__ import annotations

import math
import operator

import numpy as np

from evoforage.engine.psets import TypedPrimitiveSet
from evoforage.engine.records import EvaluationRecord, GenerationRecords
from evoforage.engine.rng import evaluation_seed
from evoforage.engine.trees import compile_tree, parse_tree


class Num: ...
class Lit(Num): ...


def make_pset(max_depth=7, name="toy"):
    pset = TypedPrimitiveSet(name, [("x", Num)], Num)
    pset.add_primitive(operator.add, [Num, Num], Num, "add")
    pset.add_primitive(operator.sub, [Num, Num], Num, "sub")
    pset.add_primitive(operator.mul, [Num, Num], Num, "mul")
    pset.add_terminal(1.0, Lit, "1.0")
    pset.add_terminal(2.0, Lit, "2.0")
    return pset.finalize(max_depth)


def evaluate(task):
    """Squared error of every tree against x^2 + x on a few noisy points."""
    psets = [make_pset(name=f"toy{i}") for i in range(len(task["trees"]))]
    rng = np.random.default_rng(task["seed"])
    xs = rng.uniform(-1, 1, 8)
    if task.get("fail"):
        raise RuntimeError("deliberate failure")
    if task.get("flaky_dir"):  # fails on its first attempt only (a marker file remembers)
        import os

        marker = os.path.join(task["flaky_dir"], str(task["seed"]))
        if not os.path.exists(marker):
            open(marker, "w").close()
            raise RuntimeError("flaky first attempt")
    err = 0.0
    for text, pset in zip(task["trees"], psets):
        fn = compile_tree(parse_tree(text, pset), pset)
        err += float(sum((fn(x) - (x * x + x)) ** 2 for x in xs))
    return {"error": err}


class ToyProblem:
    name = "toy"
    direction = "min"

    def __init__(self, n_trees=1, seed=1, fail_every=0, flaky_every=0, flaky_dir=None):
        self.psets = [make_pset(name=f"toy{i}") for i in range(n_trees)]
        self.seed = seed
        self.fail_every = fail_every
        self.flaky_every, self.flaky_dir = flaky_every, flaky_dir
        self.evaluate = evaluate

    def make_tasks(self, population, generation, rng):
        return [{"trees": ind.to_strings(), "seed": evaluation_seed(self.seed, generation, i),
                 "fail": bool(self.fail_every and i % self.fail_every == 0),
                 "flaky_dir": self.flaky_dir if self.flaky_every and i % self.flaky_every == 0
                 else None}
                for i, ind in enumerate(population)]

    def assign(self, population, tasks, outcomes):
        rows = []
        for k, (ind, task, out) in enumerate(zip(population, tasks, outcomes)):
            ind.fitness = out.value["error"] if out.ok else math.nan
            rows.append(EvaluationRecord(k, task["seed"], (k,), fitness=ind.fitness,
                                         attempts=out.attempts, error=out.error) if out.ok else
                        EvaluationRecord.failure(k, task["seed"], (k,), out.error, out.attempts))
        return GenerationRecords(rows)


def crash_or_square(task):
    """Kills its worker process outright when asked to (a segfault stand-in)."""
    import os

    if task.get("crash"):
        os._exit(3)
    marker = task.get("crash_once")  # dies on its first attempt only
    if marker and not os.path.exists(marker):
        open(marker, "w").close()
        os._exit(3)
    return task["x"] ** 2
