"""Each rule of the demo pinned on a tiny hand-built grid, for the compiled world and the
pure-Python reference alike.

The 7 x 7 world has no obstacles, the nest at (6, 6) and food at (0, 6); evaporation is 1 unless
a test is about it, so grid values can be checked exactly.
"""

from __future__ import annotations

import math
from collections import Counter
from functools import partial

import numpy as np
import pytest

from evoforage.problems.ants.config import AntsTask
from evoforage.problems.ants.reference import ReferenceWorld
from evoforage.problems.ants.world import AntWorld

IMPLEMENTATIONS = {"compiled": AntWorld, "compiled-lazy": partial(AntWorld, evaporation="lazy"),
                   "reference": ReferenceWorld}
TINY = dict(width=7, height=7, nest=(6, 6), food=(0, 6), obstacles="none", ants=1,
            evaporation=1.0, momentum=0.0, random_action=0.0)
DIAG = 0.9 ** math.sqrt(2.0)


@pytest.fixture(params=list(IMPLEMENTATIONS))
def make(request):
    cls = IMPLEMENTATIONS[request.param]

    def build(**fields):
        return cls(AntsTask(**{**TINY, **fields}))

    return build


def zeros():
    return np.zeros((7, 7))


def one_step(world, seed, ants, food=None, nest=None, steps=1):
    """Reset with ``seed``, set the grids and ants [(i, xy, carrying, last, rewarded)], release
    them all and run ``steps``."""
    world.reset(seed)
    if food is not None:
        world.set_grid("to_food", food)
    if nest is not None:
        world.set_grid("to_nest", nest)
    for i, xy, carrying, last, rewarded in ants:
        world.put_ant(i, xy, carrying=carrying, last=last, rewarded=rewarded)
    world.release(len(ants))
    return world.run(steps)


def targets(world, trials, ants, **grids):
    """Where ant 0 goes in one step, counted over ``trials`` seeds."""
    seen = Counter()
    for seed in range(trials):
        one_step(world, seed, ants, **grids)
        seen[tuple(int(v) for v in world.ant_xy[0])] += 1
    return seen


# --- deposit -------------------------------------------------------------------------------

def test_deposit_includes_the_ants_own_cell(make):
    w = make()
    food = zeros()
    food[3, 3] = 1.0
    one_step(w, 0, [(0, (3, 3), True, None, True)], food=food)
    # own cell 1.0 * 0.9 + reward 1.0 = 1.9; the neighbours alone would give 0 * c + 1 = 1.0
    assert w.to_food[3, 3] == 1.0 * 0.9 + 1.0
    assert not w.to_nest.any()


def test_deposit_takes_the_best_neighbour_with_its_cut_down(make):
    w = make()
    food = zeros()
    food[3, 3] = 0.2
    food[3, 4] = 2.0          # orthogonal: 2.0 * 0.9 = 1.8
    food[4, 4] = 3.0          # diagonal: 3.0 * 0.9 ** sqrt(2) = 2.58...
    one_step(w, 0, [(0, (3, 3), True, None, False)], food=food)
    assert w.to_food[3, 3] == 3.0 * DIAG
    food[4, 4] = 2.0          # now the orthogonal one wins: 1.8 > 2.0 * 0.8616
    one_step(w, 0, [(0, (3, 3), True, None, False)], food=food)
    assert w.to_food[3, 3] == 2.0 * 0.9


def test_deposit_never_lowers_a_cell(make):
    w = make()
    nest = zeros()
    nest[3, 3] = 5.0
    nest[3, 4] = 1.0
    one_step(w, 0, [(0, (3, 3), False, None, False)], nest=nest)
    assert w.to_nest[3, 3] == 5.0


def test_non_carrier_deposits_to_nest_and_the_reward_is_spent(make):
    w = make()
    one_step(w, 0, [(0, (3, 3), False, (2, 3), True)], steps=2)
    # step 1: 0 * 0.9 + 1 at (3, 3); step 2 at the next cell, reward now 0: 1.0 * its cut-down
    assert w.to_nest[3, 3] == 1.0
    x, y = (int(v) for v in w.last_xy[0])
    assert (x, y) != (3, 3) and max(abs(x - 3), abs(y - 3)) == 1
    assert w.to_nest[y, x] == (0.9 if (x - 3) * (y - 3) == 0 else DIAG)
    assert not w.to_food.any()


