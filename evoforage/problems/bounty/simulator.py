"""Bounty-hunting task-allocation grid world (SPEC section B; document 000).

The world
---------
A ``width x height`` grid (60 x 40).  ``n_classes`` task classes (20) each
get a centre drawn uniformly on the grid.  At most one task of a class is
outstanding; when it is completed, the next task of that class appears after
a delay drawn uniformly from ``respawn_delay`` (1..20 steps) at
``centre + floor(sigma * N(0, 1) + 0.5)`` per axis (Java's ``Math.round``;
not clipped to the grid, as in the original, unless ``clip_to_grid``).

A task's bounty is ``bounty_start`` (100) when it appears and rises by
``bounty_rate`` (1) per step while it is undone.  The **total bounty** at a
step is the sum over all classes, a class that is waiting to respawn counting
at ``bounty_start``; it is recorded at the end of every step.

Agents live at a home cell (by default the four corners).  An idle agent
commits to one task; it then walks to it one cell per step (Manhattan, x
first, then y); an agent with move period ``k`` only moves on steps that are
multiples of ``k`` (the original's "slow" agents and traps, ``k = 10``).
Several agents may commit to the same task; the first to arrive completes it
and is teleported home; every other agent committed to it loses and is also
teleported home.  Within a step the present agents act in a random order
(drawn afresh every step in which anything happens).

Turn structure (mirrors the original ``Agent.step``):

* idle agent: decides (commits) this turn and starts moving next step;
* committed agent whose task was completed by someone else: notices it on
  its turn (in the same step if its turn comes after the winner's, else on
  the next step), learns from the loss, goes home and is idle; it decides on
  its following turn;
* committed agent: moves; when it reaches the task it completes it, learns
  from the win, goes home and decides on its next turn.

``t`` for the time-estimate update is the number of steps from the decision
to the arrival (``distance`` for a normal agent, at least 1).

Performance
-----------
The step loop is compiled with numba (``cache=True``) and skips straight to
the next *event* step (a decision, an arrival, a loss notice, a respawn, or a
schedule change); between events the total bounty grows linearly and its
time sums are accumulated in closed form.  For the ``scored`` policy kind the
compiled loop returns to Python whenever such an agent must decide, with the
features of all tasks available to it in a buffer, and resumes with the
chosen task.

Randomness: every draw comes from generators owned by the run: a world
generator (``numpy.random.Generator``: task centres, initial locations and
traps) and a dynamics generator (xoshiro256** whose 256-bit state lives in
an array of the run, used by the compiled code).  Both are seeded from
``numpy.random.SeedSequence(seed)``, so the same seed gives the same task
layout under every method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numba as nb
import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .methods import MethodSpec

# ---------------------------------------------------------------------------
# configuration
# ---------------------------------------------------------------------------


def corner_ring(width: int, height: int) -> tuple[tuple[int, int], ...]:
    """The four corners in ring order (adjacent corners are neighbours, +2 is
    the diagonally opposite corner), as in the original simulator's later
    versions: (0,0), (0,H-1), (W-1,H-1), (W-1,0)."""
    return ((0, 0), (0, height - 1), (width - 1, height - 1), (width - 1, 0))


@dataclass(frozen=True)
class BountyConfig:
    """Everything about the world and the experiment schedule.

    ``homes`` fixes the number of agents.  ``agent_periods[i]`` is agent i's
    steps per cell (1 = normal speed, 10 = ten times slower).
    ``agent_roles[i]`` is ``"method"`` (runs the method under test) or
    ``"random-free"`` (the original's ``BadValuator``: commits to a random
    task nobody else has committed to, never learns; used for the unreliable
    collaborators).
    ``absences`` are ``(agent, start, end)``: the agent is out of the game for
    ``start <= step < end`` (on removal it drops its task and goes home, on
    return it is idle at home and keeps what it had learned).
    ``home_changes`` are ``(step, agent, x, y)``: from that step on, the agent's
    home is (x, y) (an agent already walking carries on; it is teleported to
    the new home next time).
    ``probe_steps``: snapshot agents and tasks at the start of these steps
    (after respawns and schedule changes, before anyone acts); for tests.
    """

    width: int = 60
    height: int = 40
    n_classes: int = 20
    homes: tuple[tuple[int, int], ...] = corner_ring(60, 40)
    agent_periods: tuple[int, ...] | None = None
    agent_roles: tuple[str, ...] | None = None
    bounty_start: float = 100.0
    bounty_rate: float = 1.0
    respawn_delay: tuple[int, int] = (1, 20)
    spawn_sigma: float = 5.0
    clip_to_grid: bool = False
    task_centres: tuple[tuple[int, int], ...] | None = None
    steps: int = 200_000
    # learning rates (SPEC: T <- 0.9 T + 0.1 t ; P <- 0.8 P + 0.2 [win])
    alpha_t: float = 0.1
    beta_p: float = 0.2
    alpha_r: float = 0.1
    # traps: on a respawn, with this probability one random agent is slow on it
    trap_prob: float = 0.0
    trap_period: int = 10
    trap_persist: bool = False
    absences: tuple[tuple[int, int, int], ...] = ()
    home_changes: tuple[tuple[int, int, int, int], ...] = ()
    # statistics
    bin_size: int = 100
    last_fraction: float = 0.1
    probe_steps: tuple[int, ...] = ()
    name: str = "custom"

    def __post_init__(self) -> None:
        if self.steps <= 0:
            raise ValueError("steps must be positive")
        if self.width <= 0 or self.height <= 0:
            raise ValueError("grid size must be positive")
        if self.n_classes <= 0:
            raise ValueError("n_classes must be positive")
        n = len(self.homes)
        if not 1 <= n <= 62:
            raise ValueError("between 1 and 62 agents are supported")
        if self.agent_periods is not None and len(self.agent_periods) != n:
            raise ValueError("agent_periods must have one entry per agent")
        if self.agent_periods is not None and min(self.agent_periods) < 1:
            raise ValueError("agent periods must be >= 1")
        if self.agent_roles is not None:
            if len(self.agent_roles) != n:
                raise ValueError("agent_roles must have one entry per agent")
            bad = set(self.agent_roles) - {"method", "random-free"}
            if bad:
                raise ValueError(f"unknown agent roles {sorted(bad)}")
        lo, hi = self.respawn_delay
        if lo < 1 or hi < lo:
            raise ValueError("respawn_delay must be (lo, hi) with 1 <= lo <= hi")
        if self.task_centres is not None and len(self.task_centres) != self.n_classes:
            raise ValueError("task_centres must have n_classes entries")
        if self.bin_size <= 0:
            raise ValueError("bin_size must be positive")
        if not 0.0 < self.last_fraction <= 1.0:
            raise ValueError("last_fraction must be in (0, 1]")
        if self.trap_period < 1:
            raise ValueError("trap_period must be >= 1")
        for a, s0, s1 in self.absences:
            if not 0 <= a < n or s1 < s0:
                raise ValueError(f"bad absence {(a, s0, s1)}")
        for s, a, _x, _y in self.home_changes:
            if not 0 <= a < n or s < 0:
                raise ValueError(f"bad home change {(s, a, _x, _y)}")

    @property
    def n_agents(self) -> int:
        return len(self.homes)

    @property
    def last_start(self) -> int:
        """First step of the "last 10 %" window."""
        return self.steps - max(1, int(round(self.steps * self.last_fraction)))

    def periods(self) -> tuple[int, ...]:
        return self.agent_periods if self.agent_periods is not None else (1,) * self.n_agents

    def roles(self) -> tuple[str, ...]:
        return self.agent_roles if self.agent_roles is not None else ("method",) * self.n_agents

    # -- schedule helpers (pure Python; the engine applies the same events) --
    def present_at(self, step: int) -> tuple[bool, ...]:
        out = [True] * self.n_agents
        for a, s0, s1 in self.absences:
            if s0 <= step < s1:
                out[a] = False
        return tuple(out)

    def homes_at(self, step: int) -> tuple[tuple[int, int], ...]:
        homes = list(self.homes)
        for s, a, x, y in sorted(self.home_changes, key=lambda e: e[0]):
            if s <= step:
                homes[a] = (x, y)
        return tuple(homes)


# ---------------------------------------------------------------------------
# engine constants (module globals are compile-time constants for numba)
# ---------------------------------------------------------------------------

# policy kinds
K_RANDOM = 0
K_LEARN = 1
K_GREEDY = 2
K_AUCTION = 3
K_RANDOM_FREE = 4
K_SCORED = 5

# integer scalars (ist)
I_STEP = 0  # step being / last processed (-1 before start)
I_INSTEP = 1  # 1 while inside a step (resumable)
I_POS = 2  # position in the permutation
I_NPERM = 3
I_PENDING = 4  # agent waiting for a scored decision, or -1
I_CHOICE = 5  # class chosen by Python for the pending agent (-1: none)
I_NCAND = 6  # number of candidates in the feature buffer
I_NPRESENT = 7  # tasks present
I_SCHED = 8  # schedule pointer
I_COMPLETIONS = 9
I_LOSSES = 10
I_ABANDONS = 11
I_DECISIONS = 12
I_DONE = 13
I_RANDOM_DECISIONS = 14
I_EVENT_STEPS = 15
N_IST = 16

# float scalars (fst)
F_SUM_APPEAR = 0
F_TOTAL = 1
F_LAST = 2
F_FINAL = 3
N_FST = 4

# integer parameters (ip)
P_STEPS = 0
P_DMIN = 1
P_DMAX = 2
P_TRAP_PERIOD = 3
P_TRAP_PERSIST = 4
P_LAST_START = 5
P_BIN = 6
P_CLIP = 7
P_W = 8
P_H = 9
N_IP = 10

# float parameters (fp)
Q_B0 = 0
Q_RATE = 1
Q_ALPHA_T = 2
Q_BETA_P = 3
Q_ALPHA_R = 4
Q_SIGMA = 5
Q_TRAP_PROB = 6
N_FP = 7

# agent ints (ai[:, k])
A_TASK = 0
A_DEC = 1
A_ARR = 2
A_NEXT = 3
A_PRESENT = 4
A_LOST = 5
A_LOSTWIN = 6
A_HX = 7
A_HY = 8
A_DEPX = 9
A_DEPY = 10
A_PERIOD = 11
A_KIND = 12
A_COMPLEX = 13
A_EXCL = 14
A_ABANDON = 15
A_WINS = 16
A_NLOSS = 17
A_POS = 18
A_NOOPT = 19
A_NABANDON = 20
A_GEXP = 21  # Greedy uses the exact expected distance (etab) instead of the centre's
N_AI = 22

# agent floats (af[:, k])
AF_EPS = 0
AF_GAMMA = 1
AF_EARNED = 2
AF_COMMITB = 3
N_AF = 4

# task ints (ti[:, k])
T_PRESENT = 0
T_X = 1
T_Y = 2
T_CX = 3
T_CY = 4
T_APPEAR = 5
T_RESPAWN = 6
T_TRAP = 7
T_LASTMASK = 8
T_COMMITMASK = 9
T_NCOMMIT = 10
T_INST = 11
T_LASTWIN = 12
N_TI = 13

# schedule events: columns (step, type, agent-or-probe, x, y)
E_REMOVE = 0
E_RETURN = 1
E_HOME = 2
E_PROBE = 3

# scored-policy features (rows of the feature buffer)
FEATURES = (
    "bounty",  # current bounty B of the task
    "T",  # agent's learned expected time to complete it
    "P",  # agent's Simple success probability
    "Pc",  # agent's Complex product over last completers (1 if none)
    "R",  # agent's learned bounty rate for the class
    "dist",  # Manhattan distance from the agent (at home) to the task
    "committed",  # number of (other) agents committed to the task
    "age",  # steps since the task appeared
    "task",  # class index (bookkeeping, not meant as a GP terminal)
    "centre_dist",  # Manhattan distance from home to the class centre
)
N_FEAT = len(FEATURES)

BIG = np.int64(1) << np.int64(62)

# ---------------------------------------------------------------------------
# compiled engine
# ---------------------------------------------------------------------------

_jit = nb.njit(cache=True, nogil=True)
# Helpers are compiled without NRT reference counting: they never allocate,
# and with it every call would incref/decref each array argument (atomic
# operations, ~100 ns per call for a dozen arrays).
_inl = nb.njit(cache=True, nogil=True, _nrt=False)
# the tiniest ones are also inlined (numba IR level) into their callers
_tiny = nb.njit(cache=True, nogil=True, _nrt=False, inline="always")


# -- the run's random generator: xoshiro256** on a uint64[4] state array ----
# (a numpy Generator argument costs ~18 us per call of the compiled loop, which
# matters when the loop returns to Python for every scored decision)

_U5 = np.uint64(5)
_U9 = np.uint64(9)
_U7 = np.uint64(7)
_U17 = np.uint64(17)
_U45 = np.uint64(45)
_U11 = np.uint64(11)
_U64 = np.uint64(64)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53


@_tiny
def _rotl(x, k):
    return (x << k) | (x >> (_U64 - k))


@_tiny
def _next_u64(st):
    s0 = st[0]
    s1 = st[1]
    s2 = st[2]
    s3 = st[3]
    result = _rotl(s1 * _U5, _U7) * _U9
    t = s1 << _U17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, _U45)
    st[0] = s0
    st[1] = s1
    st[2] = s2
    st[3] = s3
    return result


@_tiny
def _rand(st):
    """Uniform double in [0, 1)."""
    return np.float64(_next_u64(st) >> _U11) * _INV53


@_inl
def _randn(st):
    """Standard normal (Box-Muller; one value per call)."""
    u1 = _rand(st)
    while u1 <= 0.0:
        u1 = _rand(st)
    u2 = _rand(st)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def rng_state(seed_sequence: np.random.SeedSequence) -> np.ndarray:
    """A xoshiro256** state seeded from a SeedSequence (never all zero)."""
    st = seed_sequence.generate_state(4, np.uint64)
    if not st.any():
        st[0] = np.uint64(0x9E3779B97F4A7C15)
    return st


@_tiny
def _bounty(ti, fp, c, s):
    if ti[c, T_PRESENT] == 1:
        return fp[Q_B0] + fp[Q_RATE] * (s - ti[c, T_APPEAR])
    return fp[Q_B0]


@_inl
def _acc(ist, fst, ip, fp, bins, n_classes, lo, hi):
    """Add the total bounty of steps lo..hi (state constant in between)."""
    if hi < lo:
        return
    base = n_classes * fp[Q_B0] - fp[Q_RATE] * fst[F_SUM_APPEAR]
    slope = fp[Q_RATE] * ist[I_NPRESENT]
    last_start = ip[P_LAST_START]
    bs = ip[P_BIN]
    a = lo
    while a <= hi:
        k = a // bs
        b = min(hi, (k + 1) * bs - 1)
        if a < last_start <= b:
            b = last_start - 1
        cnt = b - a + 1
        piece = cnt * base + slope * (a + b) * cnt * 0.5
        bins[k] += piece
        fst[F_TOTAL] += piece
        if a >= last_start:
            fst[F_LAST] += piece
        a = b + 1


@_tiny
def _available(ai, ti, a, c):
    if ti[c, T_PRESENT] == 0:
        return False
    if ai[a, A_EXCL] == 1 and ti[c, T_NCOMMIT] > 0:
        return False
    return True


@_tiny
def _complex_p(ti, Pc, a, c):
    mask = ti[c, T_LASTMASK]
    p = 1.0
    b = 0
    while mask != 0:
        if (mask & 1) != 0 and b != a:
            p *= Pc[a, c, b]
        mask >>= 1
        b += 1
    return p


@_tiny
def _learn_value(ai, ti, ip, fp, Tt, Ps, Pc, Rr, a, c, s):
    B = _bounty(ti, fp, c, s)
    if ai[a, A_COMPLEX] == 1:
        P = _complex_p(ti, Pc, a, c)
    else:
        P = Ps[a, c]
    T = Tt[a, c]
    if ai[a, A_ABANDON] >= 1:
        if ai[a, A_ABANDON] == 2 and ai[a, A_TASK] == c and ai[a, A_LOST] == 0:
            T = max(1.0, T - (s - ai[a, A_DEC]))
        return (B + Rr[a, c] * T) / T * P
    return B * P / T


@_inl
def _gamma_update(af, Ps, Pc, a):
    g = af[a, AF_GAMMA]
    if g > 0.0:
        C = Ps.shape[1]
        N = Pc.shape[2]
        for c in range(C):
            Ps[a, c] = (1.0 - g) * Ps[a, c] + g
            for b in range(N):
                Pc[a, c, b] = (1.0 - g) * Pc[a, c, b] + g


@_inl
def _learn_win(af, fp, Tt, Ps, Pc, a, c, t, mask):
    al = fp[Q_ALPHA_T]
    be = fp[Q_BETA_P]
    Tt[a, c] = (1.0 - al) * Tt[a, c] + al * t
    Ps[a, c] = (1.0 - be) * Ps[a, c] + be
    b = 0
    while mask != 0:
        if (mask & 1) != 0:
            Pc[a, c, b] = (1.0 - be) * Pc[a, c, b] + be
        mask >>= 1
        b += 1
    _gamma_update(af, Ps, Pc, a)


@_inl
def _learn_loss(af, fp, Ps, Pc, a, c, w):
    be = fp[Q_BETA_P]
    Ps[a, c] = (1.0 - be) * Ps[a, c]
    if w >= 0:
        Pc[a, c, w] = (1.0 - be) * Pc[a, c, w]
    _gamma_update(af, Ps, Pc, a)


@_inl
def _observe_rates(ti, fp, Rr, Rb, Rs, Ri, a, s):
    al = fp[Q_ALPHA_R]
    C = ti.shape[0]
    for c in range(C):
        if ti[c, T_PRESENT] == 0:
            continue
        B = _bounty(ti, fp, c, s)
        if Ri[a, c] == ti[c, T_INST] and s > Rs[a, c]:
            sample = (B - Rb[a, c]) / (s - Rs[a, c])
            Rr[a, c] = (1.0 - al) * Rr[a, c] + al * sample
        Ri[a, c] = ti[c, T_INST]
        Rs[a, c] = s
        Rb[a, c] = B


@_inl
def _commit(ist, ip, fp, ai, af, ti, a, c, s):
    ai[a, A_TASK] = c
    ai[a, A_DEC] = s
    ai[a, A_NOOPT] = 0
    ai[a, A_LOST] = 0
    hx = ai[a, A_HX]
    hy = ai[a, A_HY]
    ai[a, A_DEPX] = hx
    ai[a, A_DEPY] = hy
    period = ai[a, A_PERIOD]
    if ti[c, T_TRAP] == a and ip[P_TRAP_PERIOD] > period:
        period = ip[P_TRAP_PERIOD]
    d = abs(ti[c, T_X] - hx) + abs(ti[c, T_Y] - hy)
    if d < 1:
        d = 1
    first = (s // period + 1) * period
    arr = first + (d - 1) * period
    ai[a, A_ARR] = arr
    if ai[a, A_ABANDON] >= 1:
        ai[a, A_NEXT] = s + 1
    else:
        ai[a, A_NEXT] = arr
    ti[c, T_COMMITMASK] |= np.int64(1) << np.int64(a)
    ti[c, T_NCOMMIT] += 1
    af[a, AF_COMMITB] = _bounty(ti, fp, c, s)
    ist[I_DECISIONS] += 1


@_inl
def _uncommit(ai, ti, a):
    c = ai[a, A_TASK]
    if c >= 0 and ai[a, A_LOST] == 0:
        bit = np.int64(1) << np.int64(a)
        if (ti[c, T_COMMITMASK] & bit) != 0:
            ti[c, T_COMMITMASK] &= ~bit
            ti[c, T_NCOMMIT] -= 1
    ai[a, A_TASK] = -1
    ai[a, A_LOST] = 0


@_inl
def _respawn_location(ip, fp, ti, c, rng):
    sig = fp[Q_SIGMA]
    x = ti[c, T_CX]
    y = ti[c, T_CY]
    if sig > 0.0:
        x += np.int64(math.floor(sig * _randn(rng) + 0.5))
        y += np.int64(math.floor(sig * _randn(rng) + 0.5))
    if ip[P_CLIP] == 1:
        x = min(max(x, 0), ip[P_W] - 1)
        y = min(max(y, 0), ip[P_H] - 1)
    ti[c, T_X] = x
    ti[c, T_Y] = y


@_inl
def _complete(ist, fst, ip, fp, ai, af, ti, Tt, Ps, Pc, a, s, pos, rng):
    c = ai[a, A_TASK]
    N = ai.shape[0]
    if ai[a, A_ABANDON] >= 1:
        paid = _bounty(ti, fp, c, s)
    else:
        paid = af[a, AF_COMMITB]
    mask = ti[c, T_COMMITMASK]
    ti[c, T_LASTMASK] = mask
    _learn_win(af, fp, Tt, Ps, Pc, a, c, s - ai[a, A_DEC], mask)
    for b in range(N):
        if b != a and ((mask >> b) & 1) != 0:
            ai[b, A_LOST] = 1
            ai[b, A_LOSTWIN] = a
            if ai[b, A_POS] > pos:
                ai[b, A_NEXT] = s
            else:
                ai[b, A_NEXT] = s + 1
    ti[c, T_COMMITMASK] = 0
    ti[c, T_NCOMMIT] = 0
    # the task vanishes; its successor is drawn now and appears after the delay
    ti[c, T_PRESENT] = 0
    ist[I_NPRESENT] -= 1
    fst[F_SUM_APPEAR] -= ti[c, T_APPEAR]
    dmin = ip[P_DMIN]
    dmax = ip[P_DMAX]
    if dmax > dmin:
        delay = dmin + np.int64(_rand(rng) * (dmax - dmin + 1))
    else:
        delay = dmin
    ti[c, T_RESPAWN] = s + delay
    _respawn_location(ip, fp, ti, c, rng)
    if fp[Q_TRAP_PROB] > 0.0:
        if _rand(rng) < fp[Q_TRAP_PROB]:
            ti[c, T_TRAP] = np.int64(_rand(rng) * N)
        elif ip[P_TRAP_PERSIST] == 0:
            ti[c, T_TRAP] = -1
    ti[c, T_INST] += 1
    ti[c, T_LASTWIN] = a
    # the winner goes home, idle, and decides on its next turn
    ai[a, A_TASK] = -1
    ai[a, A_NEXT] = s + 1
    ai[a, A_NOOPT] = 0
    ai[a, A_WINS] += 1
    af[a, AF_EARNED] += paid
    ist[I_COMPLETIONS] += 1


@_inl
def _pickable(ai, ti, a, c, free_only):
    if free_only:
        return ti[c, T_PRESENT] == 1 and ti[c, T_NCOMMIT] == 0
    return _available(ai, ti, a, c)


@_inl
def _pick_random(ai, ti, a, free_only, rng):
    C = ti.shape[0]
    n = 0
    for c in range(C):
        if _pickable(ai, ti, a, c, free_only):
            n += 1
    if n == 0:
        return -1
    k = np.int64(_rand(rng) * n)
    for c in range(C):
        if _pickable(ai, ti, a, c, free_only):
            if k == 0:
                return c
            k -= 1
    return -1


@_inl
def _pick_auction(ai, ti, fp, Tt, Ps, work, a, s):
    """Greedy pairing of the idle auction agents with the free tasks: the
    (agent, task) pair of highest B*P/T is matched first, both are removed,
    and so on; returns agent a's task (-1 if it gets none)."""
    N = ai.shape[0]
    C = ti.shape[0]
    # work[:N] marks matched agents, work[N:N+C] matched tasks
    for k in range(N + C):
        work[k] = 0
    while True:
        best = -np.inf
        bi = -1
        bc = -1
        for i in range(N):
            if work[i] == 1 or ai[i, A_PRESENT] == 0 or ai[i, A_TASK] >= 0:
                continue
            if ai[i, A_KIND] != K_AUCTION:
                continue
            for c in range(C):
                if work[N + c] == 1 or ti[c, T_PRESENT] == 0 or ti[c, T_NCOMMIT] > 0:
                    continue
                v = _bounty(ti, fp, c, s) * Ps[i, c] / Tt[i, c]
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


