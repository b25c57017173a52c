"""The run database's schema, and the migrations from every older version to it.

Version 1 (evoforage 0.1) had foraging's columns on ``runs`` (morphology, task,
team_composition, selection_level, morphology_yaml), which bounty reused for its experiments
and policies, and foraging's columns on ``evaluations`` (collected, knocked_out, steps), where
bounty kept ``{experiment, completions}``. Version 2 is problem-neutral: runs carry
``labels_json``; evaluations a generic ``fitness``, the team and individual fitness of problems
with teams, ``metrics_json`` for the rest, and the number of attempts (a retried evaluation
leaves a trace); generations count retried evaluations.

``MIGRATIONS[v](conn)`` turns a version-``v`` database into version ``v + 1``; the store runs
them inside one transaction, with foreign keys off, so an interrupted migration leaves the old
database as it was.
"""

from __future__ import annotations

import json

SCHEMA_VERSION = 2

RUNS = """CREATE TABLE runs (
    run_id INTEGER PRIMARY KEY AUTOINCREMENT,
    problem TEXT NOT NULL,
    labels_json TEXT NOT NULL,
    seed INTEGER NOT NULL,
    preset TEXT,
    config_json TEXT NOT NULL,
    versions_json TEXT NOT NULL,
    status TEXT NOT NULL,
    generations_planned INTEGER NOT NULL,
    generations_done INTEGER NOT NULL DEFAULT 0,
    created_at REAL NOT NULL,
    updated_at REAL NOT NULL,
    wall_seconds REAL NOT NULL DEFAULT 0,
    error TEXT
)"""

GENERATIONS = """CREATE TABLE generations (
    run_id INTEGER NOT NULL REFERENCES runs(run_id),
    generation INTEGER NOT NULL,
    best_individual_fitness REAL,
    mean_individual_fitness REAL,
    median_individual_fitness REAL,
    best_team_fitness REAL,
    mean_team_fitness REAL,
    mean_size REAL,
    max_size INTEGER,
    mean_height REAL,
    evaluations INTEGER,
    failed_evaluations INTEGER,
    retried_evaluations INTEGER NOT NULL DEFAULT 0,
    wall_seconds REAL,
    PRIMARY KEY (run_id, generation)
)"""

INDIVIDUALS = """CREATE TABLE individuals (
    run_id INTEGER NOT NULL REFERENCES runs(run_id),
    generation INTEGER NOT NULL,
    idx INTEGER NOT NULL,
    tree TEXT NOT NULL,
    fitness REAL,
    size INTEGER,
    height INTEGER,
    origin TEXT,
    parents TEXT,
    PRIMARY KEY (run_id, generation, idx)
)"""

EVALUATIONS = """CREATE TABLE evaluations (
    run_id INTEGER NOT NULL REFERENCES runs(run_id),
    generation INTEGER NOT NULL,
    eval_idx INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    members TEXT NOT NULL,
    fitness REAL,
    team_fitness REAL,
    individual_fitness TEXT,
    metrics_json TEXT,
    failed INTEGER NOT NULL DEFAULT 0,
    attempts INTEGER NOT NULL DEFAULT 1,
    error TEXT,
    PRIMARY KEY (run_id, generation, eval_idx)
)"""

CHECKPOINTS = """CREATE TABLE checkpoints (
    run_id INTEGER PRIMARY KEY REFERENCES runs(run_id),
    generation INTEGER NOT NULL,
    state TEXT NOT NULL
)"""

SCHEMA = ["CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT)", RUNS, GENERATIONS,
          INDIVIDUALS, EVALUATIONS, CHECKPOINTS]


def _v1_labels(problem: str, morphology, task, composition, selection) -> dict:
    if problem == "foraging":
        return {"morphology": morphology, "task": task,
                "team_mode": f"{composition}/{selection}"}
    if problem == "bounty":
        return {"experiments": task, "policies": composition}
    return {k: v for k, v in (("morphology", morphology), ("task", task),
                              ("team_composition", composition),
                              ("selection_level", selection)) if v is not None}


def _v1_bounty_config(config: dict) -> dict:
    """Bounty's executor settings moved from flat fields into an ``executor`` mapping."""
    if isinstance(config.get("executor"), dict):
        return config
    out = dict(config)
    out["executor"] = {"kind": out.pop("executor", "process"), "workers": out.pop("workers", None),
                       "scheduler": None}
    return out


def v1_to_v2(conn) -> None:
    runs = conn.execute("SELECT run_id, problem, morphology, task, team_composition,"
                        " selection_level, seed, preset, config_json, versions_json, status,"
                        " generations_planned, generations_done, created_at, updated_at,"
                        " wall_seconds, error FROM runs").fetchall()
    problems = {}
    conn.execute("DROP TABLE runs")  # the 12-step way: foreign keys are off while migrating
    conn.execute(RUNS)
    for (run_id, problem, morph, task, comp, sel, seed, preset, config, versions, status,
         planned, done, created, updated, wall, error) in runs:
        problems[run_id] = problem
        if problem == "bounty":
            config = json.dumps(_v1_bounty_config(json.loads(config)), sort_keys=True)
        conn.execute("INSERT INTO runs VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                     (run_id, problem, json.dumps(_v1_labels(problem, morph, task, comp, sel),
                                                  sort_keys=True),
                      seed, preset, config, versions, status, planned, done, created, updated,
                      wall, error))

    conn.execute("ALTER TABLE generations ADD COLUMN retried_evaluations INTEGER NOT NULL"
                 " DEFAULT 0")
    # bounty stored its total bounty in the team columns; it has no teams in version 2
    conn.execute("UPDATE generations SET best_team_fitness = NULL, mean_team_fitness = NULL"
                 " WHERE run_id IN (SELECT run_id FROM runs WHERE problem = 'bounty')")

    rows = conn.execute("SELECT run_id, generation, eval_idx, seed, members, team_fitness,"
                        " individual_fitness, collected, knocked_out, steps, failed, error"
                        " FROM evaluations").fetchall()
    conn.execute("DROP TABLE evaluations")
    conn.execute(EVALUATIONS)
    out = []
    for run_id, gen, idx, seed, members, team, indiv, collected, knocked, steps, failed, error in rows:
        collected = None if collected is None else json.loads(collected)
        if problems.get(run_id) == "bounty":
            metrics = dict(collected or {})
            metrics["steps"] = steps
            fitness, team = team, None
        else:
            metrics = {"collected": collected,
                       "knocked_out": None if knocked is None else json.loads(knocked),
                       "steps": steps}
            fitness = team
        out.append((run_id, gen, idx, seed, members, fitness, team, indiv,
                    None if failed else json.dumps(metrics, sort_keys=True), failed,
                    2 if failed else 1, error))
    conn.executemany("INSERT INTO evaluations VALUES (?,?,?,?,?,?,?,?,?,?,?,?)", out)


MIGRATIONS = {1: v1_to_v2}
