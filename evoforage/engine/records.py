"""Typed records that pass from a problem, through the engine and the driver, to the store.

A problem's ``assign`` scores the population and returns one :class:`GenerationRecords`:
an :class:`EvaluationRecord` per evaluation task, plus the generation's team statistics when
the problem has teams. Plain dataclasses of plain values, so any store or notebook can read
them without knowing the problem.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class EvaluationRecord:
    """One evaluation task's result.

    ``fitness`` is the evaluation's own score in the problem's direction (a foraging team's
    team fitness, a bounty policy's mean total bounty). ``team_fitness`` and
    ``individual_fitness`` are set by problems with teams: the team's score and one credit per
    team member (robot or agent), so team and individual fitness can be compared. ``metrics``
    holds the problem's other measurements (collected resources, steps, experiment ...).
    """

    index: int
    seed: int
    members: tuple[int, ...]
    fitness: float | None = None
    team_fitness: float | None = None
    individual_fitness: tuple[float, ...] | None = None
    metrics: dict = field(default_factory=dict)
    failed: bool = False
    attempts: int = 1
    error: str | None = None

    @classmethod
    def failure(cls, index: int, seed: int, members, error: str | None,
                attempts: int = 2) -> "EvaluationRecord":
        return cls(index, int(seed), tuple(members), failed=True, attempts=attempts, error=error)


@dataclass(frozen=True)
class GenerationRecords:
    """What a problem's ``assign`` returns for one generation."""

    evaluations: list[EvaluationRecord]
    best_team_fitness: float | None = None
    mean_team_fitness: float | None = None

    @property
    def failed(self) -> int:
        return sum(1 for e in self.evaluations if e.failed)

    @property
    def retried(self) -> int:
        """Evaluations run more than once: those that needed a second attempt, and those
        run again because a worker died beside them (they succeed with an error text)."""
        return sum(1 for e in self.evaluations if e.attempts > 1 or (not e.failed and e.error))


@dataclass(frozen=True)
class GenerationStats:
    """One generation's statistics as the store records them."""

    best_individual_fitness: float
    mean_individual_fitness: float
    median_individual_fitness: float
    best_team_fitness: float | None
    mean_team_fitness: float | None
    mean_size: float
    max_size: int
    mean_height: float
    evaluations: int
    failed_evaluations: int
    retried_evaluations: int

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def team_statistics(values: list[float], direction: str) -> tuple[float, float]:
    """Best and mean of the teams' fitness (``nan`` when no team was evaluated)."""
    if not values:
        return math.nan, math.nan
    best = max(values) if direction == "max" else min(values)
    return float(best), float(sum(values) / len(values))


def assign_each_alone(population, tasks: list[dict], outcomes, record) -> GenerationRecords:
    """``assign`` for problems whose every task evaluates one individual alone
    (``task["members"] == [index]``): its fitness is the mean of its evaluations' fitness
    (``nan`` when every one failed). ``record(k, task, outcome)`` turns a successful outcome
    into its :class:`EvaluationRecord`; failures are recorded here."""
    scores: list[list[float]] = [[] for _ in population]
    rows = []
    for k, (task, out) in enumerate(zip(tasks, outcomes)):
        if not out.ok:
            rows.append(EvaluationRecord.failure(k, task["seed"], task["members"], out.error,
                                                 out.attempts))
            continue
        row = record(k, task, out)
        scores[task["members"][0]].append(row.fitness)
        rows.append(row)
    for ind, values in zip(population, scores):
        ind.fitness = float(np.mean(values)) if values else math.nan  # as every problem did
    return GenerationRecords(rows)
