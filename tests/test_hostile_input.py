"""Bad input and damaged databases: one line on stderr, exit 2, no traceback, nothing written.

Table-driven: each case is an input (a file, a flag, or a damage done to a good database)
and the fragment its one-line error must contain; for database cases the file's bytes are
compared before and after the command.
"""

import json
import os
import shutil
import sqlite3

import pytest

from evoforage.cli import main


def run(argv, capsys):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's refusals
        code = exc.code
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err


# ------------------------------------------------------------------ configuration and flags
def _bomb(path):
    lines, prev = ["a: &a [x, x, x, x, x, x, x, x, x]"], "a"
    for name in "bcdefghi":
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
        prev = name
    path.write_text("\n".join(lines) + "\n")


CONFIG_CASES = {
    "binary file": (lambda p: p.write_bytes(os.urandom(4096) + b"\0"), "not a text file"),
    "not UTF-8": (lambda p: p.write_bytes(b"morphology: 3U\nseed: \xff\xfe\n"), "2: not UTF-8"),
    "alias bomb": (_bomb, "too large once its aliases are expanded"),
    "deep nesting": (lambda p: p.write_text("[" * 10_000 + "]" * 10_000), "nests deeper"),
    "huge file": (lambda p: p.write_text("# " + "x" * (2 << 20)), "larger than the 1024 KiB"),
    "negative seed": (lambda p: p.write_text("morphology: 3U\nseed: -1\n"), ":2: seed"),
    "seed past 2**63": (lambda p: p.write_text(f"morphology: 3U\nseed: {2**64}\n"), ":2: seed"),
    "generations past the limit": (lambda p: p.write_text("morphology: 3U\ngp: {generations: "
                                                          "1000000000000}\n"), "gp.generations"),
    "depth past the limit": (lambda p: p.write_text("morphology: 3U\ngp: {max_depth: 1000}\n"),
                             "gp.max_depth"),
    "episodes past the limit": (lambda p: p.write_text("morphology: 3U\nteams: {episodes: "
                                                       "1000000000}\n"), "teams.episodes"),
    "workers past the limit": (lambda p: p.write_text("morphology: 3U\nexecutor: {workers: "
                                                      "100000000}\n"), "executor.workers"),
}


TASK_CASES = {
    "an infinite time step": ("physics: {dt: .inf}\n", "physics.dt: Input should be a finite"),
    "a time step of 1e9 s": ("physics: {dt: 1.0e9}\n", "physics.dt"),
    "infinite gravity": ("physics: {gravity: .inf}\n", "physics.gravity"),
    "an infinite arena": ("arena_size: [.inf, 20]\n", "arena_size"),
    "a 1e12 m arena": ("arena_size: [1.0e12, 20]\n", "between 1 and 1000 m"),
    "an infinite resource": ("resource_types: {small: {side: .inf, mass: 1, robots_needed: 1,"
                             " value: 1}}\n", "resource_types.small.side"),
    "a 50 m robot": ("physics: {robot_radius: 50}\n", "physics.robot_radius"),
    "5 000 resources": ("resources: {small: 5000}\n", "cannot be laid out"),
    "100 000 robots": ("robots: 100000\n", "robots: Input should be less than or equal to 10000"),
    "1e12 steps": ("steps: 1000000000000\n", "steps"),
    "1e9 solver iterations": ("physics: {iterations: 1000000000}\n", "physics.iterations"),
    "an empty task file": ("", "the task file is empty"),
}


@pytest.mark.parametrize("case", TASK_CASES, ids=list(TASK_CASES))
def test_bad_task_file(case, tmp_path, capsys):
    text, fragment = TASK_CASES[case]
    task = tmp_path / "task.yaml"
    task.write_text(text)
    db = tmp_path / "r.db"
    for argv in (["evolve", "3U", "--task", task, "--db", db, "--quiet"],
                 ["simulate", "3U", "--task", task]):
        code, err = run(argv, capsys)
        assert code == 2 and fragment in err and "task.yaml" in err, err
    assert not db.exists()