@_tiny
def _expected_abs(etab, a):
    """E|a + round(sigma Z)| from the table (index a + L, clamped)."""
    L = (etab.shape[0] - 1) // 2
    k = a + L
    if k < 0:
        return -a  # far outside the table the noise no longer matters
    if k >= etab.shape[0]:
        return a
    return etab[k]


@_inl
def _choose(ai, af, ti, ip, fp, Tt, Ps, Pc, Rr, work, etab, a, s, rng, ist):
    kind = ai[a, A_KIND]
    if kind == K_RANDOM:
        return _pick_random(ai, ti, a, False, rng)
    if kind == K_RANDOM_FREE:
        return _pick_random(ai, ti, a, True, rng)
    eps = af[a, AF_EPS]
    if eps > 0.0 and _rand(rng) < eps:
        ist[I_RANDOM_DECISIONS] += 1
        return _pick_random(ai, ti, a, False, rng)
    if kind == K_AUCTION:
        return _pick_auction(ai, ti, fp, Tt, Ps, work, a, s)
    C = ti.shape[0]
    best = -np.inf
    bc = -1
    if kind == K_GREEDY:
        hx = ai[a, A_HX]
        hy = ai[a, A_HY]
        for c in range(C):
            if not _available(ai, ti, a, c):
                continue
            if ai[a, A_GEXP] == 1:
                d = _expected_abs(etab, ti[c, T_CX] - hx) + _expected_abs(etab, ti[c, T_CY] - hy)
            else:
                d = abs(ti[c, T_CX] - hx) + abs(ti[c, T_CY] - hy)
            if d < 1:
                d = 1
            v = _bounty(ti, fp, c, s) / d
            if v > best:
                best = v
                bc = c
        return bc
    # K_LEARN
    for c in range(C):
        if not _available(ai, ti, a, c):
            continue
        v = _learn_value(ai, ti, ip, fp, Tt, Ps, Pc, Rr, a, c, s)
        if v > best:
            best = v
            bc = c
    return bc


