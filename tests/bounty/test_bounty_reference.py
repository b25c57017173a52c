"""The compiled engine against the plain-Python reference stepper, bit for bit.

Every field of the result (curve, means, counters, per-agent wins, losses, earnings, the learned
T, P, Pc and R tables, the probes of agents and tasks) must be equal, for each method family in
each experiment (their schedules compressed into the horizon), and in small random worlds that
stress the schedule (overlapping absences, home changes, probes, many agents, traps, clipping).
"""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import pytest

from evoforage.problems.bounty.config import BountyConfig
from evoforage.problems.bounty.methods import complex_score, scored, simple_score
from evoforage.problems.bounty.random_stream import PyXoshiro, normal, rng_state, uniform
from evoforage.problems.bounty.reference import simulate_reference
from evoforage.problems.bounty.simulator import simulate

from test_bounty_pinned import TREE, short_experiment  # the same compressed schedules

EXPERIMENTS = ("static", "dynamic-agents", "dynamic-tasks", "unreliable", "traps")
METHODS = ("random", "simple", "complexp", "simpler", "exclusive", "auction", "greedy",
           "greedy-expected", "complex-abandon", "simple-abandon-remaining", "tree",
           "scored-eps-gamma", "per-agent-trees", "tree-all-inputs")


def method(key: str):
    from evoforage.problems.bounty.problem import policy_method

    if key == "tree":
        return policy_method(TREE)
    if key == "per-agent-trees":
        return policy_method([TREE, "div(mul(B, P), T)", "sub(0.0, D)", "mul(B, PC)"])
    if key == "tree-all-inputs":  # the inputs added for moving homes, and N and AGE
        return policy_method("IF(GT(N, 0.0), sub(GROW, DPOS), sub(div(B, max(DC, 1.0)), AGE))")
    if key == "scored-eps-gamma":
        return scored(complex_score, epsilon=0.1, gamma=0.001)
    return key


def assert_same(compiled, reference):
    for f in fields(compiled):
        a, b = getattr(compiled, f.name), getattr(reference, f.name)
        if isinstance(a, dict):
            assert set(a) == set(b), f.name
            for k in a:
                assert np.array_equal(a[k], b[k]), (f.name, k)
        elif isinstance(a, np.ndarray):
            assert a.shape == b.shape and np.array_equal(a, b), f.name
        else:
            assert a == b, f.name


@pytest.mark.parametrize("experiment", EXPERIMENTS)
@pytest.mark.parametrize("key", METHODS)
def test_compiled_engine_equals_reference(key, experiment):
    cfg = replace(short_experiment(experiment), steps=1600, bin_size=50,
                  probe_steps=(0, 3, 999, 1000, 1001, 1502))
    spec = method(key)
    compiled = simulate(cfg, spec, seed=11, experiment=experiment)
    reference = simulate_reference(cfg, spec, seed=11, experiment=experiment)
    assert compiled.completions > 20  # something happened
    assert_same(compiled, reference)


def random_world(rng: np.random.Generator) -> BountyConfig:
    """A small world with a busy schedule: agents leave and come back (overlapping), homes
    move, slow agents and traps, probes every so often."""
    steps = int(rng.integers(300, 900))
    width, height = int(rng.integers(3, 25)), int(rng.integers(3, 25))
    n = int(rng.integers(1, 9))
    homes = tuple((int(rng.integers(0, width)), int(rng.integers(0, height))) for _ in range(n))
    absences = tuple((int(rng.integers(0, n)), int(s0), int(s0 + rng.integers(0, 200)))
                     for s0 in rng.integers(0, steps, int(rng.integers(0, 6))))
    home_changes = tuple((int(s), int(rng.integers(0, n)), int(rng.integers(0, width)),
                          int(rng.integers(0, height)))
                         for s in rng.integers(0, steps, int(rng.integers(0, 6))))
    lo = int(rng.integers(1, 6))
    return BountyConfig(
        width=width, height=height, n_classes=int(rng.integers(1, 8)), homes=homes,
        agent_periods=tuple(int(p) for p in rng.choice([1, 1, 2, 3, 10], n)),
        agent_roles=tuple(str(r) for r in rng.choice(["method", "method", "random-free"], n)),
        respawn_delay=(lo, lo + int(rng.integers(0, 8))),
        spawn_sigma=float(rng.choice([0.0, 1.5, 5.0])), clip_to_grid=bool(rng.integers(0, 2)),
        steps=steps, trap_prob=float(rng.choice([0.0, 0.3, 1.0])),
        trap_period=int(rng.integers(1, 12)), trap_persist=bool(rng.integers(0, 2)),
        absences=absences, home_changes=home_changes, bin_size=int(rng.integers(1, 60)),
        probe_steps=tuple(int(s) for s in rng.integers(0, steps, 4)))


@pytest.mark.parametrize("world", range(12))
def test_random_small_worlds_equal_reference(world):
    rng = np.random.default_rng(1000 + world)
    cfg = random_world(rng)
    for key in ("simple", "complexp", "simpler", "auction", "greedy", "complex-abandon",
                "random", "scored-eps-gamma", "tree-all-inputs"):
        spec = method(key)
        assert_same(simulate(cfg, spec, seed=world), simulate_reference(cfg, spec, seed=world))


def test_reference_bounty_and_rate_options():
    # a start value and rate other than the defaults, and a scored rule equal to Simple's
    cfg = replace(short_experiment("static"), steps=800, bounty_start=40.0, bounty_rate=3.0,
                  respawn_delay=(4, 4))
    for spec in ("simple", scored(simple_score)):
        assert_same(simulate(cfg, spec, seed=2), simulate_reference(cfg, spec, seed=2))


def test_python_generator_is_the_compiled_one():
    state = rng_state(np.random.SeedSequence(5))
    twin = PyXoshiro(state.copy())
    for _ in range(500):
        assert uniform(state) == twin.uniform()
        assert normal(state) == twin.normal()
    assert np.array_equal(state, twin.state)
