"""Bounty world mechanics: bounty growth/reset, races, movement, learning."""

from __future__ import annotations

import numpy as np
import pytest

from evoforage.problems.bounty.methods import get_method, scored
from evoforage.problems.bounty.simulator import BountyConfig, simulate


def tiny(**kw) -> BountyConfig:
    """One task class at (30, 20), no respawn noise, fixed respawn delay."""
    base = dict(n_classes=1, task_centres=((30, 20),), spawn_sigma=0.0, respawn_delay=(5, 5),
                homes=((30, 10),), steps=60, bin_size=1)
    base.update(kw)
    return BountyConfig(**base)


def test_bounty_grows_and_resets():
    # one agent 10 cells away: commits at 0, arrives (completes) at 10, idle at
    # 11 with nothing to do, the task respawns at 15, it commits at 15 and
    # completes at 25, and so on
    r = simulate(tiny(), "simple", seed=0)
    y = r.series
    assert np.allclose(y[:10], 100 + np.arange(10))  # +1 per step while undone
    assert np.allclose(y[10:16], 100.0)  # reset on completion; waiting counts 100
    assert np.allclose(y[16:25], 101 + np.arange(9))
    assert y[25] == 100.0
    assert r.completions == 2 + 2  # at 10, 25, 40, 55
    assert r.wins.tolist() == [4]
    # the agent is paid the bounty posted when it committed: 100 each time
    # (the respawned task is taken on the step it appears)
    assert r.earned[0] == pytest.approx(400.0)
    assert r.final_total_bounty == y[-1]
    assert r.mean_total_bounty == pytest.approx(y.mean())


def test_bounty_rate_and_start_are_configurable():
    r = simulate(tiny(bounty_start=50.0, bounty_rate=2.0, steps=12), "simple", seed=0)
    assert np.allclose(r.series[:10], 50 + 2 * np.arange(10))
    assert r.series[10] == 50.0


def test_total_counts_every_class():
    cfg = BountyConfig(n_classes=20, homes=((0, 0),), steps=5, bin_size=1)
    r = simulate(cfg, "simple", seed=3)
    # step 0: every class present at 100 (decisions only, nothing completed)
    assert r.series[0] == pytest.approx(2000.0)
    assert r.series[1] == pytest.approx(2020.0) or r.completions > 0


def two_agents(method: str, near=(30, 15), far=(30, 8), **kw):
    cfg = tiny(homes=(near, far), respawn_delay=(3, 3), steps=40,
               probe_steps=(5, 6, 7, 8, 9, 14), **kw)
    return cfg, simulate(cfg, method, seed=1)


@pytest.mark.parametrize("method", ["simple", "complex"])
def test_first_to_arrive_wins_and_losers_go_home(method):
    cfg, r = two_agents(method)
    agents = r.probes["agents"]
    # both commit at step 0 to the only task; A (5 away) arrives at 5 and wins
    # B (12 away) notices by step 6 and is back home, idle, with one loss
    at7 = agents[2]
    assert at7[0, 6] == 1 and at7[1, 7] == 1  # A: 1 win, B: 1 loss
    assert at7[1, 5] == -1  # B idle (no task)
    assert tuple(at7[1, 3:5]) == (30, 8)  # B at its home
    assert tuple(at7[0, 3:5]) == (30, 15)  # A teleported home
    # the task respawns at 8; both commit again; A arrives at 13 and wins
    at14 = agents[5]
    assert at14[0, 6] == 2
    assert r.wins.tolist()[0] >= 2 and r.wins.tolist()[1] == 0
    # nobody ever walks past the task: B never completes anything
    assert r.agent_losses[1] >= 2


def test_agent_moves_x_first_then_y():
    cfg = tiny(homes=((25, 10),), probe_steps=(1, 3, 5, 6, 8, 15))
    r = simulate(cfg, "simple", seed=0)
    pos = [tuple(p[0, 3:5]) for p in r.probes["agents"]]
    # decided at 0, moves from step 1: 5 cells in x, then 10 in y
    assert pos[0] == (25, 10)  # start of step 1: not moved yet
    assert pos[1] == (27, 10)
    assert pos[2] == (29, 10)
    assert pos[3] == (30, 10)
    assert pos[4] == (30, 12)
    assert pos[5] == (30, 19)