@_inl
def _fill_features(ai, ti, fp, Tt, Ps, Pc, Rr, feat, cand, a, s):
    C = ti.shape[0]
    hx = ai[a, A_HX]
    hy = ai[a, A_HY]
    n = 0
    for c in range(C):
        if not _available(ai, ti, a, c):
            continue
        cand[n] = c
        feat[0, n] = _bounty(ti, fp, c, s)
        feat[1, n] = Tt[a, c]
        feat[2, n] = Ps[a, c]
        feat[3, n] = _complex_p(ti, Pc, a, c)
        feat[4, n] = Rr[a, c]
        feat[5, n] = abs(ti[c, T_X] - hx) + abs(ti[c, T_Y] - hy)
        nc = ti[c, T_NCOMMIT]
        if (ti[c, T_COMMITMASK] >> a) & 1:
            nc -= 1
        feat[6, n] = nc
        feat[7, n] = s - ti[c, T_APPEAR]
        feat[8, n] = c
        feat[9, n] = abs(ti[c, T_CX] - hx) + abs(ti[c, T_CY] - hy)
        n += 1
    return n


@_inl
def _agent_pos(ai, ti, ip, a, s):
    """Position of agent a at the start of step s (before it acts)."""
    c = ai[a, A_TASK]
    if c < 0 or ai[a, A_LOST] == 1 or ai[a, A_PRESENT] == 0:
        return ai[a, A_HX], ai[a, A_HY]
    # moves made on steps dec+1 .. s-1 that are multiples of the period
    period = ai[a, A_PERIOD]
    if ti[c, T_TRAP] == a:
        period = max(period, ip[P_TRAP_PERIOD])
    hx = ai[a, A_DEPX]
    hy = ai[a, A_DEPY]
    dec = ai[a, A_DEC]
    m = 0
    if s - 1 >= dec + 1:
        m = (s - 1) // period - dec // period
    dx = ti[c, T_X] - hx
    dy = ti[c, T_Y] - hy
    if m <= abs(dx):
        return hx + (m if dx >= 0 else -m), hy
    m2 = min(m - abs(dx), abs(dy))
    return ti[c, T_X], hy + (m2 if dy >= 0 else -m2)


