import json
import sqlite3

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
    assert main(["report", "--study", "--db", str(db), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {(r["morphology"], r["task"], r["runs"]) for r in rows} == {("1U", "small", 2), ("3U", "small", 2)}


def test_bad_study_file_exits_2(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("morphologies: [1U]\ntasks: [small]\nteam_modes: [mixed]\n")
    assert main(["sweep", str(path), "--db", str(tmp_path / "s.db")]) == 2
    assert "bad.yaml:3: team_modes" in capsys.readouterr().err
    assert not (tmp_path / "s.db").exists()
