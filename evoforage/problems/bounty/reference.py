"""A plain-Python stepper of the bounty world: the test oracle of the compiled engine.

Same rules as :mod:`.loop` (which states them) and the same random draws from the same
generators in the same order, but written the direct way: every step is visited, agents carry
their position and walk it cell by cell, an agent arrives when it stands on its task after a
move step, committed agents are sets, and the total bounty of a step is summed class by class.
Nothing of the compiled engine's bookkeeping (next-turn steps, skipped steps summed in closed
form, bit masks, resumable steps) is used, so agreement bit for bit is a check of that
bookkeeping.  The world's first draw (task centres, locations, traps; :func:`.layout.draw_world`)
is shared; the dynamics generator is :class:`.random_stream.PyXoshiro`.

Only for short horizons (a few thousand steps): it runs at Python speed.  The sums of the total
bounty are exact (and equal to the compiled engine's) when the bounty's start value and rate are
integers, as in every experiment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .config import BountyConfig
from .layout import N_PROBE_AGENT, N_PROBE_TASK, draw_world, expected_abs_table
from .methods import (
    FEATURES,
    K_AUCTION,
    K_GREEDY,
    K_RANDOM,
    K_RANDOM_FREE,
    K_SCORED,
    MethodSpec,
    choice_index,
    get_method,
)
from .random_stream import PyXoshiro
from .simulator import RunResult


@dataclass
class _Agent:
    home: tuple[int, int]
    period: int
    kind: int
    complex: bool
    exclusive: bool
    abandon: int  # 0 no, 1 yes, 2 valuing the pursued task by its remaining time
    greedy_expected: bool
    epsilon: float
    gamma: float
    pos: tuple[int, int] = (0, 0)
    present: bool = True
    task: int = -1  # -1: idle
    lost: bool = False  # its task was completed by another agent; not noticed yet
    lost_to: int = -1
    decided: int = 0
    walk_period: int = 1
    ready_from: int = 0  # an idle agent decides on its turns from this step on
    no_option: bool = False  # idle, found nothing: waits for something to happen
    commit_bounty: float = 0.0
    wins: int = 0
    losses: int = 0
    earned: float = 0.0


@dataclass
class _Task:
    centre: tuple[int, int]
    loc: tuple[int, int]
    trapped: int
    present: bool = True
    appeared: int = 0
    respawn_at: int = 0
    committed: set[int] = field(default_factory=set)
    last_committed: set[int] = field(default_factory=set)
    instance: int = 0


class ReferenceWorld:
    """One run, stepped one step at a time in plain Python."""

    def __init__(self, cfg: BountyConfig, method: MethodSpec | str, seed: int = 0):
        self.cfg = cfg
        self.method = get_method(method) if isinstance(method, str) else method
        self.seed = int(seed)
        N, C = cfg.n_agents, cfg.n_classes
        world = draw_world(cfg, self.seed)
        self.centres = world.centres
        self.rng = PyXoshiro(world.rng.copy())
        kind, cplx, excl, aband, eps, gamma = self.method.engine_flags()
        gexp = self.method.greedy_time == "expected"
        self.agents: list[_Agent] = []
        for a, (role, period) in enumerate(zip(cfg.roles(), cfg.periods())):
            home = tuple(int(v) for v in cfg.homes[a])
            if role == "random-free":
                agent = _Agent(home, period, K_RANDOM_FREE, False, True, 0, False, 0.0, 0.0)
            else:
                agent = _Agent(home, period, kind, bool(cplx), bool(excl), aband, gexp, eps, gamma)
            agent.pos = home
            self.agents.append(agent)
        self.tasks = [_Task((int(world.centres[c, 0]), int(world.centres[c, 1])),
                            (int(world.locations[c, 0]), int(world.locations[c, 1])),
                            int(world.traps[c])) for c in range(C)]
        self.T = np.ones((N, C))
        self.P = np.ones((N, C))
        self.Pc = np.ones((N, C, N))
        self.R = np.ones((N, C))
        self.rate_seen: dict[tuple[int, int], tuple[int, int, float]] = {}  # (instance, step, B)
        self.etab = expected_abs_table(cfg.spawn_sigma, cfg.width + cfg.height)
        self.events = self._events()
        n_bins = -(-cfg.steps // cfg.bin_size)
        self.bins = np.zeros(n_bins)
        self.total = 0.0
        self.last = 0.0
        self.final = 0.0
        self.counts = dict(completions=0, losses=0, abandons=0, decisions=0,
                           random_decisions=0, event_steps=0)
        n_probe = max(1, len(cfg.probe_steps))
        self.probe_agents = np.zeros((n_probe, N, N_PROBE_AGENT), np.int64)
        self.probe_tasks = np.zeros((n_probe, C, N_PROBE_TASK))

    # -- schedule ------------------------------------------------------------
    def _events(self) -> dict[int, list[tuple]]:
        """Per step, in order: removals, returns, home changes, probes."""
        cfg = self.cfg
        kinds: list[list[tuple]] = [[], [], [], []]
        for a, s0, s1 in cfg.absences:
            if s0 < cfg.steps and s1 > s0:
                kinds[0].append((s0, "remove", a))
                if s1 < cfg.steps:
                    kinds[1].append((s1, "return", a))
        for s, a, x, y in cfg.home_changes:
            if s < cfg.steps:
                kinds[2].append((s, "home", a, (x, y)))
        for p, s in enumerate(cfg.probe_steps):
            kinds[3].append((s, "probe", p))
        out: dict[int, list[tuple]] = {}
        for group in kinds:
            for ev in group:
                out.setdefault(ev[0], []).append(ev)
        return out

    def _apply(self, ev: tuple, s: int) -> None:
        what, a = ev[1], ev[2]
        if what == "remove":
            agent = self.agents[a]
            if agent.present:
                if agent.task >= 0 and not agent.lost:
                    self.tasks[agent.task].committed.discard(a)
                agent.task, agent.lost, agent.present, agent.no_option = -1, False, False, False
                agent.pos = agent.home
        elif what == "return":
            agent = self.agents[a]
            if not agent.present:
                agent.present, agent.task, agent.lost, agent.no_option = True, -1, False, False
                agent.ready_from = s
                agent.pos = agent.home
        elif what == "home":
            agent = self.agents[a]
            agent.home = ev[3]
            if agent.task < 0 or agent.lost or not agent.present:
                agent.pos = agent.home  # idle agents are at home; walkers carry on
        else:
            self._probe(a, s)

    def _probe(self, p: int, s: int) -> None:
        for b, agent in enumerate(self.agents):
            walking = agent.present and agent.task >= 0 and not agent.lost
            x, y = agent.pos if walking else agent.home
            self.probe_agents[p, b] = (int(agent.present), agent.home[0], agent.home[1], x, y,
                                       agent.task if not agent.lost else -1, agent.wins,
                                       agent.losses)
        for c, task in enumerate(self.tasks):
            self.probe_tasks[p, c] = (int(task.present), task.loc[0], task.loc[1],
                                      self.bounty(c, s), task.trapped)

    # -- the world's quantities ---------------------------------------------
    def bounty(self, c: int, s: int) -> float:
        task = self.tasks[c]
        if task.present:
            return self.cfg.bounty_start + self.cfg.bounty_rate * (s - task.appeared)
        return self.cfg.bounty_start

    def total_bounty(self, s: int) -> float:
        return sum(self.bounty(c, s) for c in range(len(self.tasks)))

    def available(self, a: int, c: int) -> bool:
        task = self.tasks[c]
        return task.present and not (self.agents[a].exclusive and task.committed)

    def complex_p(self, a: int, c: int) -> float:
        p = 1.0
        for b in sorted(self.tasks[c].last_committed):
            if b != a:
                p *= self.Pc[a, c, b]
        return p

    def value(self, a: int, c: int, s: int) -> float:
        agent = self.agents[a]
        B = self.bounty(c, s)
        P = self.complex_p(a, c) if agent.complex else self.P[a, c]
        T = self.T[a, c]
        if agent.abandon:
            if agent.abandon == 2 and agent.task == c and not agent.lost:
                T = max(1.0, T - (s - agent.decided))
            return (B + self.R[a, c] * T) / T * P
        return B * P / T

    # -- learning ------------------------------------------------------------
    def _drift(self, a: int) -> None:
        g = self.agents[a].gamma
        if g > 0.0:
            self.P[a] = (1.0 - g) * self.P[a] + g
            self.Pc[a] = (1.0 - g) * self.Pc[a] + g

    def _learn_win(self, a: int, c: int, t: int, committed: set[int]) -> None:
        al, be = self.cfg.alpha_t, self.cfg.beta_p
        self.T[a, c] = (1.0 - al) * self.T[a, c] + al * t
        self.P[a, c] = (1.0 - be) * self.P[a, c] + be
        for b in committed:
            self.Pc[a, c, b] = (1.0 - be) * self.Pc[a, c, b] + be
        self._drift(a)

    def _learn_loss(self, a: int, c: int, winner: int) -> None:
        be = self.cfg.beta_p
        self.P[a, c] = (1.0 - be) * self.P[a, c]
        if winner >= 0:
            self.Pc[a, c, winner] = (1.0 - be) * self.Pc[a, c, winner]
        self._drift(a)

    def _observe_rates(self, a: int, s: int) -> None:
        al = self.cfg.alpha_r
        for c, task in enumerate(self.tasks):
            if not task.present:
                continue
            B = self.bounty(c, s)
            seen = self.rate_seen.get((a, c))
            if seen is not None and seen[0] == task.instance and s > seen[1]:
                sample = (B - seen[2]) / (s - seen[1])
                self.R[a, c] = (1.0 - al) * self.R[a, c] + al * sample
            self.rate_seen[(a, c)] = (task.instance, s, B)

    # -- choices -------------------------------------------------------------
    def _random_task(self, a: int, free_only: bool) -> int:
        if free_only:
            cands = [c for c, t in enumerate(self.tasks) if t.present and not t.committed]
        else:
            cands = [c for c in range(len(self.tasks)) if self.available(a, c)]
        if not cands:
            return -1
        return cands[int(self.rng.uniform() * len(cands))]

    def _auction(self, a: int, s: int) -> int:
        bidders = [i for i, ag in enumerate(self.agents)
                   if ag.present and ag.task < 0 and ag.kind == K_AUCTION]
        free = [c for c, t in enumerate(self.tasks) if t.present and not t.committed]
        while True:
            best, pair = -math.inf, None
            for i in bidders:
                for c in free:
                    v = self.bounty(c, s) * self.P[i, c] / self.T[i, c]
                    if v > best:
                        best, pair = v, (i, c)
            if pair is None:
                return -1
            if pair[0] == a:
                return pair[1]
            bidders.remove(pair[0])
            free.remove(pair[1])

    def _expected_abs(self, d: int) -> float:
        L = (len(self.etab) - 1) // 2
        if d + L < 0:
            return -d
        if d + L >= len(self.etab):
            return d
        return float(self.etab[d + L])

    def _greedy(self, a: int, s: int) -> int:
        agent = self.agents[a]
        best, choice = -math.inf, -1
        for c, task in enumerate(self.tasks):
            if not self.available(a, c):
                continue
            dx, dy = task.centre[0] - agent.home[0], task.centre[1] - agent.home[1]
            if agent.greedy_expected:
                d = self._expected_abs(dx) + self._expected_abs(dy)
            else:
                d = abs(dx) + abs(dy)
            v = self.bounty(c, s) / max(d, 1)
            if v > best:
                best, choice = v, c
        return choice

    def _best(self, a: int, s: int) -> int:
        best, choice = -math.inf, -1
        for c in range(len(self.tasks)):
            if self.available(a, c):
                v = self.value(a, c, s)
                if v > best:
                    best, choice = v, c
        return choice

    def _features(self, a: int, s: int) -> tuple[list[int], dict[str, np.ndarray]]:
        agent = self.agents[a]
        hx, hy = agent.home
        px, py = agent.pos  # where it stands (the cell it walks from)
        cands = [c for c in range(len(self.tasks)) if self.available(a, c)]
        rows = []
        for c in cands:
            task = self.tasks[c]
            rows.append((self.bounty(c, s), self.T[a, c], self.P[a, c], self.complex_p(a, c),
                         self.R[a, c], abs(task.loc[0] - hx) + abs(task.loc[1] - hy),
                         len(task.committed - {a}), s - task.appeared, c,
                         abs(task.centre[0] - hx) + abs(task.centre[1] - hy),
                         abs(task.loc[0] - px) + abs(task.loc[1] - py),
                         self.bounty(c, s) - self.cfg.bounty_start))
        cols = np.array(rows, dtype=np.float64).reshape(len(cands), len(FEATURES))
        feats = {name: cols[:, k].copy() for k, name in enumerate(FEATURES)}
        feats["agent"] = np.full(len(cands), a, dtype=np.float64)
        return cands, feats

    def _decide(self, a: int, s: int) -> None:
        agent = self.agents[a]
        if agent.abandon or agent.kind == K_SCORED:
            self._observe_rates(a, s)
        if agent.kind in (K_RANDOM, K_RANDOM_FREE):
            choice = self._random_task(a, agent.kind == K_RANDOM_FREE)
        elif agent.epsilon > 0.0 and self.rng.uniform() < agent.epsilon:
            self.counts["random_decisions"] += 1
            choice = self._random_task(a, False)
        elif agent.kind == K_SCORED:
            cands, feats = self._features(a, s)
            choice = -1
            if cands:
                choice = cands[choice_index(self.method.scorer(feats), len(cands))]
        elif agent.kind == K_AUCTION:
            choice = self._auction(a, s)
        elif agent.kind == K_GREEDY:
            choice = self._greedy(a, s)
        else:
            choice = self._best(a, s)
        if choice < 0:
            agent.no_option = True
        else:
            self._commit(a, choice, s)

    def _commit(self, a: int, c: int, s: int) -> None:
        agent = self.agents[a]
        task = self.tasks[c]
        agent.task, agent.decided, agent.lost, agent.no_option = c, s, False, False
        agent.pos = agent.home
        agent.walk_period = agent.period
        if task.trapped == a:
            agent.walk_period = max(agent.period, self.cfg.trap_period)
        task.committed.add(a)
        agent.commit_bounty = self.bounty(c, s)
        self.counts["decisions"] += 1

    def _complete(self, a: int, s: int) -> None:
        cfg = self.cfg
        agent = self.agents[a]
        c = agent.task
        task = self.tasks[c]
        paid = self.bounty(c, s) if agent.abandon else agent.commit_bounty
        task.last_committed = set(task.committed)
        self._learn_win(a, c, s - agent.decided, task.committed)
        for b in task.committed - {a}:
            loser = self.agents[b]
            loser.lost, loser.lost_to, loser.pos = True, a, loser.home
        task.committed = set()
        task.present = False
        lo, hi = cfg.respawn_delay
        delay = lo + int(self.rng.uniform() * (hi - lo + 1)) if hi > lo else lo
        task.respawn_at = s + delay
        x, y = task.centre
        if cfg.spawn_sigma > 0.0:
            x += math.floor(cfg.spawn_sigma * self.rng.normal() + 0.5)
            y += math.floor(cfg.spawn_sigma * self.rng.normal() + 0.5)
        if cfg.clip_to_grid:
            x, y = min(max(x, 0), cfg.width - 1), min(max(y, 0), cfg.height - 1)
        task.loc = (x, y)
        if cfg.trap_prob > 0.0:
            if self.rng.uniform() < cfg.trap_prob:
                task.trapped = int(self.rng.uniform() * len(self.agents))
            elif not cfg.trap_persist:
                task.trapped = -1
        task.instance += 1
        agent.task, agent.ready_from, agent.no_option, agent.pos = -1, s + 1, False, agent.home
        agent.wins += 1
        agent.earned += paid
        self.counts["completions"] += 1

    # -- turns ---------------------------------------------------------------
    def _move_step(self, agent: _Agent, s: int) -> bool:
        return s > agent.decided and s % agent.walk_period == 0

    def _walk(self, agent: _Agent) -> None:
        """One cell towards the task: x first, then y."""
        tx, ty = self.tasks[agent.task].loc
        x, y = agent.pos
        if x != tx:
            x += 1 if tx > x else -1
        elif y != ty:
            y += 1 if ty > y else -1
        agent.pos = (x, y)

    def _has_something_to_do(self, agent: _Agent, s: int) -> bool:
        if not agent.present:
            return False
        if agent.task < 0:
            return s >= agent.ready_from and not agent.no_option
        if agent.lost or agent.abandon:
            return True
        tx, ty = self.tasks[agent.task].loc
        remaining = abs(agent.pos[0] - tx) + abs(agent.pos[1] - ty)
        return self._move_step(agent, s) and remaining <= 1

    def _turn(self, a: int, s: int) -> None:
        agent = self.agents[a]
        if agent.task < 0:
            if s >= agent.ready_from:
                self._decide(a, s)
            return
        c = agent.task
        if agent.lost:
            self._learn_loss(a, c, agent.lost_to)
            agent.task, agent.lost, agent.no_option = -1, False, False
            agent.ready_from = s + 1
            agent.losses += 1
            self.counts["losses"] += 1
            return
        if self._move_step(agent, s):
            self._walk(agent)
            if agent.pos == self.tasks[c].loc:
                self._complete(a, s)
                return
        if agent.abandon:
            best = self.value(a, c, s)
            switch = -1
            for k in range(len(self.tasks)):
                if k != c and self.available(a, k):
                    v = self.value(a, k, s)
                    if v > best:
                        best, switch = v, k
            if switch >= 0:
                # back home, start over; no P update for the abandoned task
                self.tasks[c].committed.discard(a)
                agent.task = -1
                self.counts["abandons"] += 1
                self._commit(a, switch, s)

    def step(self, s: int) -> None:
        """Step s: respawns, events, the agents' turns, the total bounty."""
        cfg = self.cfg
        happened = False
        for task in self.tasks:
            if not task.present and task.respawn_at <= s:
                task.present, task.appeared = True, s
                happened = True
        for ev in self.events.get(s, ()):
            self._apply(ev, s)
            happened = True
        if happened or any(self._has_something_to_do(ag, s) for ag in self.agents):
            self.counts["event_steps"] += 1
            order = [a for a, ag in enumerate(self.agents) if ag.present]
            for i in range(len(order) - 1, 0, -1):
                j = int(self.rng.uniform() * (i + 1))
                order[i], order[j] = order[j], order[i]
            for a in order:
                self._turn(a, s)
        else:  # nobody arrives, decides or notices a loss: the walkers just walk
            for ag in self.agents:
                if ag.present and ag.task >= 0 and not ag.lost and self._move_step(ag, s):
                    self._walk(ag)
        total = self.total_bounty(s)
        self.bins[s // cfg.bin_size] += total
        self.total += total
        if s >= cfg.last_start:
            self.last += total
        self.final = total

    def run(self) -> RunResult:
        for s in range(self.cfg.steps):
            self.step(s)
        return self.result()

    def result(self, experiment: str | None = None) -> RunResult:
        cfg = self.cfg
        counts = np.full(self.bins.shape, cfg.bin_size, np.float64)
        counts[-1] = cfg.steps - (len(self.bins) - 1) * cfg.bin_size
        probes: dict[str, np.ndarray] = {}
        if cfg.probe_steps:
            probes = {"steps": np.asarray(cfg.probe_steps), "agents": self.probe_agents.copy(),
                      "tasks": self.probe_tasks.copy()}
        ag = self.agents
        return RunResult(
            method=self.method.name, experiment=experiment or cfg.name, seed=self.seed,
            steps=cfg.steps, bin_size=cfg.bin_size, series=self.bins / counts,
            mean_total_bounty=float(self.total / cfg.steps),
            last10_total_bounty=float(self.last / (cfg.steps - cfg.last_start)),
            final_total_bounty=float(self.final),
            **self.counts,
            wins=np.array([a.wins for a in ag], np.int64),
            agent_losses=np.array([a.losses for a in ag], np.int64),
            earned=np.array([a.earned for a in ag], np.float64),
            T=self.T.copy(), P=self.P.copy(), Pc=self.Pc.copy(), R=self.R.copy(),
            task_centres=self.centres.copy(), probes=probes)


def simulate_reference(cfg: BountyConfig, method: MethodSpec | str, seed: int = 0,
                       experiment: str | None = None) -> RunResult:
    """Run one seed with the reference stepper (same result as :func:`.simulator.simulate`)."""
    world = ReferenceWorld(cfg, method, seed)
    world.run()
    return world.result(experiment)