@_inl
def _turn(ist, fst, ip, fp, ai, af, ti, Tt, Ps, Pc, Rr, Rb, Rs, Ri, feat, cand, work, etab, a, s, pos, rng):
    """One agent's turn.  Returns 1 when a scored decision is needed."""
    c = ai[a, A_TASK]
    if c < 0:
        if ai[a, A_NEXT] > s:
            return 0
        kind = ai[a, A_KIND]
        if ai[a, A_ABANDON] >= 1 or kind == K_SCORED:
            _observe_rates(ti, fp, Rr, Rb, Rs, Ri, a, s)
        if kind == K_SCORED:
            eps = af[a, AF_EPS]
            if eps > 0.0 and _rand(rng) < eps:
                ist[I_RANDOM_DECISIONS] += 1
                ch = _pick_random(ai, ti, a, False, rng)
                if ch < 0:
                    ai[a, A_NOOPT] = 1
                else:
                    _commit(ist, ip, fp, ai, af, ti, a, ch, s)
                return 0
            n = _fill_features(ai, ti, fp, Tt, Ps, Pc, Rr, feat, cand, a, s)
            if n == 0:
                ai[a, A_NOOPT] = 1
                return 0
            ist[I_NCAND] = n
            return 1
        ch = _choose(ai, af, ti, ip, fp, Tt, Ps, Pc, Rr, work, etab, a, s, rng, ist)
        if ch < 0:
            ai[a, A_NOOPT] = 1
        else:
            _commit(ist, ip, fp, ai, af, ti, a, ch, s)
        return 0
    if ai[a, A_LOST] == 1:
        if ai[a, A_NEXT] > s:
            return 0
        _learn_loss(af, fp, Ps, Pc, a, c, ai[a, A_LOSTWIN])
        ai[a, A_LOST] = 0
        ai[a, A_TASK] = -1
        ai[a, A_NEXT] = s + 1
        ai[a, A_NOOPT] = 0
        ai[a, A_NLOSS] += 1
        ist[I_LOSSES] += 1
        return 0
    if ai[a, A_ARR] == s:
        _complete(ist, fst, ip, fp, ai, af, ti, Tt, Ps, Pc, a, s, pos, rng)
        return 0
    if ai[a, A_ABANDON] >= 1:
        ai[a, A_NEXT] = s + 1
        vcur = _learn_value(ai, ti, ip, fp, Tt, Ps, Pc, Rr, a, c, s)
        C = ti.shape[0]
        best = vcur
        bc = -1
        for k in range(C):
            if k == c or not _available(ai, ti, a, k):
                continue
            v = _learn_value(ai, ti, ip, fp, Tt, Ps, Pc, Rr, a, k, s)
            if v > best:
                best = v
                bc = k
        if bc >= 0:
            # abandon: back home (the original's ResetJumpship) and start over
            _uncommit(ai, ti, a)
            ai[a, A_NABANDON] += 1
            ist[I_ABANDONS] += 1
            _commit(ist, ip, fp, ai, af, ti, a, bc, s)
    return 0


