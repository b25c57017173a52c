"""Studies: a grid of foraging runs (morphologies x tasks x team modes x seeds) in one database.

A study file::

    name: morphology-study
    morphologies: [1U, 1T, 3U, 3T, 8U, 8T, 4U3T, 4U4T]
    tasks: [small, medium, large]
    team_modes: [heterogeneous/individual]      # composition/selection
    seeds: 10                                    # 1..10, or a list
    preset: paper
    gp: {}            # overrides, as in an experiment file
    teams: {}
    steps: null
    robots: null
    executor: {kind: process}

Sweeping (``evoforage sweep``, :func:`evoforage.driver.sweep_plan`) is resumable: a run of the grid that finished is
skipped, an unfinished one resumed. Runs are matched on their resolved configuration
(executor settings aside).
"""

from __future__ import annotations

import itertools
from pathlib import Path

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from evoforage.config import ConfigError, LoadedYaml, validate
from evoforage.engine.algorithm import GPParams
from evoforage.engine.evaluators import ExecutorConfig
from evoforage.problems import merge_settings, study_seeds
from evoforage.problems.foraging.problem import (
    ForagingExperiment, TeamsConfig, resolve_experiment,
)


class StudyFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    problem: Literal["foraging"] = "foraging"
    name: str = "study"
    morphologies: list[str] = Field(min_length=1)
    tasks: list[str] = Field(min_length=1)
    team_modes: list[str] = Field(default_factory=lambda: ["heterogeneous/individual"])
    seeds: int | list[int] = 1
    preset: Literal["smoke", "quick", "paper"] = "paper"
    gp: dict = Field(default_factory=dict)
    teams: dict = Field(default_factory=dict)
    steps: int | None = Field(None, ge=1)
    robots: int | None = Field(None, ge=1)
    executor: dict = Field(default_factory=dict)

    @field_validator("team_modes")
    @classmethod
    def _modes(cls, v):
        for mode in v:
            parts = mode.split("/")
            if (len(parts) != 2 or parts[0] not in ("heterogeneous", "homogeneous")
                    or parts[1] not in ("individual", "team")):
                raise ValueError(f"team mode {mode!r}: use composition/selection, e.g. "
                                 "heterogeneous/individual")
        return v


def load_study(loaded: LoadedYaml) -> tuple[str, list[ForagingExperiment]]:
    """The study's name and its grid of resolved experiments, all validated before anything
    runs."""
    study = validate(StudyFile, loaded.data, loaded)
    base = Path(loaded.source).parent
    experiments = []
    for morph, task, mode, seed in itertools.product(study.morphologies, study.tasks,
                                                     study.team_modes,
                                                     study_seeds(study.seeds, loaded)):
        composition, selection = mode.split("/")
        morph_spec = str(base / morph) if (base / morph).exists() else morph
        task_spec = str(base / task) if (base / task).exists() else task
        try:
            exp = resolve_experiment(morphology=morph_spec, task=task_spec, preset=study.preset,
                                     seed=seed, steps=study.steps, robots=study.robots,
                                     composition=composition, selection=selection)
        except ConfigError as err:
            raise ConfigError(loaded.source, loaded.line_of(("morphologies",)), err.field or "morphologies",
                              err.message) from None
        updates = {"gp": validate(GPParams, merge_settings(exp.gp.model_dump(), study.gp), loaded, ("gp",)),
                   "teams": validate(TeamsConfig, merge_settings(exp.teams.model_dump(), study.teams),
                                     loaded, ("teams",)),
                   "executor": validate(ExecutorConfig, study.executor, loaded, ("executor",))}
        experiments.append(exp.model_copy(update=updates))
    return study.name, experiments
