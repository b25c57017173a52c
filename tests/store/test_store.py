import sqlite3

import pytest

from evoforage.engine.records import EvaluationRecord, GenerationStats
from evoforage.store.db import RunStore, StoreError


def make_run(store):
    return store.create_run(problem="toy", labels={"size": "tiny"}, config={"direction": "max"},
                            seed=1, generations=3, versions={"numpy": "x"})


def stats(best=1.0):
    return GenerationStats(best, best, best, None, None, 3.0, 3, 1.0, 1, 0, 0)


def test_schema_and_wal(tmp_path):
    path = tmp_path / "r.db"
    with RunStore(path):
        pass
    conn = sqlite3.connect(path)
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert {"runs", "generations", "individuals", "evaluations", "checkpoints"} <= tables
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert conn.execute("SELECT value FROM meta WHERE key='schema_version'").fetchone()[0] == "2"


def test_generation_is_written_atomically(tmp_path):
    store = RunStore(tmp_path / "r.db")
    run_id = make_run(store)
    good = [(0, "t", 1.0, 3, 1, "init", [])]
    store.write_generation(run_id, 0, stats(), good, [], {"generation": 0}, 0.1)
    dup = EvaluationRecord(0, 1, (0,), fitness=1.0)
    with pytest.raises(sqlite3.IntegrityError):  # duplicate key: the whole generation fails
        store.write_generation(run_id, 1, stats(), good, [dup, dup], {"generation": 1}, 0.1)
    # nothing of generation 1 remains, and the checkpoint is still generation 0's
    assert [g["generation"] for g in store.generations(run_id)] == [0]
    assert store.conn.execute("SELECT COUNT(*) FROM individuals WHERE generation = 1").fetchone()[0] == 0
    assert store.checkpoint(run_id) == {"generation": 0}
    assert store.run(run_id)["generations_done"] == 1


def test_evaluation_records_round_trip(tmp_path):
    store = RunStore(tmp_path / "r.db")
    run_id = make_run(store)
    rows = [EvaluationRecord(0, 7, (3, 4), fitness=2.5, team_fitness=2.5,
                             individual_fitness=(1.0, 1.5), metrics={"steps": 10}, attempts=2),
            EvaluationRecord.failure(1, 8, (5,), "boom")]
    store.write_generation(run_id, 0, stats(), [(0, "t", 1.0, 3, 1, "init", [])], rows, {}, 0.0)
    best = store.best_evaluation(run_id, "team_fitness")
    assert best["members"] == [3, 4] and best["seed"] == 7 and best["metrics"] == {"steps": 10}
    assert best["attempts"] == 2
    failed = store.conn.execute("SELECT failed, attempts, error FROM evaluations WHERE "
                                "eval_idx = 1").fetchone()
    assert tuple(failed) == (1, 2, "boom")
    assert store.run(run_id)["labels"] == {"size": "tiny"}


def test_nan_fitness_is_stored_as_null(tmp_path):
    store = RunStore(tmp_path / "r.db")
    run_id = make_run(store)
    store.write_generation(run_id, 0, stats(float("nan")),
                           [(0, "t", float("nan"), 1, 0, "init", [])], [], {}, 0.0)
    row = store.conn.execute("SELECT fitness FROM individuals").fetchone()
    assert row[0] is None
    assert store.best_individual(run_id) is None


def test_read_only_store_refuses_missing_db(tmp_path):
    with pytest.raises(StoreError):
        RunStore(tmp_path / "nope.db", read_only=True)


def test_unknown_run_is_a_clear_error(tmp_path):
    store = RunStore(tmp_path / "r.db")
    with pytest.raises(StoreError, match="run 9"):
        store.run(9)


def test_read_only_store_cannot_write(tmp_path):
    with RunStore(tmp_path / "r.db") as store:
        make_run(store)
    with RunStore(tmp_path / "r.db", read_only=True) as store:
        with pytest.raises(StoreError, match="read-only"):
            make_run(store)