# --- move: greedy, ties, momentum, random action --------------------------------------------

def test_greedy_climbs_the_followed_pheromone(make):
    w = make()
    food, nest = zeros(), zeros()
    food[2, 4] = 0.5           # a non-carrier follows to-food ...
    nest[4, 2] = 0.5           # ... a carrier to-nest
    for s in range(20):
        one_step(w, s, [(0, (3, 3), False, None, False)], food=food, nest=nest)
        assert tuple(w.ant_xy[0]) == (4, 2)
        one_step(w, s, [(0, (3, 3), True, None, False)], food=food, nest=nest)
        assert tuple(w.ant_xy[0]) == (2, 4)


def test_ties_are_uniform_among_the_best(make):
    w = make()
    food = np.full((7, 7), 0.3)
    seen = targets(w, 800, [(0, (3, 3), False, None, False)], food=food)
    assert set(seen) == {(3 + dx, 3 + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)} - {(3, 3)}
    assert all(60 <= n <= 140 for n in seen.values()), seen     # 100 each, +-4 sigma
    food[2, 2] = food[4, 4] = 0.6
    seen = targets(w, 400, [(0, (3, 3), False, None, False)], food=food)
    assert set(seen) == {(2, 2), (4, 4)} and all(150 <= n <= 250 for n in seen.values()), seen


def test_momentum_only_when_everything_sensed_is_zero(make):
    w = make(momentum=1.0)
    for s in range(20):
        one_step(w, s, [(0, (3, 3), False, (2, 3), False)])
        assert tuple(w.ant_xy[0]) == (4, 3)             # nothing sensed: straight on
    food = zeros()
    food[2, 2] = 1e-12                                   # anything sensed: greedy
    for s in range(20):
        one_step(w, s, [(0, (3, 3), False, (2, 3), False)], food=food)
        assert tuple(w.ant_xy[0]) == (2, 2)


def test_no_momentum_without_a_previous_cell(make):
    w = make(momentum=1.0)
    seen = targets(w, 400, [(0, (3, 3), False, None, False)])
    assert len(seen) == 8                                # uniform among the 8, not straight on


def test_a_stationary_ant_going_straight_on_stays(make):
    w = make(momentum=1.0)
    one_step(w, 0, [(0, (3, 3), False, (3, 3), False)])
    assert tuple(w.ant_xy[0]) == (3, 3)                  # 2 * pos - last is its own cell


def test_momentum_into_a_wall_falls_back_to_greedy(make):
    w = make(momentum=1.0)
    seen = targets(w, 500, [(0, (6, 3), False, (5, 3), False)])
    assert set(seen) == {(5, 2), (6, 2), (5, 3), (5, 4), (6, 4)}
    assert all(60 <= n <= 140 for n in seen.values()), seen


def test_random_action_blocked_or_zero_draw_falls_back_to_greedy(make):
    w = make(random_action=1.0)
    food = zeros()
    food[1, 1] = 0.5                                     # the greedy choice from the corner
    seen = targets(w, 1800, [(0, (0, 0), False, None, False)], food=food)
    # 9 equally likely draws: 5 leave the grid and (0, 0) stays put -> greedy (1, 1); plus the
    # draw of (1, 1) itself: 7/9. The other two free cells 1/9 each.
    assert set(seen) == {(1, 1), (1, 0), (0, 1)}
    assert 1400 - 90 <= seen[(1, 1)] <= 1400 + 90, seen
    assert all(200 - 60 <= seen[c] <= 200 + 60 for c in [(1, 0), (0, 1)]), seen


def test_random_action_happens_with_its_probability(make):
    w = make(random_action=0.5)
    food = zeros()
    food[1, 1] = 0.5
    seen = targets(w, 1800, [(0, (0, 0), False, None, False)], food=food)
    # greedy unless a random action (p = 0.5) draws one of the two other free cells (2/9)
    assert 200 - 60 <= seen[(1, 0)] + seen[(0, 1)] <= 200 + 60, seen


def test_obstacles_are_never_entered():
    task = AntsTask(ants=300, momentum=0.8, random_action=0.5)
    blocked = task.obstacle_mask()
    w = AntWorld(task)
    w.reset(4)
    for _ in range(600):
        w.run(1)
        x, y = w.ant_xy.T
        assert (x >= 0).all() and (x < 100).all() and (y >= 0).all() and (y < 100).all()
        assert not blocked[y, x].any()


