"""What an experiment is and how its settings are layered: the fields every experiment has
(:class:`ExperimentBase`), the one layering of preset, experiment file and flags
(:func:`layered_settings`), the default study file (a grid crossed with seeds,
:func:`default_study`), and the flags and fields of a problem that evolves in a task file's
world (:func:`add_world_arguments`, :func:`task_loader`). Used by the plugin contract's default hooks and by the problems' own
resolvers. Tests: ``tests/test_sweep.py`` and ``tests/test_plugin_contract.py``.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

from evoforage.argtypes import MAX_SEED, SEED_DEFAULT, bounded_int
from evoforage.config import ConfigError, LoadedYaml, executor_settings, load_yaml, validate
from evoforage.engine.algorithm import GPParams
from evoforage.engine.evaluators import ExecutorConfig

__all__ = ["MAX_HORIZON", "MAX_WORLDS", "ExperimentBase", "add_world_arguments",
           "default_study", "generic_overrides", "layered_settings", "load_experiment_file",
           "merge_settings", "study_seeds", "task_loader"]

#: the longest horizon of an evaluation in a task file's world (steps)
MAX_HORIZON = 1_000_000
#: the most worlds each individual meets a generation
MAX_WORLDS = 1000


class ExperimentBase(BaseModel):
    """What every resolved experiment has; a problem's model adds its own fields."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    seed: int = Field(SEED_DEFAULT, ge=0, le=MAX_SEED)
    preset: str | None = None
    gp: GPParams = Field(default_factory=GPParams)
    executor: ExecutorConfig = Field(default_factory=ExecutorConfig)


def merge_settings(base: dict, over: dict) -> dict:
    """``over`` on top of ``base``, recursively for nested mappings."""
    out = dict(base)
    for k, v in over.items():
        out[k] = (merge_settings(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict)
                  else v)
    return out


def layered_settings(config_file: str | None, options: dict[str, Any], *,
                     presets: dict[str, dict], default_preset: str,
                     flags: dict[str, tuple[str, ...]], file_model: type[BaseModel] | None = None,
                     file_paths: tuple[str, ...] = ()) -> tuple[dict, LoadedYaml | None]:
    """The one layering of an experiment's settings, lowest first: the preset (``--preset``,
    else the file's ``preset:``, else ``default_preset``), the experiment file, the engine's
    flags (:func:`generic_overrides`), then the problem's own flags, ``flags`` mapping each
    option's name to the setting it sets (``{"teams": ("teams", "composition")}``).

    ``file_model`` validates the file first (its errors name the file's line); ``file_paths``
    are the file's settings that name other files, read relative to the file's folder where
    such a file exists. Returns the settings (``preset`` set) and the loaded file, for the
    problem to validate or build its experiment from."""
    loaded = load_experiment_file(config_file)
    file_data: dict = {}
    if loaded:
        file_data = (validate(file_model, loaded.data, loaded).model_dump(exclude_none=True)
                     if file_model else dict(loaded.data))
        folder = Path(config_file).parent
        for key in file_paths:
            if isinstance(file_data.get(key), str) and (folder / file_data[key]).exists():
                file_data[key] = str(folder / file_data[key])
    preset = options.get("preset") or file_data.pop("preset", None) or default_preset
    if preset not in presets:
        raise ConfigError(loaded.source if loaded else "--preset", None, "preset",
                          f"unknown preset {preset!r} (known: {', '.join(presets)})")
    data = merge_settings(presets[preset], file_data)
    data = merge_settings(data, generic_overrides(options))
    for option, path in flags.items():
        if options.get(option) is not None:
            data = merge_settings(data, _nested(path, options[option]))
    data["preset"] = preset
    return data, loaded


def _nested(path: tuple[str, ...], value) -> dict:
    for key in reversed(path[1:]):
        value = {key: value}
    return {path[0]: value}