def test_a_morphology_that_cannot_forage_is_refused(tmp_path, capsys):
    none = tmp_path / "none.yaml"
    none.write_text("sensors: []\n")
    blind = tmp_path / "blind.yaml"
    blind.write_text("sensors:\n  - {type: ultrasonic, bearing: 0}\n  - {type: target_area}\n")
    code, err = run(["evolve", none, "--db", tmp_path / "r.db"], capsys)
    assert code == 2 and "none.yaml:1: sensors" in err
    code, err = run(["evolve", blind, "--db", tmp_path / "r.db"], capsys)
    assert code == 2 and "no pickup sensor" in err
    assert not (tmp_path / "r.db").exists()


def test_names_are_case_insensitive_and_unknown_ones_list_the_shipped(capsys):
    assert run(["simulate", "3u", "--task", "SMALL", "--steps", "5", "--json"], capsys)[0] == 0
    code, err = run(["simulate", "3X"], capsys)
    assert code == 2 and "the shipped ones are 1T, 1U, 3T, 3U" in err
    code, err = run(["simulate", "3U", "--task", "huge"], capsys)
    assert code == 2 and "the built-in tasks are small, medium, large" in err


@pytest.mark.parametrize("case", CONFIG_CASES, ids=list(CONFIG_CASES))
def test_bad_experiment_file(case, tmp_path, capsys):
    make, fragment = CONFIG_CASES[case]
    path = tmp_path / "x.yaml"
    make(path)
    db = tmp_path / "r.db"
    code, err = run(["evolve", "--config", path, "--db", db, "--quiet"], capsys)
    assert code == 2 and fragment in err, err
    assert len(err.strip().splitlines()) == 1
    assert not db.exists()


FLAG_CASES = {
    "negative --seed": (["evolve", "3U", "--seed", "-1"], "--seed"),
    "--seed past 2**63": (["evolve", "3U", "--seed", str(2**63)], "--seed"),
    "simulate --seed -5": (["simulate", "3U", "--seed", "-5"], "--seed"),
    "unknown problem": (["evolve", "--problem", "nope"], "unknown problem 'nope'"),
    "--db is a directory": (["evolve", "3U", "--preset", "smoke", "--db", "{tmp}"],
                            "is a directory"),
    "--db under a file": (["evolve", "3U", "--preset", "smoke", "--db", "{tmp}/f/x.db"],
                          "is a file, not a directory"),
    "--db unwritable": (["evolve", "3U", "--preset", "smoke", "--db", "/proc/x.db"],
                        "/proc/x.db"),
    "--resume of a missing database": (["evolve", "--resume", "1", "--db", "{tmp}/none.db"],
                                       "no run database"),
    "report of a missing database": (["report", "--db", "{tmp}/none.db"], "no run database"),
    "simulate --controller bogus": (["simulate", "3U", "--controller", "bogus"],
                                    "unknown controller 'bogus'"),
    "--render x.txt": (["simulate", "3U", "--steps", "5", "--render", "{tmp}/x.txt"],
                       "give a .png"),
    "bounty run --steps 1e12": (["bounty", "run", "--method", "simple", "--steps",
                                 "1000000000000"], "between 1 and 10000000"),
    "bounty evolve --steps 0": (["bounty", "evolve", "--steps", "0"], "--steps"),
    "--scheduler without dask": (["evolve", "3U", "--scheduler", "tcp://127.0.0.1:1"],
                                 "needs the dask executor"),
}


@pytest.mark.parametrize("case", FLAG_CASES, ids=list(FLAG_CASES))
def test_bad_flag(case, tmp_path, capsys):
    argv, fragment = FLAG_CASES[case]
    (tmp_path / "f").write_text("a file, not a directory")
    code, err = run([a.replace("{tmp}", str(tmp_path)) for a in argv], capsys)
    assert code == 2 and fragment in err, err
    assert len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "none.db").exists()


# ------------------------------------------------------------------ damaged databases
@pytest.fixture(scope="module")
def good_db(tmp_path_factory):
    db = tmp_path_factory.mktemp("good") / "runs.db"
    assert main(["evolve", "3U", "--task", "small", "--preset", "smoke", "--executor", "serial",
                 "--db", str(db), "--quiet"]) == 0
    assert main(["bounty", "evolve", "--preset", "smoke", "--executor", "serial", "--db",
                 str(db), "--quiet"]) == 0
    return db


