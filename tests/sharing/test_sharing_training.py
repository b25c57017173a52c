"""Runs: a run gives the same bits alone and inside a vmapped batch, chunked or in one scan, and
resumed from numpy; the moving average, the final performance and the reward threshold are those
of the per-step rewards; and the agents learn."""

import numpy as np
import pytest

jax = pytest.importorskip("jax")
jnp = jax.numpy

from evoforage.problems.sharing.agents import AgentConfig  # noqa: E402
from evoforage.problems.sharing.training import (  # noqa: E402
    RunConfig, Trainer, best_and_worst, final_performance, measure_throughput, to_numpy)
from evoforage.problems.sharing.world import WorldConfig  # noqa: E402

TRAINERS = {}


def trainer(**kw) -> Trainer:
    cfg = RunConfig(**kw)
    if cfg not in TRAINERS:
        TRAINERS[cfg] = Trainer(cfg)
    return TRAINERS[cfg]


def leaves(state, run=None):
    return [np.asarray(x) if run is None else np.asarray(x)[run] for x in jax.tree_util.tree_leaves(state)]


def assert_same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("kind, window, history", [("PS-PS", 3, 1), ("PUS-PS", 9, 5)])
def test_a_run_in_a_vmapped_batch_is_the_run_alone(kind, window, history):
    t = trainer(agent_type=kind, world=WorldConfig(window=window, history=history), stride=100)
    alone, out_alone = t.run_chunk(t.init([5]), 300)
    batch, out_batch = t.run_chunk(t.init([3, 5, 7]), 300)
    assert_same(leaves(alone, 0), leaves(batch, 1))
    assert_same(leaves(out_alone, 0), leaves(out_batch, 1))
    assert not np.array_equal(np.asarray(out_batch.mean_reward[0]), np.asarray(out_batch.mean_reward[1]))


def test_three_chunks_of_100_steps_are_one_scan_of_300():
    t = trainer(agent_type="PS-US", stride=50)
    whole, out = t.run_chunk(t.init([1, 2]), 300)
    state, parts = t.init([1, 2]), []
    for _ in range(3):
        state, part = t.run_chunk(state, 100)
        parts.append(part)
    assert_same(leaves(whole), leaves(state))
    for field in ("step", "moving_average", "mean_reward"):
        np.testing.assert_array_equal(np.concatenate([np.asarray(getattr(p, field)) for p in parts], axis=1),
                                      np.asarray(getattr(out, field)))


def test_a_run_resumed_from_numpy_equals_the_uninterrupted_one(tmp_path):
    t = trainer(agent_type="PS-US", stride=50)
    whole, out = t.run_chunk(t.init([1, 2]), 300)
    state, _ = t.run_chunk(t.init([1, 2]), 100)
    np.savez(tmp_path / "state.npz", **to_numpy(state))
    del state
    with np.load(tmp_path / "state.npz") as saved:
        resumed = t.from_numpy(dict(saved))
    resumed, rest = t.run_chunk(resumed, 200)
    assert_same(leaves(whole), leaves(resumed))
    np.testing.assert_array_equal(np.asarray(rest.mean_reward), np.asarray(out.mean_reward)[:, 2:])


def test_a_saved_state_with_a_missing_array_is_one_clear_line():
    t = trainer(agent_type="PS-US", stride=50)
    arrays = to_numpy(t.init([0]))
    del arrays[".step"]
    with pytest.raises(ValueError, match=r"^saved run state lacks \.step \(and 0 more\)$"):
        t.from_numpy(arrays)


def test_the_seed_decides_the_run():
    t = trainer(agent_type="PS-US", stride=50)
    a, _ = t.run_chunk(t.init([4, 4, 9]), 100)
    assert_same(leaves(a, 0), leaves(a, 1))
    assert not np.array_equal(np.asarray(a.agents.params.output[0]), np.asarray(a.agents.params.output[2]))


def test_the_measures_are_those_of_the_per_step_rewards():
    # stride 1: mean_reward is every step's reward
    t = trainer(agent_type="PS-PS", stride=1, window=20, threshold=-0.45)
    state, out = t.run_chunk(t.init([0, 1, 2]), 400)
    rewards = np.asarray(out.mean_reward)                 # [R, 400, A]
    np.testing.assert_array_equal(np.asarray(out.step)[0], np.arange(1, 401))
    kernel = np.ones(20) / 20
    for r in range(3):
        for a in range(4):
            ma = np.convolve(rewards[r, :, a], kernel, mode="valid")  # ma[k] ends at step k + 20
            got = np.asarray(out.moving_average)[r, :, a]
            assert np.isnan(got[:19]).all()
            np.testing.assert_allclose(got[19:], ma, atol=1e-5)
            above = np.flatnonzero(ma > -0.45 + 1e-5)
            first = int(np.asarray(state.first_above)[r, a])
            if first >= 0:
                assert first - 20 in (above[0], above[0] - 1) or abs(ma[first - 20] + 0.45) < 1e-5
            else:
                assert (ma <= -0.45 + 1e-5).all()
    np.testing.assert_allclose(final_performance(state), rewards[:, -20:].mean(axis=1), atol=1e-5)
    assert (np.asarray(state.first_above) >= 0).any()


def test_best_and_worst_are_the_first_and_the_last_to_cross_the_threshold():
    best, worst = best_and_worst(np.array([[500, 300, -1, 300], [10, 20, 40, 30], [-1, -1, -1, -1]]))
    np.testing.assert_array_equal(best, [1, 0, 0])
    np.testing.assert_array_equal(worst, [2, 2, 0])


def test_n_steps_must_be_a_multiple_of_the_stride():
    t = trainer(agent_type="PS-US", stride=50)
    with pytest.raises(ValueError, match="n_steps must be a positive multiple of stride 50, not 75"):
        t.run_chunk(t.init([0]), 75)
    with pytest.raises(ValueError, match="agent type must be one of"):
        RunConfig(agent_type="US-US")


def test_the_agents_learn_to_do_better_than_at_the_start():
    # PS-None on task 1 with 3 × 3 vision: the mean reward of four runs over steps 5000..6000
    # beats that of the first 1000 steps (mostly collisions) by a wide margin
    t = trainer(agent_type="PS-None", stride=1000)
    _, out = t.run_chunk(t.init(np.arange(4)), 6000)
    mean = np.asarray(out.mean_reward).mean(axis=(0, 2))
    assert mean[-1] > mean[0] + 0.1


def test_measure_throughput_counts_agent_steps():
    cfg = RunConfig(agent_type="PS-PS", stride=50, agent=AgentConfig(batch_size=8))
    result = measure_throughput(cfg, n_runs=2, n_steps=100, repeats=1)
    assert result["n_runs"] == 2 and result["n_steps"] == 100
    assert result["agent_steps_per_second"] == pytest.approx(2 * 100 * 4 / result["seconds"])
