"""The ant world, compiled: the whole step of MASON's ``antsforage`` demo in numba.

Rules (Panait & Luke, "A pheromone-based utility model for collaborative foraging", AAMAS 2004;
as implemented in MASON's ``sim.app.antsforage``):

* **Schedule.** All ants start on the nest, not carrying, holding the reward. In step ``s``
  (1-based) the first ``min(s, ants)`` ants act, one more each step. The active ants act in a
  fresh uniformly random order, each updating the shared grids in place; after all of them both
  grids are multiplied by the evaporation constant. An ant's step is deposit, then move.
* **Deposit** at the ant's cell: a carrier updates the to-food grid, a non-carrier the to-nest
  grid, to ``max(old, max over the 3 x 3 block in bounds of U(n) * c(n) + reward)``, with
  ``c`` the cut-down for the cell itself and the orthogonal neighbours and the diagonal
  cut-down for the corners. Then the ant's reward becomes 0.
* **Move** (the ``climb`` policy): to the free neighbour (in bounds, not an obstacle) with the
  highest value of the followed pheromone (carrier: to-nest, non-carrier: to-food), ties
  uniformly at random. If that maximum is exactly 0 and the ant has a previous cell: with the
  momentum probability go straight on (``2 * cell - previous``) if that cell is free.
  Otherwise, with the random-action probability draw ``dx, dy`` uniformly from {-1, 0, 1}; a
  (0, 0) draw or a blocked target keeps the greedy choice.
* **Sites.** Only the cell moved onto counts: a non-carrier reaching food starts carrying, a
  carrier reaching the nest delivers; either way the ant holds the reward again. Food never
  runs out.

Layout. The grids are padded by one cell on every side and stored flat, one row of
``width + 2`` after another, both pheromones in one ``(2, cells)`` array (row 0 to-food, row 1
to-nest). Obstacle and padding cells hold ``-inf`` in both rows: a move skips negative cells,
and in a deposit ``-inf * c + r`` never beats the ant's own cell (``>= r``), so neither bounds
nor an obstacle grid is ever consulted. Random draws follow :mod:`.prng`; when momentum or a
random action decides the move the tie between greedy cells is not drawn (the result has the
same distribution as drawing it first).

Move selection is a separate kernel chosen by ``policy`` (only ``POLICY_CLIMB`` so far), so a
different policy (an evolved one) can replace the hand-coded "climb the other pheromone" rule
without touching the schedule, deposits or sites.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .config import AntsTask
from .prng import bernoulli, bounded, seed_state

TO_FOOD, TO_NEST = 0, 1
POLICY_CLIMB = 0
POLICIES = {"climb": POLICY_CLIMB}

#: the 8 neighbours in scan order, (dx, dy); the reference world uses the same order
NEIGHBOURS = ((-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1))


def neighbour_offsets(padded_width: int) -> np.ndarray:
    return np.array([dy * padded_width + dx for dx, dy in NEIGHBOURS], dtype=np.int64)


def random_action_offsets(padded_width: int) -> np.ndarray:
    """The 9 random-action targets, draw ``r`` giving ``dx = r % 3 - 1, dy = r // 3 - 1``."""
    return np.array([(r // 3 - 1) * padded_width + (r % 3 - 1) for r in range(9)], dtype=np.int64)


@njit(cache=True, inline="always")
def _deposit(grid, p, wp, r, cut, diag):
    """New value of ``grid[p]``: max(old, max over the 3 x 3 block of U(n) * c(n) + r)."""
    best = grid[p]
    up = p - wp
    down = p + wp
    m = grid[p] * cut + r
    if m > best:
        best = m
    m = grid[p - 1] * cut + r
    if m > best:
        best = m
    m = grid[p + 1] * cut + r
    if m > best:
        best = m
    m = grid[up] * cut + r
    if m > best:
        best = m
    m = grid[down] * cut + r
    if m > best:
        best = m
    m = grid[up - 1] * diag + r
    if m > best:
        best = m
    m = grid[up + 1] * diag + r
    if m > best:
        best = m
    m = grid[down - 1] * diag + r
    if m > best:
        best = m
    m = grid[down + 1] * diag + r
    if m > best:
        best = m
    return best


@njit(cache=True, inline="always")
def _climb(follow, free, p, last, offsets, random_offsets, momentum, random_action, state):
    """The demo's move: greedy on ``follow`` with uniform ties, momentum when nothing is sensed,
    else a random action. ``free`` is any grid that is negative exactly on blocked cells.
    Returns ``(target cell, new_state)``."""
    best = -1.0
    ties = 0
    count = 0
    for d in range(8):
        m = follow[p + offsets[d]]
        if m < 0.0:
            continue
        if m > best:
            best = m
            ties = 1 << d
            count = 1
        elif m == best:
            ties |= 1 << d
            count += 1
    if best == 0.0 and last >= 0:
        go, state = bernoulli(momentum, state)
        if go:
            straight = 2 * p - last
            if free[straight] >= 0.0:
                return straight, state
    else:
        go, state = bernoulli(random_action, state)
        if go:
            r, state = bounded(9, state)
            if r != 4:
                target = p + random_offsets[r]
                if free[target] >= 0.0:
                    return target, state
    if count == 0:
        return p, state
    k = 0
    if count > 1:
        k, state = bounded(count, state)
    for d in range(8):
        if ties & (1 << d):
            if k == 0:
                return p + offsets[d], state
            k -= 1
    return p, state  # not reached


@njit(cache=True)
def run_steps(pher, pos, last, carrying, rewarded, perm, n_active, steps, wp, offsets,
              random_offsets, nest, food, reward, cut, diag, evaporation, momentum,
              random_action, one_pheromone, policy, rng_state, delivered, curve):
    """Advance ``steps`` steps in place. Returns ``(n_active, delivered, rng_state)``;
    ``curve[t]`` is the total delivered after the t-th of these steps. ``offsets`` are the
    flat offsets of :data:`NEIGHBOURS`, ``random_offsets`` those of the 9 random actions."""
    n_ants = pos.shape[0]
    to_food = pher[TO_FOOD]
    to_nest = pher[TO_NEST]
    state = rng_state
    cells = pher.shape[1]
    for t in range(steps):
        if n_active < n_ants:
            perm[n_active] = n_active
            n_active += 1
        # Fisher-Yates over the previous order: any start gives a uniform permutation
        for i in range(n_active - 1, 0, -1):
            j, state = bounded(i + 1, state)
            tmp = perm[i]
            perm[i] = perm[j]
            perm[j] = tmp
        for k in range(n_active):
            a = perm[k]
            p = pos[a]
            carry = carrying[a]
            r = reward if rewarded[a] else 0.0
            if carry:
                to_food[p] = _deposit(to_food, p, wp, r, cut, diag)
            elif not one_pheromone:
                to_nest[p] = _deposit(to_nest, p, wp, r, cut, diag)
            rewarded[a] = False
            follow = to_nest if carry else to_food
            target = p
            if policy == POLICY_CLIMB:
                target, state = _climb(follow, to_food, p, last[a], offsets, random_offsets,
                                       momentum, random_action, state)
            last[a] = p
            pos[a] = target
            if carry:
                if target == nest:
                    carrying[a] = False
                    rewarded[a] = True
                    delivered += 1
            elif target == food:
                carrying[a] = True
                rewarded[a] = True
        if evaporation != 1.0:
            for c in range(cells):
                to_food[c] *= evaporation
            if not one_pheromone:
                for c in range(cells):
                    to_nest[c] *= evaporation
        curve[t] = delivered
    return n_active, delivered, state


class AntWorld:
    """One episode of the ant world: state arrays plus the compiled step.

    ``reset(seed)`` puts every ant on the nest and seeds the random stream from the episode's
    generator; ``run(steps)`` advances and returns the cumulative deliveries after each step.
    """

    def __init__(self, task: AntsTask, policy: str = "climb"):
        if policy not in POLICIES:
            raise ValueError(f"unknown policy {policy!r} (known: {', '.join(POLICIES)})")
        self.task = task
        self.policy = POLICIES[policy]
        self.wp = task.width + 2
        self.hp = task.height + 2
        self.nest_cell = self.cell(*task.nest)
        self.food_cell = self.cell(*task.food)
        self.offsets = neighbour_offsets(self.wp)
        self.random_offsets = random_action_offsets(self.wp)
        self.blocked = np.ones((self.hp, self.wp), dtype=bool)
        self.blocked[1:-1, 1:-1] = task.obstacle_mask()
        self.reset(0)

    def cell(self, x: int, y: int) -> int:
        """Flat index of cell (x, y) in the padded grids."""
        return (y + 1) * self.wp + (x + 1)

    def reset(self, seed: int) -> None:
        task = self.task
        self.pher = np.zeros((2, self.hp * self.wp), dtype=np.float64)
        self.pher[:, self.blocked.ravel()] = -np.inf
        n = task.ants
        self.pos = np.full(n, self.nest_cell, dtype=np.int64)
        self.last = np.full(n, -1, dtype=np.int64)
        self.carrying = np.zeros(n, dtype=np.bool_)
        self.rewarded = np.ones(n, dtype=np.bool_)
        self.perm = np.zeros(n, dtype=np.int64)
        self.n_active = 0
        self.delivered = 0
        self.step_count = 0
        self.rng_state = np.uint64(seed_state(seed))

    def run(self, steps: int) -> np.ndarray:
        """Advance ``steps`` steps; the total delivered after each of them (int64 array)."""
        task = self.task
        curve = np.empty(int(steps), dtype=np.int64)
        self.n_active, self.delivered, state = run_steps(
            self.pher, self.pos, self.last, self.carrying, self.rewarded, self.perm,
            self.n_active, int(steps), self.wp, self.offsets, self.random_offsets,
            self.nest_cell, self.food_cell, task.reward, task.cut_down, task.diagonal_factor, task.evaporation,
            task.momentum, task.random_action, task.pheromones == "one", self.policy, self.rng_state,
            self.delivered, curve)
        self.rng_state = np.uint64(state)  # stays uint64, so one compiled signature
        self.step_count += int(steps)
        return curve

    # hand-built states (tests, experiments): the same three calls exist on ReferenceWorld
    def set_grid(self, which: str, values) -> None:
        """Overwrite ``"to_food"`` or ``"to_nest"`` with a ``[height, width]`` array
        (obstacle cells stay blocked whatever ``values`` holds there)."""
        row = {"to_food": TO_FOOD, "to_nest": TO_NEST}[which]
        values = np.asarray(values, dtype=np.float64)
        if values.shape != (self.task.height, self.task.width) or (values < 0).any():
            raise ValueError("a grid is [height, width] of values >= 0")
        grid = self.pher[row].reshape(self.hp, self.wp)
        grid[1:-1, 1:-1] = values
        grid[self.blocked] = -np.inf

    def put_ant(self, i: int, xy, carrying: bool = False, last=None,
                rewarded: bool = False) -> None:
        """Place ant ``i`` on cell ``xy`` with its state; ``last`` None: it has not moved."""
        self.pos[i] = self.cell(*xy)
        self.last[i] = -1 if last is None else self.cell(*last)
        self.carrying[i] = carrying
        self.rewarded[i] = rewarded

    def release(self, n: int) -> None:
        """Make the first ``n`` ants active now (the schedule adds one more per step)."""
        self.perm[:n] = np.arange(n)
        self.n_active = int(n)

    # views for tests, rendering and analysis: unpadded, indexed [y, x], obstacles 0
    def _grid(self, which: int) -> np.ndarray:
        g = self.pher[which].reshape(self.hp, self.wp)[1:-1, 1:-1].copy()
        g[np.isneginf(g)] = 0.0
        return g

    @property
    def to_food(self) -> np.ndarray:
        return self._grid(TO_FOOD)

    @property
    def to_nest(self) -> np.ndarray:
        return self._grid(TO_NEST)

    @property
    def ant_xy(self) -> np.ndarray:
        """``(ants, 2)`` int array of (x, y)."""
        y, x = np.divmod(self.pos, self.wp)
        return np.stack([x - 1, y - 1], axis=1)

    @property
    def last_xy(self) -> np.ndarray:
        """Previous cells (x, y); (-1, -1) for ants that have not acted yet."""
        y, x = np.divmod(self.last, self.wp)
        out = np.stack([x - 1, y - 1], axis=1)
        out[self.last < 0] = -1
        return out


__all__ = ["AntWorld", "NEIGHBOURS", "POLICIES", "POLICY_CLIMB", "TO_FOOD", "TO_NEST",
           "run_steps"]
