"""Reading a run database into pandas frames (read-only), for plots and notebooks.

Usage::

    from evoforage.analysis.data import open_db, generations, evaluations
    conn = open_db("runs/evoforage.db")
    gens = generations(conn)            # one row per run x generation, with run columns
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pandas as pd

RUN_COLUMNS = ["run_id", "problem", "morphology", "task", "team_composition", "selection_level",
               "seed", "preset", "status", "generations_done"]


def open_db(path: str | Path) -> sqlite3.Connection:
    """Open a run database read-only (a running evolution may keep writing to it)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no run database at {path}")
    return sqlite3.connect(f"file:{path}?mode=ro", uri=True)


def runs(conn: sqlite3.Connection, run_ids: list[int] | None = None) -> pd.DataFrame:
    df = pd.read_sql(f"SELECT {', '.join(RUN_COLUMNS)} FROM runs ORDER BY run_id", conn)
    if run_ids:
        df = df[df.run_id.isin(run_ids)]
    df["configuration"] = (df.morphology.fillna("") + " / " + df.task.fillna("") + " / "
                           + df.team_composition.fillna("") + "-" + df.selection_level.fillna(""))
    return df


def generations(conn: sqlite3.Connection, run_ids: list[int] | None = None) -> pd.DataFrame:
    df = pd.read_sql("SELECT * FROM generations ORDER BY run_id, generation", conn)
    return df.merge(runs(conn, run_ids), on="run_id")


def evaluations(conn: sqlite3.Connection, run_ids: list[int] | None = None) -> pd.DataFrame:
    """One row per evaluated team, with the max and mean individual fitness of its robots."""
    df = pd.read_sql("SELECT run_id, generation, eval_idx, team_fitness, individual_fitness,"
                     " steps FROM evaluations WHERE failed = 0", conn)
    df = df.merge(runs(conn, run_ids), on="run_id")
    indiv = df.individual_fitness.map(json.loads)
    df["max_individual_fitness"] = indiv.map(max)
    df["mean_individual_fitness"] = indiv.map(lambda xs: sum(xs) / len(xs))
    return df


def best_tree(conn: sqlite3.Connection, run_id: int) -> tuple[str, float]:
    direction = json.loads(conn.execute("SELECT config_json FROM runs WHERE run_id = ?",
                                        (run_id,)).fetchone()[0]).get("direction", "max")
    order = "ASC" if direction == "min" else "DESC"
    row = conn.execute(f"SELECT tree, fitness FROM individuals WHERE run_id = ? AND fitness IS NOT"
                       f" NULL ORDER BY fitness {order}, generation DESC LIMIT 1", (run_id,)).fetchone()
    if row is None:
        raise ValueError(f"run {run_id} has no evaluated individual")
    return row[0], row[1]


def study_table(conn: sqlite3.Connection, run_ids: list[int] | None = None) -> pd.DataFrame:
    """The document's Figure 11 / 12 as a table: per morphology x task, the maximum team (and
    individual) fitness at the last generation, mean and std over seeds."""
    gens = generations(conn, run_ids)
    gens = gens[gens.problem == "foraging"]
    if gens.empty:
        return pd.DataFrame()
    last = gens.loc[gens.groupby("run_id").generation.idxmax()]
    table = last.groupby(["morphology", "task"]).agg(
        team_mean=("best_team_fitness", "mean"), team_std=("best_team_fitness", "std"),
        individual_mean=("best_individual_fitness", "mean"),
        individual_std=("best_individual_fitness", "std"), runs=("run_id", "count"))
    return table.reset_index()