# --- sites ---------------------------------------------------------------------------------

def test_a_carrier_stepping_onto_the_nest_delivers(make):
    w = make()
    nest = zeros()
    nest[6, 6] = 5.0
    curve = one_step(w, 0, [(0, (5, 5), True, None, False)], nest=nest, steps=2)
    assert tuple(curve) == (1, 1) and not w.carrying[0]
    # it holds the reward again: its next deposit (to-nest, on the nest) is 5 * 0.9 + 1
    assert w.to_nest[6, 6] == 5.0 * 0.9 + 1.0


def test_a_non_carrier_on_or_onto_the_nest_does_nothing(make):
    w = make()
    food = zeros()
    food[6, 6] = 5.0
    curve = one_step(w, 0, [(0, (5, 5), False, None, False)], food=food)
    assert tuple(w.ant_xy[0]) == (6, 6) and tuple(curve) == (0,) and not w.carrying[0]
    food = zeros()
    food[5, 5] = 5.0
    curve = one_step(w, 0, [(0, (6, 6), False, None, False)], food=food)
    assert tuple(w.ant_xy[0]) == (5, 5) and tuple(curve) == (0,) and not w.carrying[0]


def test_a_non_carrier_stepping_onto_food_picks_it_up(make):
    w = make()
    food = zeros()
    food[6, 0] = 5.0
    curve = one_step(w, 0, [(0, (1, 5), False, None, False)], food=food, steps=2)
    assert w.carrying[0] and tuple(curve) == (0, 0)
    assert w.to_food[6, 0] == 5.0 * 0.9 + 1.0            # carrier with reward on the food cell


def test_a_carrier_on_or_onto_food_does_nothing(make):
    w = make()
    nest = zeros()
    nest[6, 0] = 5.0
    one_step(w, 0, [(0, (1, 5), True, None, False)], nest=nest)
    assert tuple(w.ant_xy[0]) == (0, 6) and w.carrying[0]
    nest = zeros()
    nest[5, 1] = 5.0
    curve = one_step(w, 0, [(0, (0, 6), True, None, False)], nest=nest, steps=2)
    assert w.carrying[0] and tuple(curve) == (0, 0)
    assert not w.to_food.any()                           # never rewarded: nothing but zeros


# --- schedule ------------------------------------------------------------------------------

def test_one_more_ant_is_released_each_step(make):
    w = make(ants=5, random_action=0.3)
    w.reset(0)
    for step in range(1, 9):
        w.run(1)
        acted = (w.last_xy[:, 0] >= 0)
        assert acted.sum() == min(step, 5)
        assert acted[:min(step, 5)].all()
        waiting = ~acted
        assert (w.ant_xy[waiting] == (6, 6)).all()       # the rest wait on the nest


def test_all_ants_start_on_the_nest_holding_the_reward(make):
    w = make(ants=3)
    w.reset(0)
    w.run(1)
    assert w.to_nest[6, 6] == 1.0                        # the first ant's deposit: 0 * 0.9 + 1


def test_evaporation_follows_all_ants_of_a_step(make):
    w = make(ants=2, evaporation=0.5)
    seen = set()
    for s in range(30):
        one_step(w, s, [(0, (2, 3), True, None, True), (1, (3, 3), True, None, True)])
        a, b = w.to_food[3, 2], w.to_food[3, 3]
        # the first ant lays 1.0; the second sees it un-evaporated: 1.0 * 0.9 + 1 = 1.9;
        # then both are halved once
        assert sorted((a, b)) == [0.5, 0.95]
        seen.add(a > b)
    assert seen == {True, False}                         # either ant may act first


def test_evaporation_multiplies_every_cell_once_per_step(make):
    w = make(evaporation=0.999)
    food = zeros()
    food[0, 6] = 0.8
    one_step(w, 0, [(0, (3, 3), False, None, False)], food=food, steps=3)
    assert w.to_food[0, 6] == 0.8 * 0.999 * 0.999 * 0.999


def test_one_pheromone_lays_no_nest_trail(make):
    w = make(pheromones="one")
    one_step(w, 0, [(0, (3, 3), False, None, True)], steps=5)
    assert not w.to_nest.any()
    food = zeros()
    one_step(w, 0, [(0, (3, 3), True, None, True)], food=food)
    assert w.to_food[3, 3] == 1.0
