"""The study cost: measured per world step from a study database, projected onto W workers."""

import json

import numpy as np
import pytest

from evoforage.cli import main
from evoforage.config import load_yaml_text
from evoforage.engine.records import EvaluationRecord, GenerationStats
from evoforage.problems.foraging.cost import (MeasuredCost, in_flight_makespan, makespan,
                                              measure, project)
from evoforage.problems.foraging.study import load_study
from evoforage.store.db import RunStore


def test_makespan_hands_each_evaluation_to_the_first_free_worker():
    # worker a: 5, then 1 -> 6; worker b: 3, then 3 -> 6
    assert makespan([5, 3, 3, 1], 2) == 6
    assert makespan([5, 3, 3, 1], 8) == 5
    assert makespan([4, 4, 4], 1) == 12
    assert makespan([], 4) == 0


def test_runs_in_flight_fill_one_runs_barrier_with_anothers_evaluations():
    a = [np.array([3.0, 1.0])]            # one generation: 3 and 1
    b = [np.array([2.0]), np.array([2.0])]  # two generations of one evaluation each
    # one after another on 2 workers: a takes 3, b takes 2 + 2
    assert in_flight_makespan([a, b], 2, 1) == 7
    # together: a's 3 and 1 start at 0; b's first starts at 1 on the worker a's 1 freed and
    # ends at 3, its second then runs 3..5
    assert in_flight_makespan([a, b], 2, 2) == 5
    # with one run in flight it is the sum of the generations' makespans, whatever the order
    runs = [[np.array([5.0, 3, 3, 1])], [np.array([4.0, 4, 4]), np.array([1.0])]]
    assert in_flight_makespan(runs, 2, 1) == makespan([5, 3, 3, 1], 2) + makespan([4, 4, 4], 2) + 1
    assert in_flight_makespan(runs, 1, 3) == 5 + 3 + 3 + 1 + 12 + 1  # one worker: all in a row


def _stats(evaluations):
    return GenerationStats(1.0, 1.0, 1.0, 1.0, 1.0, 3.0, 3, 1.0, evaluations, 0, 0)


def test_measure_divides_wall_time_by_the_critical_path(tmp_path):
    store = RunStore(tmp_path / "m.db")
    config = {"executor": {"kind": "process", "workers": 2}}
    run = store.create_run(problem="foraging", labels={"task": "medium"}, config=config,
                           seed=1, generations=2, versions={})
    # generation 0: lengths 5, 3, 3, 1 on 2 workers -> 6 steps on the critical path, 3 s
    # generation 1: 10, 10 -> 10 steps, 4 s
    for generation, (steps, wall) in enumerate([([5, 3, 3, 1], 3.0), ([10, 10], 4.0)]):
        evaluations = [EvaluationRecord(i, i, (i,), 1.0, 1.0, (1.0,), {"steps": s})
                       for i, s in enumerate(steps)]
        store.write_generation(run, generation, _stats(len(steps)), [], evaluations, {}, wall)
    serial = store.create_run(problem="foraging", labels={"task": "large"},
                              config={"executor": {"kind": "serial", "workers": 2}},
                              seed=1, generations=1, versions={})
    store.write_generation(serial, 0, _stats(2),
                           [], [EvaluationRecord(i, i, (i,), 1.0, 1.0, (1.0,), {"steps": 4})
                                for i in range(2)], {}, 2.0)
    store.close()
    m = measure(RunStore(tmp_path / "m.db", read_only=True).conn)
    assert (m.runs, m.evaluations, m.world_steps) == (2, 8, 40)
    assert m.wall_seconds == 9.0 and m.critical_steps == 6 + 10 + 8  # serial: 4 + 4
    assert m.seconds_per_step == pytest.approx(9.0 / 24)
    assert sorted(m.steps_by_task) == ["large", "medium"]
    only = measure(RunStore(tmp_path / "m.db", read_only=True).conn, [serial])
    assert (only.runs, only.wall_seconds, only.critical_steps) == (1, 2.0, 8)


def _experiments(text):
    return load_study(load_yaml_text(text, "study.yaml"))[1]


