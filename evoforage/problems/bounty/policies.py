"""The agents' choice rules and learning, compiled (numba) over the state of :mod:`.layout`.

Value of a task ``c`` for agent ``a`` (Wicke, Freelan and Luke, "Bounty Hunters and Multiagent
Task Allocation", AAMAS 2015): ``B_c P_c / T_c``, where ``B_c`` is the task's bounty, ``T_c``
the agent's expected time and ``P_c`` its success probability: Simple's ``P[a, c]`` or
Complex's product of ``Pc[a, c, b]`` over the agents ``b != a`` committed to ``c`` at its last
completion (1 if none).  With abandonment the value is ``(B_c + R_c T_c) / T_c * P_c``.
The scan is strict (``>``), so ties go to the lowest class index.

Learning: on its own completion after ``t`` steps ``T <- (1 - alpha_t) T + alpha_t t`` and
``P <- (1 - beta_p) P + beta_p`` (Complex: for every agent committed at the completion); on a
loss ``P <- (1 - beta_p) P`` (Complex: against the winner); after either, the ·P variants move
every entry towards 1, ``P <- (1 - gamma) P + gamma``.  ``R`` is an exponential average
(rate ``alpha_r``) of the bounty increase per step of one task instance, observed when the
agent decides from idle.

Random choices draw from the run's generator (:mod:`.random_stream`) in a fixed order: an
ε-test (``uniform < epsilon``) before anything else, then one ``uniform`` to pick among the
``n`` candidates (``floor(u n)``-th in class order); none when there is no candidate.
"""

from __future__ import annotations

import numpy as np

from .jit import inline
from .methods import K_AUCTION, K_GREEDY, K_RANDOM, K_RANDOM_FREE
from .random_stream import uniform



@inline
def bounty(tasks, params, c, s):
    """Bounty of class c at step s (a class waiting to respawn counts at the start value)."""
    if tasks.present[c] == 1:
        return params.bounty_start + params.bounty_rate * (s - tasks.appeared[c])
    return params.bounty_start


@inline
def available(policy, tasks, a, c):
    if tasks.present[c] == 0:
        return False
    if policy.exclusive[a] == 1 and tasks.n_committed[c] > 0:
        return False
    return True


@inline
def complex_p(tasks, Pc, a, c):
    mask = tasks.last_mask[c]
    p = 1.0
    b = 0
    while mask != 0:
        if (mask & 1) != 0 and b != a:
            p *= Pc[a, c, b]
        mask >>= 1
        b += 1
    return p


@inline
def learn_value(agents, policy, tasks, params, learning, a, c, s):
    B = bounty(tasks, params, c, s)
    if policy.complex[a] == 1:
        P = complex_p(tasks, learning.Pc, a, c)
    else:
        P = learning.P[a, c]
    T = learning.T[a, c]
    if policy.abandon[a] >= 1:
        if policy.abandon[a] == 2 and agents.task[a] == c and agents.lost[a] == 0:
            T = max(1.0, T - (s - agents.decided[a]))
        return (B + learning.R[a, c] * T) / T * P
    return B * P / T


@inline
def _gamma_update(policy, learning, a):
    g = policy.gamma[a]
    if g > 0.0:
        Ps = learning.P
        Pc = learning.Pc
        C = Ps.shape[1]
        N = Pc.shape[2]
        for c in range(C):
            Ps[a, c] = (1.0 - g) * Ps[a, c] + g
            for b in range(N):
                Pc[a, c, b] = (1.0 - g) * Pc[a, c, b] + g


@inline
def learn_win(policy, params, learning, a, c, t, mask):
    """Agent a completed class c after t steps with the agents of ``mask`` committed."""
    al = params.alpha_t
    be = params.beta_p
    Tt = learning.T
    Ps = learning.P
    Pc = learning.Pc
    Tt[a, c] = (1.0 - al) * Tt[a, c] + al * t
    Ps[a, c] = (1.0 - be) * Ps[a, c] + be
    b = 0
    while mask != 0:
        if (mask & 1) != 0:
            Pc[a, c, b] = (1.0 - be) * Pc[a, c, b] + be
        mask >>= 1
        b += 1
    _gamma_update(policy, learning, a)


