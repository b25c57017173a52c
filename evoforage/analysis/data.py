"""Reading a run database into pandas frames (read-only), for plots and notebooks.

Usage::

    from evoforage.analysis.data import open_db, generations, evaluations
    conn = open_db("runs/evoforage.db")
    gens = generations(conn)            # one row per run x generation, with run columns

Every run carries its problem's labels (foraging: morphology, task, team_mode; bounty:
experiments, policies) as columns, and a ``configuration``: the labels, plus a short
fingerprint of the resolved settings when runs with the same labels differ in any other
setting (robots, steps, population, credit rule ...), so such runs are never pooled.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pandas as pd

from evoforage.store.db import RunStore, config_fingerprint

RUN_COLUMNS = ["run_id", "problem", "labels_json", "config_json", "seed", "preset", "status",
               "generations_done"]


def open_db(path: str | Path) -> sqlite3.Connection:
    """Open a run database read-only (a running evolution may keep writing to it; a database
    of an older release is read through a migrated in-memory copy)."""
    return RunStore(path, read_only=True).conn


def runs(conn: sqlite3.Connection, run_ids: list[int] | None = None) -> pd.DataFrame:
    """One row per run: its problem, its labels as columns, and its ``configuration``."""
    rows = []
    for r in conn.execute(f"SELECT {', '.join(RUN_COLUMNS)} FROM runs ORDER BY run_id"):
        run = dict(zip(RUN_COLUMNS, r))
        if run_ids and run["run_id"] not in run_ids:
            continue
        try:
            labels = json.loads(run.pop("labels_json"))
            config = json.loads(run.pop("config_json"))
        except (json.JSONDecodeError, TypeError):
            continue  # a damaged row: `evoforage report` names it
        rows.append({**run, **{k: v for k, v in labels.items() if k not in run},
                     "label": " / ".join(str(v) for v in labels.values()),
                     "fingerprint": config_fingerprint(config)})
    df = pd.DataFrame(rows, columns=None if rows else RUN_COLUMNS[:1] + ["problem", "label",
                                                                         "fingerprint"])
    if df.empty:
        df["configuration"] = pd.Series(dtype=str)
        return df
    # the fingerprint is shown only where it tells runs with the same labels apart
    per_label = df.groupby(["problem", "label"]).fingerprint.transform("nunique")
    df["configuration"] = df.label.where(per_label == 1, df.label + " [" + df.fingerprint + "]")
    return df


def generations(conn: sqlite3.Connection, run_ids: list[int] | None = None) -> pd.DataFrame:
    df = pd.read_sql("SELECT * FROM generations ORDER BY run_id, generation", conn)
    return df.merge(runs(conn, run_ids), on="run_id")


def evaluations(conn: sqlite3.Connection, run_ids: list[int] | None = None) -> pd.DataFrame:
    """One row per successful evaluation, with the max and mean individual fitness of its
    members (robots or agents) where the problem records them."""
    df = pd.read_sql("SELECT run_id, generation, eval_idx, fitness, team_fitness,"
                     " individual_fitness, metrics_json FROM evaluations WHERE failed = 0", conn)
    df = df.merge(runs(conn, run_ids), on="run_id")
    indiv = df.individual_fitness.map(lambda t: json.loads(t) if t else [])
    df["max_individual_fitness"] = indiv.map(lambda xs: max(xs) if xs else float("nan"))
    df["mean_individual_fitness"] = indiv.map(lambda xs: sum(xs) / len(xs) if xs else float("nan"))
    return df


def best_tree(conn: sqlite3.Connection, run_id: int) -> tuple[str, float]:
    row = conn.execute("SELECT config_json FROM runs WHERE run_id = ?", (run_id,)).fetchone()
    if row is None:
        raise ValueError(f"run {run_id} is not in the database")
    direction = json.loads(row[0]).get("direction", "max")
    order = "ASC" if direction == "min" else "DESC"
    row = conn.execute(f"SELECT tree, fitness FROM individuals WHERE run_id = ? AND fitness IS NOT"
                       f" NULL ORDER BY fitness {order}, generation DESC LIMIT 1", (run_id,)).fetchone()
    if row is None:
        raise ValueError(f"run {run_id} has no evaluated individual")
    return row[0], row[1]
