"""``evoforage sharing study`` against a hostile run database: a checkpoint row that names a
state file outside ``<db>.states/`` (a relative escape, an absolute path, a symbolic link), a
checkpoint step the run cannot have, a state file of other runs with its hash updated, a tampered
configuration, and empty lists of types, visions or tasks. Each is one line on stderr and exit 2,
and no file outside the states directory is read, changed or deleted."""

from __future__ import annotations

import json
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("jax")

from evoforage.cli import main  # noqa: E402

pytestmark = pytest.mark.slow  # more than a few seconds a test (see pyproject.toml)

ARGS = ["sharing", "study", "--types", "PS-PS", "--vision", "3x1", "--tasks", "2", "--runs", "2",
        "--steps", "2000", "--chunk", "1000", "--heatmap-steps", "0", "--workers", "1", "--quiet"]


def _one_chunk(db: Path, seed: int = 1) -> None:
    """The first 1 000-step chunk of the study of ARGS (with ``seed``), recorded as the study
    records it, in this process: a study stopped after its first checkpoint."""
    from evoforage.problems.sharing import study
    from evoforage.store.db import RunStore

    plan = study.StudyPlan(types=("PS-PS",), visions=((3, 1),), tasks=(2,), runs=2, steps=2000,
                           chunk=1000, heatmap_steps=0, workers=1, seed=seed)
    store = RunStore(str(db))
    try:
        (group,) = study.plan_groups(store, plan)[0]
        result = study.advance({"config": group.config, "seeds": group.seeds, "name": group.name,
                                "run_ids": group.run_ids, "step": 0, "n_steps": 1000,
                                "total_steps": 2000, "file": None,
                                "states": str(study._states_dir(store.path)), "heatmap_steps": 0})
        study._record_chunk(store, group, result)
    finally:
        store.close()


@pytest.fixture(scope="module")
def stopped(tmp_path_factory):
    """A database whose two runs stopped after their first chunk, and its states directory."""
    db = tmp_path_factory.mktemp("stopped") / "s.db"
    _one_chunk(db)
    return db


@pytest.fixture
def copy(stopped, tmp_path):
    db = tmp_path / "study" / "s.db"
    db.parent.mkdir()
    shutil.copy(stopped, db)
    shutil.copytree(stopped.with_name("s.db.states"), db.with_name("s.db.states"))
    return db


def checkpoints(db) -> list[dict]:
    return [json.loads(s) for (s,) in sqlite3.connect(db).execute(
        "SELECT state FROM checkpoints ORDER BY run_id")]


def set_checkpoints(db, **changes) -> None:
    with sqlite3.connect(db) as conn:
        for run_id, state in conn.execute("SELECT run_id, state FROM checkpoints").fetchall():
            conn.execute("UPDATE checkpoints SET state = ? WHERE run_id = ?",
                         (json.dumps({**json.loads(state), **changes}), run_id))


def rows(db) -> list:
    conn = sqlite3.connect(db)
    return [conn.execute(f"SELECT * FROM {t} ORDER BY 1").fetchall()
            for t in ("runs", "generations", "evaluations", "checkpoints")]


def refused(argv, capsys) -> str:
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exit_:
        code = exit_.code
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert err.count("\n") == 0 and "Traceback" not in err, err
    return err


def test_the_stopped_study_resumes(copy, capsys):
    assert main([*ARGS, "--db", str(copy)]) == 0  # the fixture is a healthy stopped study
    assert "(0 already done)" in capsys.readouterr().out


def _victim(tmp_path, copy) -> tuple[Path, bytes]:
    """Another study's state file: a copy of this one's (so it would load), outside."""
    (name,) = {c["file"] for c in checkpoints(copy)}
    victim = tmp_path / "other" / "victim.npz"
    victim.parent.mkdir()
    shutil.copy(copy.with_name("s.db.states") / name, victim)
    return victim, victim.read_bytes()