def sql(*statements):
    def damage(path):
        conn = sqlite3.connect(path)
        for s in statements:
            conn.execute(s)
        conn.commit()
        conn.close()
    return damage


def bytes_at(offset, data):
    def damage(path):
        with open(path, "r+b") as fh:
            fh.seek(offset)
            fh.write(data)
    return damage


def checkpoint(edit):
    def damage(path):
        conn = sqlite3.connect(path)
        state = json.loads(conn.execute("SELECT state FROM checkpoints WHERE run_id = 1").fetchone()[0])
        conn.execute("UPDATE checkpoints SET state = ? WHERE run_id = 1", (edit(state),))
        conn.execute("UPDATE runs SET status = 'interrupted', generations_planned = 5 WHERE "
                     "run_id = 1")
        conn.commit()
        conn.close()
    return damage


def _set_tree(tree):
    return lambda s: (s["population"][0]["trees"].__setitem__(0, tree), json.dumps(s))[1]


DEEP = "IF_WheelDrive(" * 5000
INTERRUPT = "UPDATE runs SET status = 'interrupted' WHERE run_id = 1"

DB_CASES = {
    "a text file": (lambda p: p.write_text("hello\n" * 500), ["report"],
                    "not an evoforage run database"),
    "a text file, written to": (lambda p: p.write_text("hello\n" * 500),
                                ["evolve", "3U", "--preset", "smoke"], "not an evoforage run"),
    "a foreign database": (sql("DROP TABLE runs", "DROP TABLE meta"), ["report"],
                           "not an evoforage run database"),
    "a bad header": (bytes_at(0, b"garbage-garbage!"), ["report"],
                     "not an evoforage run database"),
    "garbage pages": (bytes_at(4096, os.urandom(4096 * 6)), ["report"], "corrupt"),
    "a truncated file": (lambda p: p.write_bytes(p.read_bytes()[:20_000]), ["report"],
                         "corrupt"),
    "a zero-byte file resumed": (lambda p: p.write_bytes(b""), ["evolve", "--resume", "1"],
                                 "the file is empty"),
    "a tree that does not parse (show)": (sql("UPDATE individuals SET tree = 'Bogus(' WHERE run_id = 1"),
                                          ["show", "1"], "run 1: table individuals"),
    "a tree that does not parse (replay)": (sql("UPDATE individuals SET tree = 'Bogus(' WHERE run_id = 1"),
                                            ["simulate", "--controller", "run:1"], "does not parse"),
    "a tree that does not parse (plot)": (sql("UPDATE individuals SET tree = 'Bogus(' WHERE run_id = 1"),
                                          ["plot", "tree", "--run", "1", "-o", "{tmp}/t.png"],
                                          "does not parse"),
    "a tree 5 000 deep": (sql(f"UPDATE individuals SET tree = '{DEEP}' WHERE run_id = 1"),
                          ["show", "1"], "nests 5000 deep"),
    "10 MB of blanks": (sql("UPDATE individuals SET tree = 'SpotTurnLeft' || "
                            "printf('%10000000s', '') WHERE run_id = 1"),
                        ["show", "1"], "longer than the"),
    "a tree beyond the depth limit": (sql("UPDATE runs SET config_json = json_set(config_json, "
                                          "'$.gp.max_depth', 2, '$.gp.init_max_depth', 2, "
                                          "'$.gp.init_min_depth', 1, '$.gp.mutation_depth', 2)"
                                          " WHERE run_id = 1"),
                                      ["show", "1"], "beyond the run's depth limit 2"),
    "members out of range": (sql("UPDATE evaluations SET members = '[999]' WHERE run_id = 1"),
                             ["simulate", "--controller", "run:1"], "are not individuals"),
    "a checkpoint that is not JSON": (checkpoint(lambda s: "{not json"),
                                      ["evolve", "--resume", "1"], "table checkpoints"),
    "a checkpoint without its keys": (checkpoint(lambda s: json.dumps({"generation": 2})),
                                      ["evolve", "--resume", "1"], "cannot be restored"),
    "a wrong generator state": (checkpoint(lambda s: json.dumps({**s, "rng": {"state": 1}})),
                                ["evolve", "--resume", "1"], "cannot be restored"),
    "a checkpoint tree that does not parse": (checkpoint(_set_tree("Bogus(")),
                                              ["evolve", "--resume", "1"], "cannot be restored"),
    "a checkpoint tree 5 000 deep": (checkpoint(_set_tree(DEEP)), ["evolve", "--resume", "1"],
                                     "nests 5000 deep"),
    "no checkpoints table": (sql(INTERRUPT, "DROP TABLE checkpoints"),
                             ["evolve", "--resume", "1"], "table checkpoints is missing"),
    "a config that does not validate": (sql(INTERRUPT, "UPDATE runs SET config_json = "
                                            "'{\"gp\": 3}' WHERE run_id = 1"),
                                        ["evolve", "--resume", "1"], "run 1: table runs"),
    "a newer schema": (sql("UPDATE meta SET value = '7' WHERE key = 'schema_version'"),
                       ["report"], "newer evoforage (schema 7"),
}