def generic_overrides(options: dict) -> dict:
    """The engine's flags as settings: population and generations, executor, seed."""
    gp = {k: options[f] for k, f in (("population", "pop"), ("generations", "gens"))
          if options.get(f) is not None}
    executor = executor_settings(kind=options.get("executor"), workers=options.get("workers"),
                                 scheduler=options.get("scheduler"))
    out: dict = {}
    if gp:
        out["gp"] = gp
    if executor:
        out["executor"] = executor
    if options.get("seed") is not None:
        out["seed"] = options["seed"]
    return out


def load_experiment_file(path: str | None) -> LoadedYaml | None:
    if not path:
        return None
    loaded = load_yaml(path)
    if not isinstance(loaded.data, dict):
        raise ConfigError(loaded.source, 1, "", "an experiment file must be a mapping of fields")
    return loaded


class _GridStudy(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    problem: str
    name: str = "study"
    preset: str | None = None
    seeds: int | list[int] = Field(1)
    grid: dict[str, list] = Field(default_factory=dict)
    settings: dict = Field(default_factory=dict)


def study_seeds(seeds: int | list[int], loaded: LoadedYaml) -> list[int]:
    """``seeds: N`` (1..N, N at most 10 000) or a list of distinct seeds."""
    line = loaded.line_of(("seeds",))
    if isinstance(seeds, int):
        if not 1 <= seeds <= 10_000:
            raise ConfigError(loaded.source, line, "seeds",
                              f"must be between 1 and 10000 (got {seeds})")
        return list(range(1, seeds + 1))
    if not seeds:
        raise ConfigError(loaded.source, line, "seeds", "the list of seeds is empty")
    if len(set(seeds)) != len(seeds):
        raise ConfigError(loaded.source, line, "seeds", "the list of seeds has duplicates")
    if any(not 0 <= s <= MAX_SEED for s in seeds):
        raise ConfigError(loaded.source, line, "seeds", f"seeds must be in 0..{MAX_SEED}")
    return list(seeds)


def default_study(plugin, loaded: LoadedYaml) -> tuple[str, list]:
    """The default study file: a list of settings crossed with seeds."""
    study = validate(_GridStudy, loaded.data, loaded)
    names = list(study.grid)
    experiments = []
    for values in itertools.product(*(study.grid[n] for n in names)):
        for seed in study_seeds(study.seeds, loaded):
            options = {**dict(zip(names, values)), "seed": seed, "preset": study.preset}
            base = plugin.resolve(None, {k: v for k, v in options.items() if v is not None})
            data = merge_settings(base.model_dump(), study.settings)
            experiments.append(validate(plugin.experiment_model, data, loaded, ("settings",)))
    return study.name, experiments


def add_world_arguments(parser, shipped: str) -> None:
    """``--task``, ``--steps`` and ``--seeds`` of a problem whose individuals are played in a
    task file's world; ``shipped`` lists the shipped tasks for the help."""
    parser.add_argument("--task", metavar="TASK.yaml",
                        help=f"the world: a task file or a shipped task ({shipped}); default: "
                             "the preset's")
    parser.add_argument("--steps", type=bounded_int(1, MAX_HORIZON),
                        help=f"horizon of each evaluation, 1 .. {MAX_HORIZON} (default: the "
                             "preset's)")
    parser.add_argument("--seeds", type=bounded_int(1, MAX_WORLDS),
                        help=f"worlds per individual and generation, 1 .. {MAX_WORLDS} "
                             "(default: the preset's)")


def task_loader(load_task) -> BeforeValidator:
    """A task field's validator: a string is a task file or a shipped task's name, read by
    ``load_task``, whose refusal becomes the field's error; anything else is validated as the
    task's fields."""
    def load(value):
        if isinstance(value, str):
            try:
                return load_task(value)
            except (ConfigError, OSError) as err:
                raise ValueError(str(err)) from None
        return value

    return BeforeValidator(load)
