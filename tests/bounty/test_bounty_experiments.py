"""Experiment schedules as the engine applies them, and determinism."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from evoforage.problems.bounty.experiments import (
    EXPERIMENTS,
    UnknownExperiment,
    make_experiment,
    rotation_offsets,
)
from evoforage.problems.bounty.simulator import corner_ring, simulate

RING = corner_ring(60, 40)


def probe(cfg, steps, method="simple", seed=0):
    cfg = replace(cfg, probe_steps=tuple(steps))
    r = simulate(cfg, method, seed)
    return r.probes["agents"]


def test_static_homes_and_presence():
    cfg = make_experiment("static", 1000)
    a = probe(cfg, [0, 999])
    assert cfg.n_agents == 4
    for k in range(2):
        assert a[k][:, 0].tolist() == [1, 1, 1, 1]
        assert [tuple(h) for h in a[k][:, 1:3]] == list(RING)
    assert set(RING) == {(0, 0), (0, 39), (59, 39), (59, 0)}


def test_dynamic_agents_schedule():
    cfg = make_experiment("dynamic-agents", 200_000)
    checks = {
        29_999: [1, 1, 1, 1], 30_000: [0, 1, 1, 1], 49_999: [0, 1, 1, 1], 50_000: [1, 1, 1, 1],
        59_999: [1, 1, 1, 1], 60_000: [0, 0, 1, 1], 79_999: [0, 0, 1, 1], 80_000: [1, 1, 1, 1],
        90_000: [0, 1, 1, 1], 110_000: [1, 1, 1, 1], 120_000: [0, 0, 1, 1], 150_000: [0, 1, 1, 1],
        180_000: [0, 0, 1, 1], 199_999: [0, 0, 1, 1],
    }
    a = probe(cfg, list(checks))
    for k, (step, want) in enumerate(checks.items()):
        assert a[k][:, 0].tolist() == want, step
        assert list(cfg.present_at(step)) == [bool(x) for x in want], step
        # absent agents hold no task
        for i, p in enumerate(want):
            if not p:
                assert a[k][i, 5] == -1


def test_dynamic_tasks_rotation_document_and_original():
    assert [o for _, o in rotation_offsets(200_000)] == [1, 3, 4, 6, 7, 9, 10]
    assert [o for _, o in rotation_offsets(200_000, "original")] == [1, 3, 5, 7, 9, 11, 13]
    for mode, kw in (("document", {}), ("original", {"original": True})):
        cfg = make_experiment("dynamic-tasks", 200_000, **kw)
        offsets = dict(rotation_offsets(200_000, mode))
        steps = [0, 24_999, 25_000, 49_999, 50_000, 75_000, 100_000, 199_999]
        a = probe(cfg, steps)
        for k, step in enumerate(steps):
            off = max([o for s, o in offsets.items() if s <= step], default=0)
            want = [RING[(off + i) % 4] for i in range(4)]
            assert [tuple(h) for h in a[k][:, 1:3]] == want, (mode, step)
            assert list(cfg.homes_at(step)) == want
    # at 50 000 (document) the homes move to the diagonally opposite corner
    cfg = make_experiment("dynamic-tasks", 60_000)
    assert cfg.homes_at(49_999)[0] == RING[1] and cfg.homes_at(50_000)[0] == RING[3]


def test_unreliable_setup_and_slow_movement():
    cfg = make_experiment("unreliable", 5_000)
    assert cfg.n_agents == 6
    assert cfg.periods() == (1, 1, 1, 1, 10, 10)
    assert cfg.homes[4] == cfg.homes[5] == (0, 0)
    assert cfg.roles()[4:] == ("random-free", "random-free")
    steps = list(range(100, 131))
    a = probe(cfg, steps, method="complexp")
    # a slow agent only changes position on multiples of 10
    for i in (4, 5):
        pos = [tuple(a[k][i, 3:5]) for k in range(len(steps))]
        for k in range(1, len(steps)):
            if pos[k] != pos[k - 1] and a[k][i, 5] == a[k - 1][i, 5] and a[k][i, 5] >= 0:
                # position at the start of step s reflects moves up to s-1
                assert (steps[k] - 1) % 10 == 0
    # the slow agents win (rarely) but lose a lot against the normal agents
    r = simulate(cfg, "complexp", 0)
    assert r.agent_losses[4:].sum() > r.wins[4:].sum()


def test_traps_experiment():
    cfg = make_experiment("traps", 3_000)
    assert cfg.trap_prob == pytest.approx(0.1) and cfg.trap_period == 10
    assert not cfg.trap_persist
    assert make_experiment("traps", 3_000, original=True).trap_persist
    r = simulate(replace(cfg, probe_steps=tuple(range(0, 3000, 50))), "simple", 0)
    traps = r.probes["tasks"][:, :, 4]
    assert (traps >= 0).any()  # some task instances are traps ...
    assert (traps < 0).any()  # ... most are not
    assert traps.max() < cfg.n_agents


def test_unknown_experiment():
    with pytest.raises(UnknownExperiment):
        make_experiment("nope")
    assert set(EXPERIMENTS) == {"static", "dynamic-agents", "dynamic-tasks", "unreliable", "traps"}


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_determinism(experiment):
    cfg = make_experiment(experiment, 20_000)
    for method in ("complexp", "auction", "simpler"):
        a = simulate(cfg, method, 7)
        b = simulate(cfg, method, 7)
        c = simulate(cfg, method, 8)
        assert np.array_equal(a.series, b.series)
        assert a.completions == b.completions and np.array_equal(a.T, b.T)
        assert not np.array_equal(a.series, c.series)
    # the same seed gives the same task layout whatever the method
    assert np.array_equal(simulate(cfg, "random", 7).task_centres,
                          simulate(cfg, "greedy", 7).task_centres)


def test_abandon_variants_run_everywhere():
    for experiment in EXPERIMENTS:
        cfg = make_experiment(experiment, 5_000)
        r = simulate(cfg, "complex-abandon", 0)
        assert r.completions > 0
    cfg = make_experiment("static", 20_000)
    assert simulate(cfg, "simple-abandon", 0).abandons > 0
    assert simulate(cfg, "simple", 0).abandons == 0