@pytest.mark.parametrize("case", DB_CASES, ids=list(DB_CASES))
def test_damaged_database(case, good_db, tmp_path, capsys):
    damage, argv, fragment = DB_CASES[case]
    db = tmp_path / "runs.db"
    shutil.copy(good_db, db)
    damage(db)
    before = db.read_bytes()
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv] + ["--db", db]
    if argv[0] == "evolve":
        argv += ["--quiet"]
    code, err = run(argv, capsys)
    assert code == 2 and fragment in err, err
    assert len(err.strip().splitlines()) == 1, err
    assert db.read_bytes() == before
    assert not (tmp_path / "t.png").exists()


def test_one_damaged_run_does_not_hide_the_others(good_db, tmp_path, capsys):
    db = tmp_path / "runs.db"
    shutil.copy(good_db, db)
    sql("UPDATE runs SET config_json = '{broken' WHERE run_id = 1")(db)
    before = db.read_bytes()
    code = main(["report", "--db", str(db), "--json"])
    captured = capsys.readouterr()
    assert code == 0 and "run 1: table runs" in captured.err
    assert [r["run_id"] for r in json.loads(captured.out)] == [2]
    assert db.read_bytes() == before


def test_a_non_numeric_fitness_is_named_and_the_rest_reported(good_db, tmp_path, capsys):
    db = tmp_path / "runs.db"
    shutil.copy(good_db, db)
    sql("UPDATE generations SET best_individual_fitness = 'lots' WHERE run_id = 2")(db)
    code = main(["report", "--db", str(db), "--json"])
    captured = capsys.readouterr()
    assert code == 0 and "run 2: table generations: best_individual_fitness is not a number" \
        in captured.err
    assert [r["run_id"] for r in json.loads(captured.out)] == [1]


def test_reports_read_a_database_on_a_read_only_share(good_db, tmp_path, capsys):
    share = tmp_path / "share"
    share.mkdir()
    shutil.copy(good_db, share / "runs.db")
    os.chmod(share / "runs.db", 0o444)
    os.chmod(share, 0o555)
    try:
        for argv in (["report", "--json"], ["show", "1"], ["replay", "2", "--json"]):
            code = main(argv + ["--db", str(share / "runs.db")])
            assert code == 0, capsys.readouterr().err
        assert sorted(os.listdir(share)) == ["runs.db"]
    finally:
        os.chmod(share, 0o755)


def test_unknown_run_in_a_plot_is_an_error(good_db, tmp_path, capsys):
    code, err = run(["plot", "fitness", "--run", "999", "--db", good_db, "-o",
                     tmp_path / "f.png"], capsys)
    assert code == 2 and "run 999 is not in" in err
    assert not (tmp_path / "f.png").exists()


def test_a_picture_that_cannot_be_written_is_one_line(good_db, tmp_path, capsys):
    taken = tmp_path / "f.png"
    taken.mkdir()  # a directory where the picture should go
    code, err = run(["plot", "fitness", "--db", good_db, "-o", taken], capsys)
    assert code == 2 and err.count("\n") == 1 and f"error: {taken}: Is a directory" in err
