"""The run database: SQLite in WAL mode, written only by the driver, one transaction per
generation (statistics, individuals, evaluations and the checkpoint together), so a kill at
any moment leaves it at the end of the last finished generation.

Problem-neutral: a run records its problem's name, its labels (what runs are grouped by, e.g.
morphology and task) and its resolved configuration; an evaluation its fitness, the team and
individual fitness of problems with teams, and the problem's other metrics as JSON.

Usage::

    store = RunStore("runs/evoforage.db")
    run_id = store.create_run(problem="foraging", labels={...}, config={...}, seed=1,
                              generations=70, versions=package_versions())
    store.write_generation(run_id, generation, stats, individuals, evaluations, checkpoint, wall)
    store.set_status(run_id, "finished")

A database written by an older release is migrated when opened for writing, and read through
an in-memory migrated copy when opened read-only (the file is then never written). One from a
newer release is refused. Notebooks read it through :mod:`evoforage.analysis.data`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sqlite3
import sys
import time
from pathlib import Path

from evoforage.engine.records import EvaluationRecord, GenerationStats
from evoforage.errors import StoreError
from evoforage.store.migrations import MIGRATIONS, SCHEMA, SCHEMA_VERSION

__all__ = ["RunStore", "StoreError", "SCHEMA_VERSION", "config_fingerprint"]

TABLES = {"meta", "runs", "generations", "individuals", "evaluations", "checkpoints"}


def _num(x):
    """SQLite has no NaN: store it as NULL."""
    if x is None:
        return None
    x = float(x)
    return None if math.isnan(x) else x


def _json(x):
    return None if x is None else json.dumps(x, sort_keys=True)


def _damage(err: sqlite3.DatabaseError) -> str:
    """SQLite's complaint as one of two plain answers."""
    if "malformed" in str(err) or "corrupt" in str(err):
        return f"the run database is corrupt ({err})"
    return f"not an evoforage run database ({err})"


def schema_version(conn: sqlite3.Connection, path) -> int | None:
    """The schema version of an open database; ``None`` for an empty one. Raises
    :class:`StoreError` for a file that is not an evoforage run database or is corrupt."""
    try:
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    except sqlite3.DatabaseError as err:
        raise StoreError(f"{path}: {_damage(err)}") from None
    if not tables:
        return None
    if "meta" not in tables or not {"runs", "generations"} <= tables:
        raise StoreError(f"{path}: not an evoforage run database (tables: "
                         f"{', '.join(sorted(tables)) or 'none'})")
    try:
        row = conn.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        version = int(row[0])
    except sqlite3.DatabaseError as err:
        raise StoreError(f"{path}: {_damage(err)}") from None
    except (TypeError, ValueError):
        raise StoreError(f"{path}: not an evoforage run database (no schema version)") from None
    missing = TABLES - tables
    if missing and version >= 2:
        raise StoreError(f"{path}: the run database is damaged: table "
                         f"{', '.join(sorted(missing))} is missing")
    return version


def config_fingerprint(config: dict) -> str:
    """What makes two runs the same configuration: every setting except the seed and where
    the evaluations ran. Runs that differ in anything else are never pooled."""
    keep = {k: v for k, v in config.items() if k not in ("seed", "executor", "preset")}
    return hashlib.sha1(json.dumps(keep, sort_keys=True).encode()).hexdigest()[:8]


