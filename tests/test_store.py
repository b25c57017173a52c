import sqlite3

import pytest

from evoforage.store.db import RunStore, StoreError


def make_run(store):
    return store.create_run(problem="toy", config={"direction": "max"}, seed=1, generations=3,
                            versions={"numpy": "x"})


def test_schema_and_wal(tmp_path):
    path = tmp_path / "r.db"
    with RunStore(path):
        pass
    conn = sqlite3.connect(path)
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert {"runs", "generations", "individuals", "evaluations", "checkpoints"} <= tables
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_generation_is_written_atomically(tmp_path):
    store = RunStore(tmp_path / "r.db")
    run_id = make_run(store)
    summary = {"best_individual_fitness": 1.0}
    good = [(0, "t", 1.0, 3, 1, "init", [])]
    store.write_generation(run_id, 0, summary, good, [], {"generation": 0}, 0.1)
    bad_evals = [(0, 1, [0], 1.0, [1.0], {}, {}, 10, False, None),
                 (0, 1, [0], 1.0, [1.0], {}, {}, 10, False, None)]  # duplicate key: fails
    with pytest.raises(sqlite3.IntegrityError):
        store.write_generation(run_id, 1, summary, good, bad_evals, {"generation": 1}, 0.1)
    # nothing of generation 1 remains, and the checkpoint is still generation 0's
    assert [g["generation"] for g in store.generations(run_id)] == [0]
    assert store.conn.execute("SELECT COUNT(*) FROM individuals WHERE generation = 1").fetchone()[0] == 0
    assert store.checkpoint(run_id) == {"generation": 0}
    assert store.run(run_id)["generations_done"] == 1


def test_nan_fitness_is_stored_as_null(tmp_path):
    store = RunStore(tmp_path / "r.db")
    run_id = make_run(store)
    store.write_generation(run_id, 0, {"best_individual_fitness": float("nan")},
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
