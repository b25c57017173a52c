"""The run database: SQLite in WAL mode, written only by the driver, one transaction per
generation (statistics, individuals, evaluations and the checkpoint together), so a kill at
any moment leaves it at the end of the last finished generation.

Usage::

    store = RunStore("runs/evoforage.db")
    run_id = store.create_run(problem="foraging", config={...}, ...)
    store.write_generation(run_id, record_rows)
    store.finish_run(run_id, "finished")

Notebooks read it with ``pandas.read_sql`` (see :mod:`evoforage.store.read`).
"""

from __future__ import annotations

import json
import math
import sqlite3
import time
from pathlib import Path

from evoforage.errors import StoreError

__all__ = ["RunStore", "StoreError"]

SCHEMA_VERSION = 1

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS runs (
    run_id INTEGER PRIMARY KEY AUTOINCREMENT,
    problem TEXT NOT NULL,
    morphology TEXT,
    task TEXT,
    team_composition TEXT,
    selection_level TEXT,
    seed INTEGER NOT NULL,
    preset TEXT,
    config_json TEXT NOT NULL,
    morphology_yaml TEXT,
    versions_json TEXT NOT NULL,
    status TEXT NOT NULL,
    generations_planned INTEGER NOT NULL,
    generations_done INTEGER NOT NULL DEFAULT 0,
    created_at REAL NOT NULL,
    updated_at REAL NOT NULL,
    wall_seconds REAL NOT NULL DEFAULT 0,
    error TEXT
);
CREATE TABLE IF NOT EXISTS generations (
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
    wall_seconds REAL,
    PRIMARY KEY (run_id, generation)
);
CREATE TABLE IF NOT EXISTS individuals (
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
);
CREATE TABLE IF NOT EXISTS evaluations (
    run_id INTEGER NOT NULL REFERENCES runs(run_id),
    generation INTEGER NOT NULL,
    eval_idx INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    members TEXT NOT NULL,
    team_fitness REAL,
    individual_fitness TEXT,
    collected TEXT,
    knocked_out TEXT,
    steps INTEGER,
    failed INTEGER NOT NULL DEFAULT 0,
    error TEXT,
    PRIMARY KEY (run_id, generation, eval_idx)
);
CREATE TABLE IF NOT EXISTS checkpoints (
    run_id INTEGER PRIMARY KEY REFERENCES runs(run_id),
    generation INTEGER NOT NULL,
    state TEXT NOT NULL
);
"""




def _num(x):
    """SQLite has no NaN: store it as NULL."""
    if x is None:
        return None
    x = float(x)
    return None if math.isnan(x) else x


class RunStore:
    """The single writer of a run database."""

    def __init__(self, path: str | Path, read_only: bool = False):
        self.path = Path(path)
        if read_only:
            if not self.path.exists():
                raise StoreError(f"no run database at {self.path}")
            self.conn = sqlite3.connect(f"file:{self.path}?mode=ro", uri=True)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.conn = sqlite3.connect(self.path, isolation_level=None)
            self.conn.execute("PRAGMA journal_mode=WAL")
            self.conn.execute("PRAGMA synchronous=NORMAL")
            self.conn.execute("PRAGMA foreign_keys=ON")
            self.conn.executescript(SCHEMA)
            self.conn.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)",
                              (str(SCHEMA_VERSION),))
        self.conn.row_factory = sqlite3.Row

    def close(self):
        self.conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ------------------------------------------------------------------ writing
    def _transaction(self):
        return _Transaction(self.conn)

    def create_run(self, *, problem: str, config: dict, seed: int, generations: int,
                   versions: dict, morphology: str | None = None, task: str | None = None,
                   team_composition: str | None = None, selection_level: str | None = None,
                   preset: str | None = None, morphology_yaml: str | None = None) -> int:
        now = time.time()
        with self._transaction():
            cur = self.conn.execute(
                "INSERT INTO runs (problem, morphology, task, team_composition, selection_level,"
                " seed, preset, config_json, morphology_yaml, versions_json, status,"
                " generations_planned, created_at, updated_at)"
                " VALUES (?,?,?,?,?,?,?,?,?,?,'running',?,?,?)",
                (problem, morphology, task, team_composition, selection_level, int(seed), preset,
                 json.dumps(config, sort_keys=True), morphology_yaml,
                 json.dumps(versions, sort_keys=True), int(generations), now, now))
            return int(cur.lastrowid)

    def write_generation(self, run_id: int, generation: int, summary: dict,
                         individuals: list[tuple], evaluations: list[tuple], checkpoint: dict,
                         wall_seconds: float) -> None:
        """Everything about one generation, atomically."""
        with self._transaction():
            self.conn.execute(
                "INSERT INTO generations VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)",
                (run_id, generation, _num(summary.get("best_individual_fitness")),
                 _num(summary.get("mean_individual_fitness")),
                 _num(summary.get("median_individual_fitness")),
                 _num(summary.get("best_team_fitness")), _num(summary.get("mean_team_fitness")),
                 summary.get("mean_size"), summary.get("max_size"), summary.get("mean_height"),
                 summary.get("evaluations"), summary.get("failed_evaluations"), wall_seconds))
            self.conn.executemany(
                "INSERT INTO individuals VALUES (?,?,?,?,?,?,?,?,?)",
                [(run_id, generation, idx, tree, _num(fit), size, height, origin,
                  json.dumps(parents)) for idx, tree, fit, size, height, origin, parents
                 in individuals])
            self.conn.executemany(
                "INSERT INTO evaluations VALUES (?,?,?,?,?,?,?,?,?,?,?,?)",
                [(run_id, generation, i, seed, json.dumps(members), _num(team),
                  None if indiv is None else json.dumps(indiv),
                  None if coll is None else json.dumps(coll),
                  None if ko is None else json.dumps(ko), steps, int(failed), error)
                 for i, seed, members, team, indiv, coll, ko, steps, failed, error
                 in evaluations])
            self.conn.execute("INSERT OR REPLACE INTO checkpoints VALUES (?,?,?)",
                              (run_id, generation, json.dumps(checkpoint)))
            self.conn.execute(
                "UPDATE runs SET generations_done = ?, updated_at = ?,"
                " wall_seconds = wall_seconds + ? WHERE run_id = ?",
                (generation + 1, time.time(), wall_seconds, run_id))

    def set_status(self, run_id: int, status: str, error: str | None = None) -> None:
        with self._transaction():
            self.conn.execute("UPDATE runs SET status = ?, error = ?, updated_at = ?"
                              " WHERE run_id = ?", (status, error, time.time(), run_id))

    # ------------------------------------------------------------------ reading
    def run(self, run_id: int) -> dict:
        row = self.conn.execute("SELECT * FROM runs WHERE run_id = ?", (run_id,)).fetchone()
        if row is None:
            raise StoreError(f"run {run_id} is not in {self.path}")
        out = dict(row)
        out["config"] = json.loads(out.pop("config_json"))
        out["versions"] = json.loads(out.pop("versions_json"))
        return out

    def runs(self) -> list[dict]:
        ids = [r[0] for r in self.conn.execute("SELECT run_id FROM runs ORDER BY run_id")]
        return [self.run(i) for i in ids]

    def checkpoint(self, run_id: int) -> dict | None:
        row = self.conn.execute("SELECT state FROM checkpoints WHERE run_id = ?",
                                (run_id,)).fetchone()
        return None if row is None else json.loads(row[0])

    def generations(self, run_id: int) -> list[dict]:
        return [dict(r) for r in self.conn.execute(
            "SELECT * FROM generations WHERE run_id = ? ORDER BY generation", (run_id,))]

    def best_individual(self, run_id: int) -> dict | None:
        """The best individual of the run, by the direction recorded in its config."""
        run = self.run(run_id)
        order = "ASC" if run["config"].get("direction") == "min" else "DESC"
        row = self.conn.execute(
            f"SELECT * FROM individuals WHERE run_id = ? AND fitness IS NOT NULL"
            f" ORDER BY fitness {order}, generation DESC, idx ASC LIMIT 1", (run_id,)).fetchone()
        return None if row is None else dict(row)


class _Transaction:
    def __init__(self, conn):
        self.conn = conn

    def __enter__(self):
        self.conn.execute("BEGIN IMMEDIATE")
        return self.conn

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.conn.execute("COMMIT")
        else:
            self.conn.execute("ROLLBACK")
        return False