@_inl
def _apply_event(ist, ai, ti, sched, probe_a, probe_t, ip, fp, k, s):
    typ = sched[k, 1]
    a = sched[k, 2]
    if typ == E_REMOVE:
        if ai[a, A_PRESENT] == 1:
            _uncommit(ai, ti, a)
            ai[a, A_PRESENT] = 0
            ai[a, A_NOOPT] = 0
    elif typ == E_RETURN:
        if ai[a, A_PRESENT] == 0:
            ai[a, A_PRESENT] = 1
            ai[a, A_TASK] = -1
            ai[a, A_LOST] = 0
            ai[a, A_NEXT] = s
            ai[a, A_NOOPT] = 0
    elif typ == E_HOME:
        ai[a, A_HX] = sched[k, 3]
        ai[a, A_HY] = sched[k, 4]
    elif typ == E_PROBE:
        p = a
        N = ai.shape[0]
        for b in range(N):
            x, y = _agent_pos(ai, ti, ip, b, s)
            probe_a[p, b, 0] = ai[b, A_PRESENT]
            probe_a[p, b, 1] = ai[b, A_HX]
            probe_a[p, b, 2] = ai[b, A_HY]
            probe_a[p, b, 3] = x
            probe_a[p, b, 4] = y
            probe_a[p, b, 5] = ai[b, A_TASK] if ai[b, A_LOST] == 0 else -1
            probe_a[p, b, 6] = ai[b, A_WINS]
            probe_a[p, b, 7] = ai[b, A_NLOSS]
        C = ti.shape[0]
        for c in range(C):
            probe_t[p, c, 0] = ti[c, T_PRESENT]
            probe_t[p, c, 1] = ti[c, T_X]
            probe_t[p, c, 2] = ti[c, T_Y]
            probe_t[p, c, 3] = _bounty(ti, fp, c, s)
            probe_t[p, c, 4] = ti[c, T_TRAP]