def test_simple_learning_updates_hand_computed():
    cfg, r = two_agents("simple")
    # A won at 5, 13, 21, 29, 37 (t = 5 each); B lost each time
    wins = int(r.wins[0])
    T = 1.0
    for _ in range(wins):
        T = 0.9 * T + 0.1 * 5
    assert r.T[0, 0] == pytest.approx(T)
    assert r.P[0, 0] == pytest.approx(1.0)  # 0.8 * 1 + 0.2
    losses = int(r.agent_losses[1])
    assert r.P[1, 0] == pytest.approx(0.8 ** losses)
    assert r.T[1, 0] == pytest.approx(1.0)  # never completed


def test_complex_learning_updates_hand_computed():
    cfg, r = two_agents("complex")
    losses = int(r.agent_losses[1])
    # B's loss pushes P_{task, winner A} towards 0
    assert r.Pc[1, 0, 0] == pytest.approx(0.8 ** losses)
    assert r.Pc[1, 0, 1] == pytest.approx(1.0)
    # A's wins push P_{task, a} of the agents committed at completion
    # (A and B) towards 1: they stay at 1
    assert r.Pc[0, 0, 0] == pytest.approx(1.0)
    assert r.Pc[0, 0, 1] == pytest.approx(1.0)
    # the Simple table is maintained too
    assert r.P[1, 0] == pytest.approx(0.8 ** losses)


def test_complex_win_update_hand_computed():
    # A (index 0) is 5 away, B (index 1) 12 away; both go at 0 and A wins at 5
    # (B: P_{0,A} = 0.8).  A is out for [6, 29).  B wins alone at 20 (the
    # committed set is {B}: P_{0,A} untouched), moves next to the task at 21,
    # wins alone at 25; A returns at 29 and commits, B (2 away, committed at
    # 28) wins at 30 with {A, B} committed: P_{0,A} <- 0.8 * 0.8 + 0.2.
    cfg = tiny(homes=((30, 15), (30, 8)), respawn_delay=(3, 3), steps=32,
               absences=((0, 6, 29),), home_changes=((21, 1, 30, 18),))
    r = simulate(cfg, "complex", seed=1)
    assert r.wins.tolist() == [1, 3]
    assert r.agent_losses.tolist() == [1, 1]
    assert r.Pc[1, 0, 0] == pytest.approx(0.8 * 0.8 + 0.2)
    assert r.Pc[1, 0, 1] == pytest.approx(1.0)
    assert r.Pc[0, 0, 1] == pytest.approx(0.8)  # A lost to B
    assert r.P[0, 0] == pytest.approx(0.8)  # A: won (1.0), then lost
    # B's times: 12, 2, 2
    T = 1.0
    for t in (12, 2, 2):
        T = 0.9 * T + 0.1 * t
    assert r.T[1, 0] == pytest.approx(T)
    assert r.T[0, 0] == pytest.approx(0.9 + 0.5)


def test_gamma_variant_drifts_all_entries_towards_one():
    cfg, r = two_agents("complexp")
    g = 0.001
    # B: after each loss: Pc[.,A] *= 0.8, then every entry <- (1-g) P + g
    p = 1.0
    for _ in range(int(r.agent_losses[1])):
        p = 0.8 * p
        p = (1 - g) * p + g
    assert r.Pc[1, 0, 0] == pytest.approx(p)
    cfg, r = two_agents("simplep")
    p = 1.0
    for _ in range(int(r.agent_losses[1])):
        p = (1 - g) * (0.8 * p) + g
    assert r.P[1, 0] == pytest.approx(p)


def test_slow_agent_period():
    cfg = tiny(homes=((30, 17),), agent_periods=(10,), steps=45)
    r = simulate(cfg, "simple", seed=0)
    # 3 cells, moving on steps 10, 20, 30 -> arrives at 30, t = 30
    assert r.series[29] == 129 and r.series[30] == 100
    assert r.T[0, 0] == pytest.approx(0.9 + 0.1 * 30)


def test_exclusive_methods_never_lose():
    for m in ("exclusive", "auction", "greedy", "greedy-expected"):
        cfg, r = two_agents(m)
        assert r.losses == 0, m
        assert r.completions > 0


def test_auction_pairs_agents_with_distinct_tasks():
    cfg = BountyConfig(n_classes=2, task_centres=((5, 5), (50, 30)), spawn_sigma=0.0,
                       homes=((0, 0), (59, 39)), steps=2, probe_steps=(1,))
    r = simulate(cfg, "auction", seed=0)
    tasks = r.probes["agents"][0][:, 5]
    assert sorted(tasks.tolist()) == [0, 1]