@pytest.mark.parametrize("where", ["relative", "absolute", "symlink"])
def test_a_state_path_outside_the_states_directory_is_refused_and_never_touched(
        copy, tmp_path, capsys, where):
    from evoforage.problems.sharing.study import _sha256

    victim, content = _victim(tmp_path, copy)
    states = copy.with_name("s.db.states")
    if where == "relative":
        name = "../../other/victim.npz"
    elif where == "absolute":
        name = str(victim)
    else:  # a link inside the directory that leads out of it
        (states / "link.npz").symlink_to(victim)
        name = "link.npz"
    set_checkpoints(copy, file=name, sha256=_sha256(victim))
    before = rows(copy)
    err = refused([*ARGS, "--db", str(copy)], capsys)
    assert f"names the state file {name!r}, which is not in" in err
    assert victim.read_bytes() == content  # still there, unchanged
    assert rows(copy) == before  # nothing written: no new runs, no status changed


def test_a_checkpoint_step_the_run_cannot_have_is_named(copy, capsys):
    set_checkpoints(copy, step=999_999)
    before = rows(copy)
    err = refused([*ARGS, "--db", str(copy)], capsys)
    assert "step 999999, chunk 1, slot" in err and "is not a checkpoint of a 2000-step run" in err
    assert rows(copy) == before


def test_a_checkpoint_step_other_than_the_state_files_is_refused(copy, capsys):
    set_checkpoints(copy, step=1500)  # a step the run could have, not the one in its state
    err = refused([*ARGS, "--db", str(copy)], capsys)
    assert "holds runs at steps [1000, 1000], but runs 1..2 are checkpointed at step 1500" in err


def test_a_state_file_of_other_runs_with_its_hash_updated_is_refused(copy, tmp_path, capsys):
    from evoforage.problems.sharing.study import _sha256

    # the same study stopped with other seeds: its runs 3 and 4 and their file, put in the place
    # of runs 1 and 2's under their name, the hash in the rows updated to match
    other = tmp_path / "other.db"
    _one_chunk(other, seed=7)
    (theirs,) = {c["file"] for c in checkpoints(other)}
    (ours,) = {c["file"] for c in checkpoints(copy)}
    states = copy.with_name("s.db.states")
    shutil.copy(other.with_name("other.db.states") / theirs, states / ours)
    set_checkpoints(copy, sha256=_sha256(states / ours))
    err = refused([*ARGS, "--db", str(copy)], capsys)
    # the other database numbered its runs 1 and 2 too: their seeds tell them apart
    assert "belongs to runs [1, 2] (seeds [7, 8])" in err and "not to runs 1..2 (seeds [1, 2])" in err


def test_a_state_file_of_another_configuration_is_refused(copy, capsys):
    from evoforage.problems.sharing.study import OWNER_CONFIG, OWNER_RUNS, _sha256

    (name,) = {c["file"] for c in checkpoints(copy)}
    path = copy.with_name("s.db.states") / name
    with np.load(path) as saved:
        arrays = {k: saved[k] for k in saved.files}
    arrays[OWNER_RUNS] = np.array([5, 6])
    np.savez(path.with_suffix(""), **arrays)  # numpy adds the suffix back
    set_checkpoints(copy, sha256=_sha256(path))
    err = refused([*ARGS, "--db", str(copy)], capsys)
    assert "belongs to runs [5, 6]" in err and "not to runs 1..2" in err
    assert OWNER_CONFIG in arrays


@pytest.mark.parametrize("damage, named", [
    ("json_set(config_json, '$.steps', 250)", "--steps: must be a multiple of the curves' stride"),
    ("json_set(config_json, '$.run.agent_type', 'PS-XX')", "--types: 'PS-XX' is not one of"),
    ("json_set(config_json, '$.run.agent.batch_size', 999)", "--batch-size: must be an integer in 1..50"),
    ("json_set(config_json, '$.run.window', 4)", "run.window is 4, the study's would be 200"),
    ("json_set(config_json, '$.run.world.window', 4)", "--vision: 4x1 is not one of"),
    ("json_set(config_json, '$.run.agent.gamma', 0.5)", "run.agent.gamma is 0.5, the study's would be 0.9"),
    ("json_remove(config_json, '$.run.world')", "KeyError: 'world'"),
    ("json_set(config_json, '$.index', 'x')", "index 'x'"),
])
def test_a_tampered_configuration_is_named_and_no_runs_start_beside_it(copy, capsys, damage, named):
    with sqlite3.connect(copy) as conn:
        conn.execute(f"UPDATE runs SET config_json = {damage} WHERE run_id = 2")
    before = rows(copy)
    err = refused([*ARGS, "--db", str(copy)], capsys)
    assert err.startswith("error: run 2: its recorded configuration is not one the study makes")
    assert named in err, err
    assert rows(copy) == before