@_jit
def _run(ist, fst, ip, fp, ai, af, ti, Tt, Ps, Pc, Rr, Rb, Rs, Ri, sched, bins, feat, cand, perm,
         work, etab, probe_a, probe_t, rng):
    """Advance the world until the horizon (returns 0) or until a scored agent
    must decide (returns 1; features are in feat[:, :ist[I_NCAND]], classes in
    cand).  Call again with ist[I_CHOICE] set to resume."""
    N = ai.shape[0]
    C = ti.shape[0]
    steps = ip[P_STEPS]
    E = sched.shape[0]
    if ist[I_DONE] == 1:
        return 0
    while True:
        if ist[I_INSTEP] == 0:
            sp = ist[I_STEP]
            # next event step
            s = BIG
            for a in range(N):
                if ai[a, A_PRESENT] == 1 and ai[a, A_NOOPT] == 0:
                    if ai[a, A_NEXT] < s:
                        s = ai[a, A_NEXT]
            for c in range(C):
                if ti[c, T_PRESENT] == 0 and ti[c, T_RESPAWN] < s:
                    s = ti[c, T_RESPAWN]
            if ist[I_SCHED] < E and sched[ist[I_SCHED], 0] < s:
                s = sched[ist[I_SCHED], 0]
            if s <= sp:
                s = sp + 1
            if s >= steps:
                _acc(ist, fst, ip, fp, bins, C, sp + 1, steps - 1)
                fst[F_FINAL] = C * fp[Q_B0] + fp[Q_RATE] * (ist[I_NPRESENT] * (steps - 1) - fst[F_SUM_APPEAR])
                ist[I_STEP] = steps - 1
                ist[I_DONE] = 1
                return 0
            _acc(ist, fst, ip, fp, bins, C, sp + 1, s - 1)
            # respawns happen at the start of the step
            for c in range(C):
                if ti[c, T_PRESENT] == 0 and ti[c, T_RESPAWN] <= s:
                    ti[c, T_PRESENT] = 1
                    ti[c, T_APPEAR] = s
                    ist[I_NPRESENT] += 1
                    fst[F_SUM_APPEAR] += s
            while ist[I_SCHED] < E and sched[ist[I_SCHED], 0] <= s:
                _apply_event(ist, ai, ti, sched, probe_a, probe_t, ip, fp, ist[I_SCHED], s)
                ist[I_SCHED] += 1
            # random order of the present agents
            n = 0
            for a in range(N):
                if ai[a, A_PRESENT] == 1:
                    perm[n] = a
                    n += 1
                else:
                    ai[a, A_POS] = -1
            for i in range(n - 1, 0, -1):
                j = np.int64(_rand(rng) * (i + 1))
                tmp = perm[i]
                perm[i] = perm[j]
                perm[j] = tmp
            for i in range(n):
                ai[perm[i], A_POS] = i
            ist[I_NPERM] = n
            ist[I_POS] = 0
            ist[I_EVENT_STEPS] += 1
            ist[I_STEP] = s
            ist[I_INSTEP] = 1
        else:
            s = ist[I_STEP]
            a = ist[I_PENDING]
            if a >= 0:
                ch = ist[I_CHOICE]
                if ch >= 0:
                    _commit(ist, ip, fp, ai, af, ti, a, ch, s)
                else:
                    ai[a, A_NOOPT] = 1
                ist[I_PENDING] = -1
                ist[I_POS] += 1
        n = ist[I_NPERM]
        while ist[I_POS] < n:
            pos = ist[I_POS]
            a = perm[pos]
            # an agent with nothing to do this step is skipped without a call:
            # idle agents that found no task keep a stale A_NEXT <= s
            if ai[a, A_NEXT] > s:
                ist[I_POS] += 1
                continue
            if _turn(ist, fst, ip, fp, ai, af, ti, Tt, Ps, Pc, Rr, Rb, Rs, Ri, feat, cand, work, etab, a, s, pos, rng) == 1:
                ist[I_PENDING] = a
                return 1
            ist[I_POS] += 1
        _acc(ist, fst, ip, fp, bins, C, s, s)
        ist[I_INSTEP] = 0


# ---------------------------------------------------------------------------
# Python driver
# ---------------------------------------------------------------------------