def test_greedy_prefers_bounty_per_distance():
    cfg = BountyConfig(n_classes=2, task_centres=((10, 0), (40, 0)), spawn_sigma=0.0,
                       homes=((0, 0),), steps=2, probe_steps=(1,))
    r = simulate(cfg, "greedy", seed=0)
    assert r.probes["agents"][0][0, 5] == 0


def test_abandonment_switches_goes_home_and_pays_at_completion():
    # one agent; class 0 is 30 cells away, class 1 three cells away
    cfg = BountyConfig(n_classes=2, task_centres=((30, 0), (3, 0)), spawn_sigma=0.0,
                       homes=((0, 0),), respawn_delay=(50, 50), steps=90,
                       probe_steps=(83, 85, 88))
    r = simulate(cfg, "simple-abandon", seed=0)
    # 0: tie -> class 0; done at 30 (T0 = 3.9); 31: class 1, done at 34 (T1=1.2)
    # 80: class 0 respawns -> commits; 84: class 1 respawns and is worth more
    # -> abandon class 0, back home, done at 87 (t = 3)
    a83, a85, a88 = (p[0] for p in r.probes["agents"])
    assert a83[5] == 0
    assert a85[5] == 1 and tuple(a85[3:5]) == (0, 0)
    assert a88[5] == -1
    assert r.abandons == 1
    assert r.T[0, 0] == pytest.approx(0.9 + 3.0)
    assert r.T[0, 1] == pytest.approx(0.9 * (0.9 + 0.3) + 0.3)
    # bounty at completion: 130 + 134 + 103
    assert r.earned[0] == pytest.approx(130 + 134 + 103)
    # valuing the pursued task by its remaining time (3.9 - 4 -> 1) keeps it
    r3 = simulate(cfg, "simple-abandon-remaining", seed=0)
    assert r3.abandons == 0
    assert r3.probes["agents"][1][0, 5] == 0
    # without abandonment it keeps going and pays at commitment
    r2 = simulate(cfg, "simple", seed=0)
    assert r2.abandons == 0
    assert r2.earned[0] == pytest.approx(100 + 131)


def test_traps_slow_the_victim():
    cfg = tiny(trap_prob=1.0, trap_period=10, steps=200)
    r = simulate(cfg, "simple", seed=0)
    # the initial task may or may not be trapped (world draw with p=1: it is)
    assert r.completions >= 1
    # with p = 1 every task is trapped for the only agent: 10 cells at one
    # move every 10 steps
    assert r.T[0, 0] > 10


def test_scored_hook_reproduces_simple_and_complex():
    from evoforage.problems.bounty.methods import complex_score, simple_score
    from evoforage.problems.bounty.experiments import make_experiment

    cfg = make_experiment("static", 20_000)
    for base, fn in (("simple", simple_score), ("complex", complex_score)):
        a = simulate(cfg, base, seed=4)
        b = simulate(cfg, scored(fn), seed=4)
        assert np.array_equal(a.series, b.series), base
        assert b.decisions == a.decisions


def test_scored_features_and_scalar_callable():
    from evoforage.problems.bounty.simulator import FEATURES
    seen = []

    def score(f):
        seen.append({k: np.array(v) for k, v in f.items()})
        return -f["dist"]  # nearest task

    cfg = BountyConfig(n_classes=3, task_centres=((5, 0), (20, 0), (40, 0)), spawn_sigma=0.0,
                       homes=((0, 0),), steps=30)
    r = simulate(cfg, scored(score), seed=0)
    assert set(seen[0]) == set(FEATURES) | {"agent"}  # and which agent decides
    assert seen[0]["bounty"].tolist() == [100.0, 100.0, 100.0]
    assert seen[0]["dist"].tolist() == [5.0, 20.0, 40.0]
    assert seen[0]["committed"].tolist() == [0.0, 0.0, 0.0]
    assert r.completions >= 1
    assert r.T[0, 0] != 1.0  # it went to the nearest task
    slow = scored(lambda bounty, dist, **_: -dist, vectorised=False)
    r2 = simulate(cfg, slow, seed=0)
    assert np.array_equal(r.series, r2.series)


def test_unknown_method():
    from evoforage.problems.bounty.methods import UnknownMethod

    with pytest.raises(UnknownMethod):
        get_method("bogus")
    with pytest.raises(UnknownMethod):
        get_method("run:abc")
    assert get_method("ComplexP").name == "ComplexP"
    assert get_method("SIMPLE-abandon").abandon
