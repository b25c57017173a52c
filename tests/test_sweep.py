import json
import sqlite3

import pytest

from evoforage.cli import main


def write_study(tmp_path):
    path = tmp_path / "study.yaml"
    path.write_text("name: tiny\nmorphologies: [1U, 3U]\ntasks: [small]\nseeds: 2\n"
                    "preset: smoke\ngp: {generations: 2}\nexecutor: {kind: serial}\n")
    return path


def test_sweep_runs_the_grid_then_skips_and_resumes(tmp_path, capsys):
    study, db = write_study(tmp_path), tmp_path / "s.db"
    assert main(["sweep", str(study), "--db", str(db), "--quiet", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["runs"]) == 4 and {r["morphology"] for r in out["table"]} == {"1U", "3U"}
    conn = sqlite3.connect(db)
    assert conn.execute("SELECT COUNT(*) FROM runs WHERE status='finished'").fetchone()[0] == 4
    conn.execute("UPDATE runs SET status='interrupted' WHERE run_id=3")
    conn.commit()
    assert main(["sweep", str(study), "--db", str(db), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert err.count("skipped") == 3 and "resuming run 3" in err
    assert conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 4
    assert conn.execute("SELECT status FROM runs WHERE run_id=3").fetchone()[0] == "finished"
    assert main(["foraging", "table", "--db", str(db), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {(r["morphology"], r["task"], r["runs"]) for r in rows} == {("1U", "small", 2), ("3U", "small", 2)}
    # the sweep prints the study table in the same order as `foraging table`
    assert main(["sweep", str(study), "--db", str(db), "--quiet", "--json"]) == 0
    assert [(r["morphology"], r["task"]) for r in json.loads(capsys.readouterr().out)["table"]] \
        == [(r["morphology"], r["task"]) for r in rows]


def test_bad_study_file_exits_2(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("morphologies: [1U]\ntasks: [small]\nteam_modes: [mixed]\n")
    assert main(["sweep", str(path), "--db", str(tmp_path / "s.db")]) == 2
    assert "bad.yaml:3: team_modes" in capsys.readouterr().err
    assert not (tmp_path / "s.db").exists()


def test_a_bounty_study_sweeps_its_labels(tmp_path, capsys):
    path = tmp_path / "b.yaml"
    path.write_text("problem: bounty\nname: b\npreset: smoke\nseeds: 2\n"
                    "grid:\n  experiments: [static, 'static,unreliable']\n"
                    "settings:\n  executor: {kind: serial}\n  gp: {generations: 1}\n")
    db = tmp_path / "b.db"
    assert main(["sweep", str(path), "--db", str(db), "--quiet", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [(r["experiments"], r["runs"]) for r in out["table"]] == [("static", 2),
                                                                     ("static,unreliable", 2)]
    assert all(r["mean"] > 0 for r in out["table"])
    labels = [json.loads(r[0]) for r in sqlite3.connect(db).execute(
        "SELECT labels_json FROM runs ORDER BY run_id")]
    assert [lab["experiments"] for lab in labels] == ["static"] * 2 + ["static,unreliable"] * 2


def test_study_seeds_and_presets_are_checked(tmp_path, capsys):
    for text, fragment in (("seeds: 0\n", "seeds: must be between 1 and 10000"),
                           ("seeds: []\n", "seeds: the list of seeds is empty"),
                           ("seeds: [1, 1]\n", "seeds: the list of seeds has duplicates"),
                           ("seeds: 1000000\n", "seeds: must be between 1 and 10000"),
                           ("preset: turbo\n", "preset")):
        path = tmp_path / "s.yaml"
        path.write_text("morphologies: [1U]\ntasks: [small]\n" + text)
        assert main(["sweep", str(path), "--db", str(tmp_path / "s.db")]) == 2
        err = capsys.readouterr().err
        assert fragment in err and "Traceback" not in err, err
    assert not (tmp_path / "s.db").exists()


@pytest.mark.slow
def test_a_sweep_stopped_by_sigterm_says_how_to_resume_and_resumes(tmp_path, capsys):
    import os
    import signal
    import subprocess
    import sys
    import time

    study, db = write_study(tmp_path), tmp_path / "s.db"
    # long enough that a poller slowed by a loaded host still sees run 1 in progress
    study.write_text(study.read_text().replace("generations: 2", "generations: 200"))
    with (tmp_path / "err").open("w") as err:
        proc = subprocess.Popen([sys.executable, "-m", "evoforage.cli", "sweep", str(study),
                                 "--db", str(db), "--quiet"], stdout=subprocess.DEVNULL,
                                stderr=err)
        deadline, done = time.time() + 120, 0
        while time.time() < deadline and proc.poll() is None and not done:
            try:
                done = sqlite3.connect(db).execute("SELECT MAX(generations_done) FROM runs"
                                                   ).fetchone()[0] or 0
            except sqlite3.OperationalError:  # not created yet
                pass
            time.sleep(0.05)
        assert done, "the sweep recorded no generation in time"
        os.kill(proc.pid, signal.SIGTERM)
        assert proc.wait(timeout=60) == 130
    lines = (tmp_path / "err").read_text().strip().splitlines()
    # 200 generations: the kill lands inside run 1 (between two runs: the test below)
    assert lines[-1] == "interrupted: run the same command again to resume the study at run 1"
    conn = sqlite3.connect(db)
    assert conn.execute("SELECT run_id, status FROM runs").fetchall() == [(1, "interrupted")]
    assert main(["sweep", str(study), "--db", str(db), "--quiet"]) == 0
    assert "resuming run 1" in capsys.readouterr().err
    assert conn.execute("SELECT status, generations_done FROM runs").fetchall() == \
        [("finished", 200)] * 4


def test_a_sweep_interrupted_between_two_runs_says_how_to_resume(tmp_path, capsys, monkeypatch):
    import evoforage.driver as driver

    study, db = write_study(tmp_path), tmp_path / "s.db"
    create_run, calls = driver.create_run, []

    def interrupted_at_the_second(*args):  # Ctrl-C after run 1 finished, before run 2 exists
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return create_run(*args)

    monkeypatch.setattr(driver, "create_run", interrupted_at_the_second)
    assert main(["sweep", str(study), "--db", str(db), "--quiet"]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == ("interrupted: run the same command again to resume the study "
                       "(1 of 4 runs finished)")
    conn = sqlite3.connect(db)
    assert conn.execute("SELECT run_id, status FROM runs").fetchall() == [(1, "finished")]
    monkeypatch.setattr(driver, "create_run", create_run)
    assert main(["sweep", str(study), "--db", str(db), "--quiet"]) == 0
    assert "finished before (run 1), skipped" in capsys.readouterr().err
    assert conn.execute("SELECT status FROM runs").fetchall() == [("finished",)] * 4


FACTORS = """\
name: tiny-factors
morphologies: [1U, 1T]
tasks: [small]
seeds: 1
preset: smoke
gp: {generations: 2}
executor: {kind: serial}
factors:
  breeding:
    standard: {}
    algorithm1: {gp: {breeding: algorithm1}}
  ultrasonic:
    report: {}
    original: {replace_sensors: {ultrasonic: ultrasonic_original}}
"""


def test_a_factorial_study_runs_every_cell_with_its_settings_stored(tmp_path, capsys):
    from evoforage.config import load_yaml
    from evoforage.problems.foraging.study import study_cells

    study, db = tmp_path / "f.yaml", tmp_path / "f.db"
    study.write_text(FACTORS)
    _, cells = study_cells(load_yaml(study))
    # 4 cells x 2 morphologies, but the typed-only 1T has no ultrasonic sensor to replace:
    # its "original" cells are its baseline's and algorithm1's runs
    assert [(c, e.morphology_name) for c, e in cells] == [
        ("baseline", "1U"), ("baseline", "1T"), ("ultrasonic=original", "1U"),
        ("breeding=algorithm1", "1U"), ("breeding=algorithm1", "1T"),
        ("breeding=algorithm1, ultrasonic=original", "1U")]
    assert main(["sweep", str(study), "--db", str(db), "--quiet", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["runs"]) == 6
    conn = sqlite3.connect(db)
    configs = [json.loads(c) for (c,) in conn.execute(
        "SELECT config_json FROM runs ORDER BY run_id")]
    assert [c["gp"].get("breeding", "standard") for c in configs] == [
        "standard", "standard", "standard", "algorithm1", "algorithm1", "algorithm1"]
    assert ["ultrasonic_original" in c["morphology_yaml"] for c in configs] == [
        False, False, True, False, False, True]
    # never pooled: the table has a row per configuration of 1U
    rows = [r for r in out["table"] if r["morphology"] == "1U"]
    assert len(rows) == 4 and all(r["runs"] == 1 for r in rows)
    # a second sweep skips them all
    assert main(["sweep", str(study), "--db", str(db), "--quiet"]) == 0
    assert capsys.readouterr().err.count("skipped") == 6


def test_one_factor_at_a_time_with_everything_changed(tmp_path):
    from evoforage.config import load_yaml
    from evoforage.problems.foraging.study import study_cells

    study = tmp_path / "o.yaml"
    study.write_text(FACTORS.replace("morphologies: [1U, 1T]", "morphologies: [1U]")
                     + "design: one_at_a_time\nall_changed: true\n")
    _, cells = study_cells(load_yaml(study))
    assert [c for c, _ in cells] == ["baseline", "all changed", "breeding=algorithm1",
                                     "ultrasonic=original"]
    everything = cells[1][1]
    assert everything.gp.breeding == "algorithm1"
    assert "ultrasonic_original" in everything.morphology_yaml


def test_bad_factors_exit_2_with_the_line(tmp_path, capsys):
    for text, message in [
            ("factors:\n  breeding:\n    standard: {}\n", "at least two levels"),
            ("factors:\n  breeding:\n    standard: {}\n    odd: {gp: {breeding: odd}}\n",
             "breeding"),
            ("factors:\n  b:\n    x: {}\n    y: {colour: red}\n", "unknown field"),
            ("factors:\n  u:\n    x: {}\n    y: {replace_sensors: {ultrasonic: sonar}}\n",
             "unknown sensor type")]:
        path = tmp_path / "bad.yaml"
        path.write_text("morphologies: [1U]\ntasks: [small]\npreset: smoke\n" + text)
        assert main(["sweep", str(path), "--db", str(tmp_path / "s.db")]) == 2
        err = capsys.readouterr().err
        assert "bad.yaml:" in err and message in err and "Traceback" not in err, err
        assert not (tmp_path / "s.db").exists()


def test_foraging_ablation_tests_each_cell_from_the_finished_runs(tmp_path, capsys):
    study, db = tmp_path / "a.yaml", tmp_path / "a.db"
    study.write_text("name: tiny-ablation\nmorphologies: [1U, 1T]\ntasks: [small]\nseeds: 2\n"
                     "preset: smoke\ngp: {generations: 1}\nexecutor: {kind: serial}\n"
                     "factors:\n  breeding:\n    standard: {}\n"
                     "    algorithm1: {gp: {breeding: algorithm1}}\n")
    assert main(["sweep", str(study), "--db", str(db), "--quiet"]) == 0
    conn = sqlite3.connect(db)
    conn.execute("UPDATE runs SET status='interrupted' WHERE run_id=8")
    conn.commit()
    capsys.readouterr()
    assert main(["foraging", "ablation", str(study), "--db", str(db), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    cells = {c["cell"]: c for c in out["cells"]}
    assert list(cells) == ["baseline", "breeding=algorithm1"]
    assert {(r["morphology"], r["finished"], r["planned"])
            for r in cells["breeding=algorithm1"]["runs"]} == {("1U", 2, 2), ("1T", 1, 2)}
    gap = cells["baseline"]["gap"]["comparisons"][0]
    assert (gap["a"], gap["b"], gap["task"], gap["direction"]) == ("U", "T", "small",
                                                                    "greater")
    assert cells["baseline"]["against_baseline"] is None
    against = cells["breeding=algorithm1"]["against_baseline"]
    assert {(c["a"], c["b"]) for c in against["comparisons"]} == {
        ("breeding=algorithm1 1U", "baseline 1U"), ("breeding=algorithm1 1T", "baseline 1T")}
    assert against["verdict"] == "undecided"  # two seeds can never decide
    assert main(["foraging", "ablation", str(study), "--db", str(db)]) == 0
    text = capsys.readouterr().out
    assert "breeding=algorithm1: 3 of 4 runs finished" in text and "U over T on small" in text


def test_a_study_with_factors_runs_seed_by_seed_over_the_morphologies(tmp_path):
    from evoforage.config import load_yaml
    from evoforage.problems.foraging.study import study_cells

    study = tmp_path / "o.yaml"
    study.write_text(FACTORS.replace("seeds: 1", "seeds: 2"))
    _, cells = study_cells(load_yaml(study))
    assert [(e.morphology_name, e.seed) for c, e in cells if c == "baseline"] == [
        ("1U", 1), ("1T", 1), ("1U", 2), ("1T", 2)]