@pytest.mark.parametrize("flag, name", [("--types", "--types"), ("--vision", "--visions"),
                                        ("--tasks", "--tasks")])
def test_an_empty_list_is_refused_not_read_as_the_whole_grid(tmp_path, capsys, flag, name):
    db = tmp_path / "e.db"
    argv = [a for a in ARGS]
    argv[argv.index(flag) + 1] = ""
    err = refused([*argv, "--db", str(db)], capsys)
    assert f"{name}: needs one or more distinct values" in err
    assert not db.exists()


@pytest.fixture(scope="module")
def finished(stopped, tmp_path_factory):
    """The stopped study run to its end, in a directory of its own."""
    db = tmp_path_factory.mktemp("finished") / "f.db"
    shutil.copy(stopped, db)
    shutil.copytree(stopped.with_name("s.db.states"), db.with_name("f.db.states"))
    assert main([*ARGS, "--db", str(db)]) == 0
    return db


def test_table_and_plot_read_a_database_on_a_read_only_share(finished, tmp_path, capsys):
    import os

    share = finished.parent
    listing = sorted(p.name for p in share.iterdir())
    content = finished.read_bytes()
    os.chmod(share, 0o555)  # as a read-only mount says (root may still write: the mode bits count)
    try:
        capsys.readouterr()
        assert main(["sharing", "table", "--db", str(finished), "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["rows"][0]["runs"] == 2
        assert main(["sharing", "plot", "curves", "--db", str(finished), "--out",
                     str(tmp_path / "c.png")]) == 0
        assert (tmp_path / "c.png").stat().st_size > 0
        assert sorted(p.name for p in share.iterdir()) == listing  # no -shm, no -wal made there
        assert finished.read_bytes() == content
    finally:
        os.chmod(share, 0o755)


def test_plot_settings_takes_a_second_study_and_refuses_the_same_one(finished, tmp_path, capsys):
    out = str(tmp_path / "s.png")
    for argv, message in (
            (["settings", "--db", str(finished), "-o", out], "--against"),
            (["curves", "--db", str(finished), "--against", str(finished), "-o", out],
             "--against"),
            (["settings", "--db", str(finished), "--against", str(finished), "-o", out],
             "same setting"),
            (["settings", "--db", str(finished), "--against", str(tmp_path / "none.db"), "-o",
              out], "no run database"),
            (["settings", "--db", str(tmp_path / "none.db"), "--against", str(finished), "-o",
              str(finished)], "--output")):
        capsys.readouterr()
        assert main(["sharing", "plot", *argv]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "s.png").exists()


@pytest.mark.parametrize("argv, message", [
    (["sharing", "study", "--workers", "100000"], "--workers: must be between 1 and"),
    (["bench", "--problem", "sharing", "--workers", "100000"], "--workers: must be between 1 and"),
    (["bench", "--problem", "sharing", "--gp", "--workers", "1"], "--workers: does not apply to --gp"),
])
def test_workers_are_bounded_by_the_machines_cores(tmp_path, capsys, argv, message):
    import os

    err = refused([*argv, *(["--db", str(tmp_path / "w.db")] if argv[0] == "sharing" else [])],
                  capsys)
    assert message in err
    if "100000" in argv:
        cores = len(os.sched_getaffinity(0))
        assert f"between 1 and {cores} (this machine's {cores} cores" in err
    assert not (tmp_path / "w.db").exists()


def test_bench_lists_and_takes_workers(capsys):
    with pytest.raises(SystemExit):
        main(["bench", "--problem", "sharing", "--help"])
    assert "--workers" in capsys.readouterr().out