def test_projection_counts_rounds_of_a_generation():
    measured = MeasuredCost(runs=1, evaluations=1, world_steps=1, wall_seconds=1e-5,
                            critical_steps=1, steps_by_task={"medium": np.full(50, 1000.0)})
    exps = _experiments("morphologies: [3U, 1U]\ntasks: [medium, large]\nseeds: 2\n"
                        "preset: paper\ngp: {population: 200, generations: 30}\n"
                        "teams: {shuffles: 1, episodes: 2}\n")
    # 20 evaluations a generation (10 teams x 2 episodes); medium: 1000 steps each, measured;
    # large: never measured, so its full 10 000 steps
    for workers, rounds in [(2, 10), (3, 7), (64, 1)]:
        p = project(measured, exps, workers)
        per_run = {"medium": 30 * rounds * 1000 * 1e-5, "large": 30 * rounds * 10_000 * 1e-5}
        assert p["hours"] * 3600 == pytest.approx(4 * per_run["medium"] + 4 * per_run["large"])
        assert p["evaluations"] == 8 * 30 * 20 and p["runs"] == 8
        assert p["tasks_at_full_length"] == ["large"]
    # 3 workers, 20 evaluations a generation: 7 rounds, the last 2/3 empty; two runs in
    # flight fill it, down to the ideal 20 * 2 / 3 rounds of a generation pair
    one = project(measured, exps, 3)
    two = project(measured, exps, 3, in_flight=2)
    assert two["in_flight"] == 2 and two["evaluations"] == one["evaluations"]
    assert two["hours"] < one["hours"]
    ideal = sum(30 * 20 * s for s in [1000] * 4 + [10_000] * 4) * 1e-5 / 3 / 3600
    assert two["hours"] == pytest.approx(ideal, rel=0.02)


def test_foraging_cost_from_a_study_database(tmp_path, capsys):
    study = tmp_path / "study.yaml"
    study.write_text("name: tiny\nmorphologies: [3U]\ntasks: [small]\nseeds: 1\n"
                     "preset: smoke\ngp: {generations: 1, population: 10}\nsteps: 200\n"
                     "teams: {shuffles: 2, episodes: 2}\n"
                     "executor: {kind: serial}\n")
    db = tmp_path / "s.db"
    assert main(["sweep", str(study), "--db", str(db), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["foraging", "cost", str(study), "--db", str(db),
                 "--workers", "1", "--workers", "4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["measured"]["runs"] == 1 and out["measured"]["world_steps"] > 0
    one, four = out["projected"]
    assert (one["workers"], four["workers"]) == (1, 4)
    assert 0 < four["hours"] < one["hours"]
    assert main(["foraging", "cost", str(study), "--db", str(db)]) == 0
    text = capsys.readouterr().out
    assert "µs a world step" in text and "64 workers" in text
    assert main(["foraging", "cost", str(study), "--db", str(db), "--run", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["measured"] == out["measured"]
    # at a given cost a step: the episode lengths measured, the hours scaled to that cost
    assert main(["foraging", "cost", str(study), "--db", str(db), "--workers", "4",
                 "--us-per-step", "10", "--json"]) == 0
    given = json.loads(capsys.readouterr().out)
    (at_10,) = given["projected"]
    assert given["measured"] == out["measured"] and given["us_per_step_given"] == 10
    assert at_10["hours"] == pytest.approx(four["hours"] * 10 / out["measured"]["us_per_step"])
    assert main(["foraging", "cost", str(study), "--db", str(db), "--us-per-step", "-1"]) == 2
    assert "--us-per-step" in capsys.readouterr().err


def test_cost_needs_a_foraging_study_and_a_foraging_database(tmp_path, capsys):
    bounty = tmp_path / "b.yaml"
    bounty.write_text("problem: bounty\nname: b\npreset: smoke\nseeds: 1\n")
    assert main(["foraging", "cost", str(bounty)]) == 2
    err = capsys.readouterr().err
    assert "b.yaml: problem: `foraging cost` projects foraging studies only" in err
    empty = tmp_path / "e.db"
    RunStore(empty).close()
    assert main(["foraging", "cost", "studies/paper.yaml", "--db", str(empty)]) == 2
    err = capsys.readouterr().err
    assert "no finished generation" in err and len(err.strip().splitlines()) == 1