class RunStore:
    """The single writer of a run database (or a reader, with ``read_only``)."""

    def __init__(self, path: str | Path, read_only: bool = False, must_exist: bool = False):
        """``must_exist``: refuse to create a database (``--resume`` needs one with runs)."""
        self.path = Path(path)
        self.read_only = read_only
        if must_exist and (not self.path.is_file() or self.path.stat().st_size == 0):
            raise StoreError(f"no run database at {self.path}"
                             + (" (the file is empty)" if self.path.is_file() else ""))
        if read_only:
            self.conn = self._open_read_only()
        else:
            self.conn = self._open_for_writing()
        self.conn.row_factory = sqlite3.Row

    # ------------------------------------------------------------------ opening
    def _open_read_only(self) -> sqlite3.Connection:
        if not self.path.is_file():
            raise StoreError(f"no run database at {self.path}")
        # a database on a read-only share cannot hold WAL's shared-memory file: open it
        # immutable (mode bits too, since root may write where the share's owner said no)
        writable_dir = (os.access(self.path.parent, os.W_OK)
                        and os.stat(self.path.parent).st_mode & 0o222 != 0)
        uri = f"file:{self.path}?{'mode=ro' if writable_dir else 'immutable=1'}"
        conn = sqlite3.connect(uri, uri=True)
        version = self._check_version(conn)
        if version is not None and version < SCHEMA_VERSION:
            memory = sqlite3.connect(":memory:", isolation_level=None)
            conn.backup(memory)
            conn.close()
            self._migrate(memory, version)
            conn = memory
        return conn

    def _open_for_writing(self) -> sqlite3.Connection:
        if self.path.is_dir():
            raise StoreError(f"--db {self.path} is a directory, not a database file")
        if self.path.parent.exists() and not self.path.parent.is_dir():
            raise StoreError(f"--db {self.path}: {self.path.parent} is a file, not a directory")
        try:
            if not self.path.parent.exists():
                self.path.parent.mkdir(parents=True)
                print(f"note: created the directory {self.path.parent}/ for {self.path.name}",
                      file=sys.stderr)
        except OSError as err:
            raise StoreError(f"--db {self.path}: cannot create its directory ({err.strerror})") from None
        conn = None
        try:
            conn = sqlite3.connect(self.path, isolation_level=None)
            version = self._check_version(conn)
            conn.execute("PRAGMA journal_mode=WAL")
            conn.execute("PRAGMA synchronous=NORMAL")
            if version is None:
                with _Transaction(conn):
                    for statement in SCHEMA:
                        conn.execute(statement)
                    conn.execute("INSERT INTO meta VALUES ('schema_version', ?)",
                                 (str(SCHEMA_VERSION),))
            elif version < SCHEMA_VERSION:
                self._migrate(conn, version)
            conn.execute("PRAGMA foreign_keys=ON")  # after migrating: it recreates tables
        except sqlite3.DatabaseError as err:
            if conn is not None:
                conn.close()
            raise StoreError(f"{self.path}: cannot open the run database ({err})") from None
        return conn

    def _check_version(self, conn) -> int | None:
        version = schema_version(conn, self.path)
        if version is not None and version > SCHEMA_VERSION:
            conn.close()
            raise StoreError(f"{self.path}: written by a newer evoforage (schema {version}; this "
                             f"release reads up to {SCHEMA_VERSION}); upgrade evoforage to open it")
        return version

    @staticmethod
    def _migrate(conn: sqlite3.Connection, version: int) -> None:
        """Every migration from ``version`` up, in one transaction."""
        with _Transaction(conn):
            for step in range(version, SCHEMA_VERSION):
                MIGRATIONS[step](conn)
            conn.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'",
                         (str(SCHEMA_VERSION),))

    def close(self):
        self.conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ------------------------------------------------------------------ writing
    def _transaction(self):
        if self.read_only:
            raise StoreError(f"{self.path} is open read-only")
        return _Transaction(self.conn)

    def create_run(self, *, problem: str, labels: dict, config: dict, seed: int,
                   generations: int, versions: dict, preset: str | None = None) -> int:
        now = time.time()
        with self._transaction():
            cur = self.conn.execute(
                "INSERT INTO runs (problem, labels_json, seed, preset, config_json, versions_json,"
                " status, generations_planned, created_at, updated_at)"
                " VALUES (?,?,?,?,?,?,'running',?,?,?)",
                (problem, _json(labels), int(seed), preset, _json(config), _json(versions),
                 int(generations), now, now))
            return int(cur.lastrowid)

    def write_generation(self, run_id: int, generation: int, stats: GenerationStats,
                         individuals: list[tuple], evaluations: list[EvaluationRecord],
                         checkpoint: dict, wall_seconds: float) -> None:
        """Everything about one generation, atomically. ``individuals`` are
        ``(idx, tree, fitness, size, height, origin, parents)`` rows."""
        with self._transaction():
            self._insert_generation(run_id, generation, stats, individuals, evaluations,
                                    checkpoint, wall_seconds)

    def write_learner_chunks(self, chunks: list[tuple], wall_seconds: float,
                             finished: bool) -> None:
        """One chunk of steps of a group of learner runs (runs with no trees), atomically:
        ``chunks`` are ``(run_id, chunk, stats, evaluation, checkpoint)``; ``finished``: the
        runs end with it. A resumed run is running again; the error of an earlier failed
        attempt stays, so a finished run still shows that it was once resumed after one."""
        with self._transaction():
            for run_id, chunk, stats, evaluation, checkpoint in chunks:
                self._insert_generation(run_id, chunk, stats, [], [evaluation], checkpoint,
                                        wall_seconds)
                self.conn.execute("UPDATE runs SET status = ?, updated_at = ? WHERE run_id = ?",
                                  ("finished" if finished else "running", time.time(), run_id))

    def _insert_generation(self, run_id, generation, s: GenerationStats, individuals,
                           evaluations, checkpoint, wall_seconds) -> None:
        self.conn.execute(
            "INSERT INTO generations (run_id, generation, best_individual_fitness,"
            " mean_individual_fitness, median_individual_fitness, best_team_fitness,"
            " mean_team_fitness, mean_size, max_size, mean_height, evaluations,"
            " failed_evaluations, retried_evaluations, wall_seconds)"
            " VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
            (run_id, generation, _num(s.best_individual_fitness),
             _num(s.mean_individual_fitness), _num(s.median_individual_fitness),
             _num(s.best_team_fitness), _num(s.mean_team_fitness), s.mean_size, s.max_size,
             s.mean_height, s.evaluations, s.failed_evaluations, s.retried_evaluations,
             wall_seconds))
        self.conn.executemany(
            "INSERT INTO individuals (run_id, generation, idx, tree, fitness, size, height,"
            " origin, parents) VALUES (?,?,?,?,?,?,?,?,?)",
            [(run_id, generation, idx, tree, _num(fit), size, height, origin,
              json.dumps(parents)) for idx, tree, fit, size, height, origin, parents
             in individuals])
        self.conn.executemany(
            "INSERT INTO evaluations (run_id, generation, eval_idx, seed, members, fitness,"
            " team_fitness, individual_fitness, metrics_json, failed, attempts, error)"
            " VALUES (?,?,?,?,?,?,?,?,?,?,?,?)",
            [(run_id, generation, e.index, int(e.seed), json.dumps(list(e.members)),
              _num(e.fitness), _num(e.team_fitness),
              None if e.individual_fitness is None else json.dumps(list(e.individual_fitness)),
              _json(e.metrics), int(e.failed), int(e.attempts), e.error)
             for e in evaluations])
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
        return _run_dict(row, self.path)

    def runs(self) -> list[dict]:
        return [_run_dict(r, self.path)
                for r in self.conn.execute("SELECT * FROM runs ORDER BY run_id")]

    def checkpoint(self, run_id: int) -> dict | None:
        row = self.conn.execute("SELECT state FROM checkpoints WHERE run_id = ?",
                                (run_id,)).fetchone()
        if row is None:
            return None
        try:
            state = json.loads(row[0])
        except json.JSONDecodeError:
            raise StoreError(f"run {run_id}: table checkpoints: the checkpoint is not valid "
                             "JSON") from None
        if not isinstance(state, dict):
            raise StoreError(f"run {run_id}: table checkpoints: the checkpoint is not a mapping")
        return state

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

    def best_evaluation(self, run_id: int, column: str = "fitness") -> dict | None:
        """The run's best successful evaluation by ``column`` (``fitness`` or
        ``team_fitness``), in the run's direction; latest generation first on ties."""
        if column not in ("fitness", "team_fitness"):
            raise ValueError(column)
        run = self.run(run_id)
        order = "ASC" if run["config"].get("direction") == "min" else "DESC"
        row = self.conn.execute(
            f"SELECT * FROM evaluations WHERE run_id = ? AND failed = 0 AND {column} IS NOT NULL"
            f" ORDER BY {column} {order}, generation DESC, eval_idx ASC LIMIT 1",
            (run_id,)).fetchone()
        if row is None:
            return None
        out = dict(row)
        try:
            out["members"] = json.loads(out["members"])
            out["metrics"] = json.loads(out.pop("metrics_json") or "{}")
        except json.JSONDecodeError:
            raise StoreError(f"run {run_id}: table evaluations: row {out['eval_idx']} of "
                             f"generation {out['generation']} is not valid JSON") from None
        return out

    def individuals(self, run_id: int, generation: int) -> dict[int, str]:
        return {r["idx"]: r["tree"] for r in self.conn.execute(
            "SELECT idx, tree FROM individuals WHERE run_id = ? AND generation = ?",
            (run_id, generation))}


def _run_dict(row, path) -> dict:
    out = dict(row)
    try:
        out["config"] = json.loads(out.pop("config_json"))
        out["versions"] = json.loads(out.pop("versions_json"))
        out["labels"] = json.loads(out.pop("labels_json"))
    except (json.JSONDecodeError, TypeError):
        raise StoreError(f"{path}: run {out['run_id']}: table runs: the stored configuration "
                         "is not valid JSON") from None
    if not isinstance(out["config"], dict) or not isinstance(out["labels"], dict):
        raise StoreError(f"{path}: run {out['run_id']}: table runs: the stored configuration "
                         "is not a mapping")
    return out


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
