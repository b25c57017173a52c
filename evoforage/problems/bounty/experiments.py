"""The experiments of Wicke, Freelan and Luke, "Bounty Hunters and Multiagent Task
Allocation" (AAMAS 2015), as :class:`BountyConfig`\\ s.

* ``static`` — 4 agents homed in the 4 corners, 20 task classes.
* ``dynamic-agents`` — agent 1 (index 0) is removed every 30 000 steps and
  agent 2 (index 1) every 60 000 steps, each coming back 20 000 steps later
  (agent 0 is out for [30k, 50k), [60k, 80k), ...; agent 1 for [60k, 80k),
  [120k, 140k), [180k, 200k); at 200 000 both are out, as in Table 2).
* ``dynamic-tasks`` — the homes rotate by one corner every 25 000 steps, with
  a second rotation every 50 000 steps, i.e. the offset grows by 1 at odd
  multiples of 25 000 and by 2 (the opposite corner) at multiples of 50 000
  (the paper: ``rotation="document"``).  The original code (``RotateBots``)
  instead rotated by 1 at 25 000 and by 2 at every later multiple of 25 000:
  ``rotation="original"``.
  Agent i's home is ``corner_ring[(offset + i) % 4]``.
* ``unreliable`` — 4 normal agents in the corners plus 2 agents ten times
  slower (they move on steps that are multiples of 10) homed at (0, 0) (the
  original's "top left"); the slow agents pick random uncommitted tasks
  (``BadValuator``) rather than running the method.
* ``traps`` — static, plus: each time a task (re)spawns, with p = 0.1 one
  uniformly random agent becomes slow (moves every 10th step) on it.  The
  original left a trap in place when the draw failed (its ``else`` reset was
  commented out): ``trap_persist=True``.
"""

from __future__ import annotations

from typing import Any

from .config import BountyConfig, corner_ring

EXPERIMENTS = ("static", "dynamic-agents", "dynamic-tasks", "unreliable", "traps")

ROTATE_EVERY = 25_000
REMOVE_EVERY = (30_000, 60_000)
ABSENT_FOR = 20_000


class UnknownExperiment(ValueError):
    pass


def dynamic_agent_absences(steps: int) -> tuple[tuple[int, int, int], ...]:
    out = []
    for agent, every in enumerate(REMOVE_EVERY):
        k = every
        while k < steps:
            out.append((agent, k, k + ABSENT_FOR))
            k += every
    return tuple(out)


def rotation_offsets(steps: int, mode: str = "document") -> list[tuple[int, int]]:
    """``(step, offset)`` for every rotation before ``steps``."""
    if mode not in ("document", "original"):
        raise ValueError("rotation mode must be 'document' or 'original'")
    out = []
    offset = 0
    k = 1
    while k * ROTATE_EVERY < steps:
        if mode == "document":
            offset += 2 if k % 2 == 0 else 1
        else:
            offset += 1 if k == 1 else 2
        out.append((k * ROTATE_EVERY, offset))
        k += 1
    return out


def make_experiment(name: str, steps: int = 200_000, *, rotation: str = "document",
                    trap_persist: bool = False, original: bool = False,
                    **overrides: Any) -> BountyConfig:
    """The configuration of experiment ``name`` (case-insensitive).

    ``original=True`` selects the original simulator's behaviour wherever it
    differs from the paper (rotation schedule, persistent traps).
    ``overrides`` are passed on to :class:`BountyConfig`.
    """
    key = name.strip().lower() if isinstance(name, str) else ""
    if key not in EXPERIMENTS:
        raise UnknownExperiment(f"unknown experiment {name!r} (known: {', '.join(EXPERIMENTS)})")
    if steps <= 0:
        raise ValueError("steps must be positive")
    if original:
        rotation = "original"
        trap_persist = True
    width = overrides.get("width", 60)
    height = overrides.get("height", 40)
    ring = corner_ring(width, height)
    base: dict[str, Any] = {"steps": steps, "homes": ring, "name": key}
    if key == "dynamic-agents":
        base["absences"] = dynamic_agent_absences(steps)
    elif key == "dynamic-tasks":
        changes = []
        for step, offset in rotation_offsets(steps, rotation):
            for i in range(4):
                x, y = ring[(offset + i) % 4]
                changes.append((step, i, x, y))
        base["home_changes"] = tuple(changes)
    elif key == "unreliable":
        base["homes"] = ring + ((0, 0), (0, 0))
        base["agent_periods"] = (1, 1, 1, 1, 10, 10)
        base["agent_roles"] = ("method",) * 4 + ("random-free",) * 2
    elif key == "traps":
        base["trap_prob"] = 0.1
        base["trap_period"] = 10
        base["trap_persist"] = trap_persist
    base.update(overrides)
    return BountyConfig(**base)