@dataclass
class RunResult:
    """Outcome of one run.  ``series`` is the mean total bounty per bin of
    ``bin_size`` steps (the last bin may be shorter).  ``T``, ``P`` (N x C),
    ``Pc`` (N x C x N) and ``R`` are the agents' final tables.

    ``probes`` (when ``probe_steps`` were given): ``"agents"[k, a]`` =
    (present, home x, home y, x, y, task or -1, wins, losses) and
    ``"tasks"[k, c]`` = (present, x, y, bounty, trapped agent or -1) at the
    start of step ``probe_steps[k]`` (after respawns and schedule changes,
    before anyone acts)."""

    method: str
    experiment: str
    seed: int
    steps: int
    bin_size: int
    series: np.ndarray
    mean_total_bounty: float
    last10_total_bounty: float
    final_total_bounty: float
    completions: int
    losses: int
    abandons: int
    decisions: int
    random_decisions: int
    event_steps: int  # steps the engine actually processed (the rest are skipped)
    wins: np.ndarray
    agent_losses: np.ndarray
    earned: np.ndarray
    T: np.ndarray
    P: np.ndarray
    Pc: np.ndarray
    R: np.ndarray
    task_centres: np.ndarray
    probes: dict[str, np.ndarray] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "experiment": self.experiment,
            "seed": self.seed,
            "steps": self.steps,
            "mean_total_bounty": self.mean_total_bounty,
            "last10_total_bounty": self.last10_total_bounty,
            "final_total_bounty": self.final_total_bounty,
            "completions": self.completions,
            "losses": self.losses,
            "abandons": self.abandons,
            "decisions": self.decisions,
        }


def _schedule(cfg: BountyConfig) -> np.ndarray:
    rows: list[tuple[int, int, int, int, int]] = []
    for a, s0, s1 in cfg.absences:
        if s0 < cfg.steps and s1 > s0:
            rows.append((s0, E_REMOVE, a, 0, 0))
            if s1 < cfg.steps:
                rows.append((s1, E_RETURN, a, 0, 0))
    for s, a, x, y in cfg.home_changes:
        if s < cfg.steps:
            rows.append((s, E_HOME, a, x, y))
    for p, s in enumerate(cfg.probe_steps):
        rows.append((s, E_PROBE, p, 0, 0))
    rows.sort(key=lambda r: (r[0], r[1] == E_PROBE, r[1]))
    if not rows:
        return np.zeros((0, 5), np.int64)
    return np.asarray(rows, dtype=np.int64)


def expected_abs_table(sigma: float, reach: int) -> np.ndarray:
    """``E|a + floor(sigma Z + 0.5)|`` for ``a`` in ``[-reach, reach]`` (Z standard
    normal): the expected distance along one axis from a home to a task of a
    class whose centre is ``a`` cells away, given the respawn noise."""
    a = np.arange(-reach, reach + 1, dtype=np.float64)
    if sigma <= 0:
        return np.abs(a)
    from math import erf, sqrt

    kmax = int(np.ceil(9 * sigma)) + 1
    k = np.arange(-kmax, kmax + 1, dtype=np.float64)
    cdf = np.array([0.5 * (1 + erf(x / (sigma * sqrt(2)))) for x in np.append(k - 0.5, k[-1] + 0.5)])
    p = np.diff(cdf)
    p /= p.sum()
    return np.abs(a[:, None] + k[None, :]) @ p


def _round_half_up(x: np.ndarray) -> np.ndarray:
    return np.floor(x + 0.5).astype(np.int64)