@inline
def learn_loss(policy, params, learning, a, c, w):
    """Agent a lost class c to agent w."""
    be = params.beta_p
    learning.P[a, c] = (1.0 - be) * learning.P[a, c]
    if w >= 0:
        learning.Pc[a, c, w] = (1.0 - be) * learning.Pc[a, c, w]
    _gamma_update(policy, learning, a)


@inline
def observe_rates(tasks, params, learning, a, s):
    al = params.alpha_r
    Rr = learning.R
    Rb = learning.rate_bounty
    Rs = learning.rate_step
    Ri = learning.rate_instance
    C = tasks.present.shape[0]
    for c in range(C):
        if tasks.present[c] == 0:
            continue
        B = bounty(tasks, params, c, s)
        if Ri[a, c] == tasks.instance[c] and s > Rs[a, c]:
            sample = (B - Rb[a, c]) / (s - Rs[a, c])
            Rr[a, c] = (1.0 - al) * Rr[a, c] + al * sample
        Ri[a, c] = tasks.instance[c]
        Rs[a, c] = s
        Rb[a, c] = B


@inline
def _pickable(policy, tasks, a, c, free_only):
    if free_only:
        return tasks.present[c] == 1 and tasks.n_committed[c] == 0
    return available(policy, tasks, a, c)


@inline
def pick_random(policy, tasks, a, free_only, rng):
    """A uniformly random available task (``free_only``: nobody committed), -1 if none."""
    C = tasks.present.shape[0]
    n = 0
    for c in range(C):
        if _pickable(policy, tasks, a, c, free_only):
            n += 1
    if n == 0:
        return -1
    k = np.int64(uniform(rng) * n)
    for c in range(C):
        if _pickable(policy, tasks, a, c, free_only):
            if k == 0:
                return c
            k -= 1
    return -1


@inline
def pick_auction(agents, policy, tasks, params, learning, work, a, s):
    """Greedy pairing of the idle auction agents with the free tasks: the
    (agent, task) pair of highest B*P/T is matched first, both are removed,
    and so on; returns agent a's task (-1 if it gets none)."""
    N = agents.task.shape[0]
    C = tasks.present.shape[0]
    Tt = learning.T
    Ps = learning.P
    # work[:N] marks matched agents, work[N:N+C] matched tasks
    for k in range(N + C):
        work[k] = 0
    while True:
        best = -np.inf
        bi = -1
        bc = -1
        for i in range(N):
            if work[i] == 1 or agents.present[i] == 0 or agents.task[i] >= 0:
                continue
            if policy.kind[i] != K_AUCTION:
                continue
            for c in range(C):
                if work[N + c] == 1 or tasks.present[c] == 0 or tasks.n_committed[c] > 0:
                    continue
                v = bounty(tasks, params, c, s) * Ps[i, c] / Tt[i, c]
                if v > best:
                    best = v
                    bi = i
                    bc = c
        if bi < 0:
            return -1
        if bi == a:
            return bc
        work[bi] = 1
        work[N + bc] = 1


@inline
def expected_abs(etab, a):
    """E|a + round(sigma Z)| from the table (index a + L, clamped)."""
    L = (etab.shape[0] - 1) // 2
    k = a + L
    if k < 0:
        return -a  # far outside the table the noise no longer matters
    if k >= etab.shape[0]:
        return a
    return etab[k]


