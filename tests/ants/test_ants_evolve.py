"""GP-evolved ants through the generic CLI: evolve (smoke), the store's records, replay."""

from __future__ import annotations

import json
import sqlite3

from evoforage.cli import main
from evoforage.engine.rng import evaluation_seed
from evoforage.problems.ants.config import load_task
from evoforage.problems.ants.problem import WORLD_SEED_INDEX, evaluate_ants
from evoforage.problems.ants.simulate import simulate
from primitives.ants import CLIMB_TREE


def test_smoke_evolution_records_and_replays(tmp_path, capsys):
    db = tmp_path / "ants.db"
    assert main(["evolve", "--problem", "ants", "--preset", "smoke", "--executor", "serial",
                 "--db", str(db), "--quiet", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["generations_done"] == 2 and out["status"] == "finished"
    conn = sqlite3.connect(db)
    problem, labels, cfg = conn.execute(
        "SELECT problem, labels_json, config_json FROM runs").fetchone()
    cfg = json.loads(cfg)
    assert problem == "ants" and json.loads(labels) == {"task": "small"}
    assert cfg["direction"] == "max" and cfg["task"]["ants"] == 100 and cfg["steps"] == 400
    rows = conn.execute("SELECT generation, seed, fitness, metrics_json FROM evaluations").fetchall()
    assert len(rows) == 2 * 10
    for generation, seed, fitness, metrics in rows:
        # one world per generation, the same for every individual, from the run's seed
        assert seed == evaluation_seed(1, generation, WORLD_SEED_INDEX)
        assert fitness >= 0 and json.loads(metrics)["steps"] == 400
    best = max(r[2] for r in rows)
    assert out["best_individual_fitness"] == best
    assert main(["replay", str(out["run_id"]), "--db", str(db), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["replayed_fitness"] == again["recorded_fitness"] == best


def test_ants_evolve_is_also_under_the_problem_command(tmp_path, capsys):
    db = tmp_path / "a.db"
    assert main(["ants", "evolve", "--preset", "smoke", "--pop", "4", "--gens", "1",
                 "--steps", "50", "--executor", "serial", "--db", str(db), "--quiet",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["generations_done"] == 1
    cfg = json.loads(sqlite3.connect(db).execute("SELECT config_json FROM runs").fetchone()[0])
    assert cfg["steps"] == 50 and cfg["gp"]["population"] == 4


def test_bad_task_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["evolve", "--problem", "ants", "--task", "nowhere", "--db",
                 str(tmp_path / "x.db")]) == 2
    err = capsys.readouterr().err
    assert "nowhere" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.db").exists()


def test_the_climb_tree_scores_what_the_climb_delivers():
    task = load_task("small")
    got = evaluate_ants({"tree": CLIMB_TREE, "task": task.model_dump(mode="json"),
                         "steps": 400, "seed": 5})
    assert got["delivered"] == simulate(task, 400, [5])["final_delivered"][0] > 0