class _Engine:
    """Holds the arrays of one run; ``advance`` drives the compiled loop."""

    def __init__(self, cfg: BountyConfig, method: "MethodSpec", seed: int):
        self.cfg = cfg
        self.method = method
        self.seed = int(seed)
        N = cfg.n_agents
        C = cfg.n_classes
        world_ss, dyn_ss = np.random.SeedSequence(self.seed).spawn(2)
        wrng = np.random.default_rng(world_ss)
        self.rng = rng_state(dyn_ss)  # the compiled loop's generator

        if cfg.task_centres is not None:
            centres = np.asarray(cfg.task_centres, dtype=np.int64).reshape(C, 2)
        else:
            centres = np.stack(
                [wrng.integers(0, cfg.width, C), wrng.integers(0, cfg.height, C)], axis=1
            ).astype(np.int64)
        if cfg.spawn_sigma > 0:
            loc = centres + _round_half_up(cfg.spawn_sigma * wrng.standard_normal((C, 2)))
        else:
            loc = centres.copy()
        if cfg.clip_to_grid:
            loc[:, 0] = np.clip(loc[:, 0], 0, cfg.width - 1)
            loc[:, 1] = np.clip(loc[:, 1], 0, cfg.height - 1)
        traps = np.full(C, -1, np.int64)
        if cfg.trap_prob > 0:
            hit = wrng.random(C) < cfg.trap_prob
            who = wrng.integers(0, N, C)
            traps[hit] = who[hit]
        self.centres = centres

        self.ist = np.zeros(N_IST, np.int64)
        self.ist[I_STEP] = -1
        self.ist[I_PENDING] = -1
        self.ist[I_NPRESENT] = C
        self.fst = np.zeros(N_FST, np.float64)
        self.ip = np.zeros(N_IP, np.int64)
        self.ip[P_STEPS] = cfg.steps
        self.ip[P_DMIN], self.ip[P_DMAX] = cfg.respawn_delay
        self.ip[P_TRAP_PERIOD] = cfg.trap_period
        self.ip[P_TRAP_PERSIST] = int(cfg.trap_persist)
        self.ip[P_LAST_START] = cfg.last_start
        self.ip[P_BIN] = cfg.bin_size
        self.ip[P_CLIP] = int(cfg.clip_to_grid)
        self.ip[P_W] = cfg.width
        self.ip[P_H] = cfg.height
        self.fp = np.zeros(N_FP, np.float64)
        self.fp[Q_B0] = cfg.bounty_start
        self.fp[Q_RATE] = cfg.bounty_rate
        self.fp[Q_ALPHA_T] = cfg.alpha_t
        self.fp[Q_BETA_P] = cfg.beta_p
        self.fp[Q_ALPHA_R] = cfg.alpha_r
        self.fp[Q_SIGMA] = cfg.spawn_sigma
        self.fp[Q_TRAP_PROB] = cfg.trap_prob

        ai = np.zeros((N, N_AI), np.int64)
        af = np.zeros((N, N_AF), np.float64)
        ai[:, A_TASK] = -1
        ai[:, A_PRESENT] = 1
        ai[:, A_LOSTWIN] = -1
        ai[:, A_NEXT] = 0
        ai[:, A_PERIOD] = cfg.periods()
        homes = np.asarray(cfg.homes, dtype=np.int64).reshape(N, 2)
        ai[:, A_HX] = homes[:, 0]
        ai[:, A_HY] = homes[:, 1]
        kind, cplx, excl, aband, eps, gamma = method.engine_flags()
        gexp = int(getattr(method, "greedy_time", "centre") == "expected")
        for a, role in enumerate(cfg.roles()):
            if role == "random-free":
                ai[a, A_KIND] = K_RANDOM_FREE
                ai[a, A_EXCL] = 1
            else:
                ai[a, A_KIND] = kind
                ai[a, A_COMPLEX] = cplx
                ai[a, A_EXCL] = excl
                ai[a, A_ABANDON] = aband
                ai[a, A_GEXP] = gexp
                af[a, AF_EPS] = eps
                af[a, AF_GAMMA] = gamma
        self.ai, self.af = ai, af

        ti = np.zeros((C, N_TI), np.int64)
        ti[:, T_PRESENT] = 1
        ti[:, T_X] = loc[:, 0]
        ti[:, T_Y] = loc[:, 1]
        ti[:, T_CX] = centres[:, 0]
        ti[:, T_CY] = centres[:, 1]
        ti[:, T_TRAP] = traps
        ti[:, T_LASTWIN] = -1
        self.ti = ti

        self.Tt = np.ones((N, C), np.float64)
        self.Ps = np.ones((N, C), np.float64)
        self.Pc = np.ones((N, C, N), np.float64)
        self.Rr = np.ones((N, C), np.float64)  # R = 1 initially, like T and P
        self.Rb = np.zeros((N, C), np.float64)
        self.Rs = np.zeros((N, C), np.int64)
        self.Ri = np.full((N, C), -1, np.int64)
        self.sched = _schedule(cfg)
        n_bins = -(-cfg.steps // cfg.bin_size)
        self.bins = np.zeros(n_bins, np.float64)
        self.feat = np.zeros((N_FEAT, C), np.float64)
        self.cand = np.zeros(C, np.int64)
        self.perm = np.zeros(N, np.int64)
        self.work = np.zeros(N + C, np.int64)
        self.etab = expected_abs_table(cfg.spawn_sigma, cfg.width + cfg.height)
        n_probe = max(1, len(cfg.probe_steps))
        self.probe_a = np.zeros((n_probe, N, 8), np.int64)
        self.probe_t = np.zeros((n_probe, C, 5), np.float64)
        # views of the feature buffer, one dict per candidate count
        self._views = [
            {name: self.feat[k, :n] for k, name in enumerate(FEATURES)} for n in range(C + 1)
        ]

    def _call(self) -> int:
        return _run(self.ist, self.fst, self.ip, self.fp, self.ai, self.af, self.ti, self.Tt, self.Ps,
                    self.Pc, self.Rr, self.Rb, self.Rs, self.Ri, self.sched, self.bins, self.feat,
                    self.cand, self.perm, self.work, self.etab, self.probe_a, self.probe_t, self.rng)

    def run(self) -> None:
        status = self._call()
        if status == 0:
            return
        score = self.method.scorer
        if score is None:
            raise RuntimeError("scored policy without a scoring function")
        views = self._views
        ist = self.ist
        cand = self.cand
        while status == 1:
            n = int(ist[I_NCAND])
            # who decides, one entry per task like every feature: per-agent policies use it
            views[n]["agent"] = np.full(n, ist[I_PENDING], dtype=np.float64)
            sc = score(views[n])
            k = _argmax(sc, n)
            ist[I_CHOICE] = cand[k]
            status = self._call()

    def result(self, experiment: str) -> RunResult:
        cfg = self.cfg
        counts = np.full(self.bins.shape, cfg.bin_size, np.float64)
        rem = cfg.steps - (len(self.bins) - 1) * cfg.bin_size
        counts[-1] = rem
        last_n = cfg.steps - cfg.last_start
        probes: dict[str, np.ndarray] = {}
        if cfg.probe_steps:
            probes = {"steps": np.asarray(cfg.probe_steps), "agents": self.probe_a.copy(),
                      "tasks": self.probe_t.copy()}
        return RunResult(
            method=self.method.name,
            experiment=experiment,
            seed=self.seed,
            steps=cfg.steps,
            bin_size=cfg.bin_size,
            series=self.bins / counts,
            mean_total_bounty=float(self.fst[F_TOTAL] / cfg.steps),
            last10_total_bounty=float(self.fst[F_LAST] / last_n),
            final_total_bounty=float(self.fst[F_FINAL]),
            completions=int(self.ist[I_COMPLETIONS]),
            losses=int(self.ist[I_LOSSES]),
            abandons=int(self.ist[I_ABANDONS]),
            decisions=int(self.ist[I_DECISIONS]),
            random_decisions=int(self.ist[I_RANDOM_DECISIONS]),
            event_steps=int(self.ist[I_EVENT_STEPS]),
            wins=self.ai[:, A_WINS].copy(),
            agent_losses=self.ai[:, A_NLOSS].copy(),
            earned=self.af[:, AF_EARNED].copy(),
            T=self.Tt.copy(),
            P=self.Ps.copy(),
            Pc=self.Pc.copy(),
            R=self.Rr.copy(),
            task_centres=self.centres.copy(),
            probes=probes,
        )


def _argmax(sc: Any, n: int) -> int:
    """Index of the highest score (first on ties; NaN never wins)."""
    arr = np.asarray(sc, dtype=np.float64)
    if arr.ndim == 0:
        return 0  # a constant score: every task ties, take the first
    if arr.shape != (n,):
        arr = np.broadcast_to(arr, (n,))
    k = int(arr.argmax())
    if arr[k] != arr[k]:  # NaN present: argmax stops at the first NaN
        clean = np.where(np.isnan(arr), -np.inf, arr)
        k = int(clean.argmax())
    return k


def simulate(cfg: BountyConfig, method: "MethodSpec | str", seed: int = 0,
             experiment: str | None = None) -> RunResult:
    """Run one seed of ``method`` in the world ``cfg``."""
    from .methods import get_method

    spec = get_method(method) if isinstance(method, str) else method
    eng = _Engine(cfg, spec, seed)
    eng.run()
    return eng.result(experiment or cfg.name)


def warmup() -> float:
    """Compile (or load from the numba cache) the engine; returns seconds."""
    import time

    from .methods import MethodSpec

    t0 = time.perf_counter()
    cfg = BountyConfig(steps=50, n_classes=3)
    simulate(cfg, MethodSpec(name="warmup", kind="learn"), 0)
    return time.perf_counter() - t0