@inline
def choose(lp, agents, policy, tasks, params, learning, scratch, a, s, rng):
    """The task an idle agent of a compiled policy kind commits to, or -1."""
    kind = policy.kind[a]
    if kind == K_RANDOM:
        return pick_random(policy, tasks, a, False, rng)
    if kind == K_RANDOM_FREE:
        return pick_random(policy, tasks, a, True, rng)
    eps = policy.epsilon[a]
    if eps > 0.0 and uniform(rng) < eps:
        lp.random_decisions += 1
        return pick_random(policy, tasks, a, False, rng)
    if kind == K_AUCTION:
        return pick_auction(agents, policy, tasks, params, learning, scratch.work, a, s)
    C = tasks.present.shape[0]
    best = -np.inf
    bc = -1
    if kind == K_GREEDY:
        hx = agents.home_x[a]
        hy = agents.home_y[a]
        etab = scratch.expected_abs
        for c in range(C):
            if not available(policy, tasks, a, c):
                continue
            if policy.greedy_expected[a] == 1:
                d = (expected_abs(etab, tasks.centre_x[c] - hx)
                     + expected_abs(etab, tasks.centre_y[c] - hy))
            else:
                d = abs(tasks.centre_x[c] - hx) + abs(tasks.centre_y[c] - hy)
            if d < 1:
                d = 1
            v = bounty(tasks, params, c, s) / d
            if v > best:
                best = v
                bc = c
        return bc
    # K_LEARN
    for c in range(C):
        if not available(policy, tasks, a, c):
            continue
        v = learn_value(agents, policy, tasks, params, learning, a, c, s)
        if v > best:
            best = v
            bc = c
    return bc


@inline
def best_switch(agents, policy, tasks, params, learning, a, c, s):
    """Abandonment: the available task strictly better than the pursued ``c``, or -1."""
    best = learn_value(agents, policy, tasks, params, learning, a, c, s)
    C = tasks.present.shape[0]
    bc = -1
    for k in range(C):
        if k == c or not available(policy, tasks, a, k):
            continue
        v = learn_value(agents, policy, tasks, params, learning, a, k, s)
        if v > best:
            best = v
            bc = k
    return bc

@inline
def agent_position(agents, tasks, params, a, s):
    """Position of agent a at the start of step s (before it acts)."""
    c = agents.task[a]
    if c < 0 or agents.lost[a] == 1 or agents.present[a] == 0:
        return agents.home_x[a], agents.home_y[a]
    # moves made on steps dec+1 .. s-1 that are multiples of the period
    period = agents.period[a]
    if tasks.trapped[c] == a:
        period = max(period, params.trap_period)
    hx = agents.depart_x[a]
    hy = agents.depart_y[a]
    dec = agents.decided[a]
    m = 0
    if s - 1 >= dec + 1:
        m = (s - 1) // period - dec // period
    dx = tasks.x[c] - hx
    dy = tasks.y[c] - hy
    if m <= abs(dx):
        return hx + (m if dx >= 0 else -m), hy
    m2 = min(m - abs(dx), abs(dy))
    return tasks.x[c], hy + (m2 if dy >= 0 else -m2)



@inline
def fill_features(agents, policy, tasks, params, learning, scratch, a, s):
    """The features (rows of :data:`.methods.FEATURES`) of the tasks available to agent a,
    in class order, into ``scratch.features[:, :n]``; returns n.

    Distances are from the agent's current home (``dist``, ``centre_dist``: homes move in the
    dynamic-tasks experiment, and these follow) and from where it stands (``pos_dist``; an
    agent decides when idle, and an idle agent is at home, so the two agree under the rules
    of this world; they would part if agents decided away from home)."""
    feat = scratch.features
    cand = scratch.candidates
    C = tasks.present.shape[0]
    hx = agents.home_x[a]
    hy = agents.home_y[a]
    px, py = agent_position(agents, tasks, params, a, s)
    n = 0
    for c in range(C):
        if not available(policy, tasks, a, c):
            continue
        cand[n] = c
        feat[0, n] = bounty(tasks, params, c, s)
        feat[1, n] = learning.T[a, c]
        feat[2, n] = learning.P[a, c]
        feat[3, n] = complex_p(tasks, learning.Pc, a, c)
        feat[4, n] = learning.R[a, c]
        feat[5, n] = abs(tasks.x[c] - hx) + abs(tasks.y[c] - hy)
        nc = tasks.n_committed[c]
        if (tasks.commit_mask[c] >> a) & 1:
            nc -= 1
        feat[6, n] = nc
        feat[7, n] = s - tasks.appeared[c]
        feat[8, n] = c
        feat[9, n] = abs(tasks.centre_x[c] - hx) + abs(tasks.centre_y[c] - hy)
        feat[10, n] = abs(tasks.x[c] - px) + abs(tasks.y[c] - py)
        feat[11, n] = feat[0, n] - params.bounty_start
        n += 1
    return n
