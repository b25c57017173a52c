"""Configuration of a bounty-hunting world and its experiment schedule.

The world of Wicke, Freelan and Luke, "Bounty Hunters and Multiagent Task Allocation" (AAMAS
2015): a ``width x height`` grid, ``n_classes`` task classes, agents living at home cells.
:class:`BountyConfig` holds every parameter of a run (grid, bounty, respawn, learning rates,
traps, the agents' absences and home changes, the statistics' bins); it is plain Python and
validated on construction.  The engine's state is built from it in :mod:`.layout`.
"""

from __future__ import annotations

from dataclasses import dataclass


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
    # learning rates: T <- (1 - alpha_t) T + alpha_t t; P <- (1 - beta_p) P + beta_p [win]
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
