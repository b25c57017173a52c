"""A database written by evoforage 0.1 (schema 1) opens in this release with every run,
generation and checkpoint intact and resumable; one from a newer schema is refused.

``fixtures/schema_v1.db`` was written by the 0.1 release (commit f3c095d): run 1 a finished
foraging smoke run (3U small, seed 3), run 2 a finished bounty smoke run (seed 2), run 3 a
foraging run (1T medium, population 40, 2 000 steps, 6 generations, seed 5) killed with
SIGKILL after its third generation.
"""

import json
import shutil
import sqlite3
from pathlib import Path

import pytest

from evoforage.cli import main
from evoforage.store.db import RunStore, StoreError

FIXTURE = Path(__file__).parent / "fixtures" / "schema_v1.db"

# the uninterrupted run 3 under 0.1: (generation, best individual, best team, mean team)
FULL_RUN_3 = [(0, 0.0, 0.0, 0.0), (1, 1.0, 3.3333333333333335, 0.8333333333333334),
              (2, 1.0, 3.3333333333333335, 0.8333333333333334),
              (3, 1.0, 3.3333333333333335, 0.8333333333333334), (4, 0.0, 0.0, 0.0),
              (5, 0.0, 0.0, 0.0)]


@pytest.fixture
def v1(tmp_path):
    path = tmp_path / "v1.db"
    shutil.copy(FIXTURE, path)
    return path


def counts(path):
    conn = sqlite3.connect(path)
    return {t: conn.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0]
            for t in ("runs", "generations", "individuals", "evaluations", "checkpoints")}


def test_migration_keeps_everything_and_makes_labels(v1):
    before = counts(v1)
    old = sqlite3.connect(v1)
    old_evals = old.execute("SELECT run_id, generation, eval_idx, seed, members, team_fitness,"
                            " individual_fitness, collected, steps FROM evaluations"
                            " ORDER BY 1, 2, 3").fetchall()
    old_ckpt = old.execute("SELECT run_id, generation, state FROM checkpoints ORDER BY 1").fetchall()
    old.close()
    with RunStore(v1) as store:
        runs = store.runs()
        assert [r["labels"] for r in runs] == [
            {"morphology": "3U", "task": "small", "team_mode": "heterogeneous/individual"},
            {"experiments": "static", "policies": "shared"},
            {"morphology": "1T", "task": "medium", "team_mode": "heterogeneous/individual"}]
        assert runs[1]["config"]["executor"] == {"kind": "serial", "workers": None,
                                                 "scheduler": None}
    assert counts(v1) == before
    new = sqlite3.connect(v1)
    assert new.execute("SELECT value FROM meta WHERE key='schema_version'").fetchone()[0] == "2"
    rows = new.execute("SELECT run_id, generation, eval_idx, seed, members, fitness, team_fitness,"
                       " individual_fitness, metrics_json FROM evaluations ORDER BY 1, 2, 3").fetchall()
    for o, n in zip(old_evals, rows):
        assert o[:5] == n[:5] and n[5] == o[5] and n[7] == o[6]
        metrics = json.loads(n[8])
        if o[0] == 2:  # bounty: no team fitness; its experiment moved into the metrics
            assert n[6] is None and metrics["experiment"] == "static"
        else:
            assert n[6] == o[5] and metrics["collected"] == json.loads(o[7])
        assert metrics["steps"] == o[8]
    assert new.execute("SELECT run_id, generation, state FROM checkpoints ORDER BY 1").fetchall() \
        == old_ckpt


def test_killed_v1_run_resumes_to_the_uninterrupted_result(v1, capsys):
    assert main(["evolve", "--resume", "3", "--db", str(v1), "--quiet", "--executor",
                 "serial", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["generations_done"] == 6
    gens = sqlite3.connect(v1).execute(
        "SELECT generation, best_individual_fitness, best_team_fitness, mean_team_fitness"
        " FROM generations WHERE run_id = 3 ORDER BY generation").fetchall()
    assert gens == FULL_RUN_3


def test_reading_a_v1_database_never_writes_it(v1, capsys):
    before = v1.read_bytes()
    assert main(["report", "--db", str(v1), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["labels"].get("morphology") for r in rows] == ["3U", None, "1T"]
    assert main(["show", "1", "--db", str(v1)]) == 0
    assert v1.read_bytes() == before


def test_newer_schema_is_refused_and_not_written(v1, capsys):
    with RunStore(v1):
        pass
    conn = sqlite3.connect(v1)
    conn.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
    conn.commit()
    conn.close()
    before = v1.read_bytes()
    for readonly in (False, True):
        with pytest.raises(StoreError, match="newer evoforage"):
            RunStore(v1, read_only=readonly)
    assert main(["evolve", "--resume", "3", "--db", str(v1)]) == 2
    assert "schema 99" in capsys.readouterr().err
    assert v1.read_bytes() == before
