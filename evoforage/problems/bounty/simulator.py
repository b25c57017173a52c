"""Running the bounty-hunting world: :func:`simulate` drives the compiled event loop.

The world is that of Wicke, Freelan and Luke, "Bounty Hunters and Multiagent Task
Allocation" (AAMAS 2015), as in the original MASON simulator:

* a ``width x height`` grid (60 x 40) with ``n_classes`` task classes (20), each with a centre
  drawn uniformly on the grid; at most one task of a class is outstanding, and when it is
  completed the next appears after a delay uniform in ``respawn_delay`` (1..20 steps) at
  ``centre + floor(sigma * N(0, 1) + 0.5)`` per axis (Java's ``Math.round``; not clipped to
  the grid, as in the original, unless ``clip_to_grid``);
* a task's bounty is ``bounty_start`` (100) when it appears and rises by ``bounty_rate`` (1)
  per step while it is undone; the **total bounty** of a step is the sum over all classes, a
  class waiting to respawn counting at ``bounty_start``, recorded at the end of every step;
* agents live at home cells (by default the four corners), commit to one task at a time, walk
  to it, and the first to arrive takes the bounty; the others committed to it lose.

The modules, by concern: :mod:`.config` (the parameters), :mod:`.layout` (the state arrays
and how a run's start is drawn), :mod:`.policies` (choice rules and learning),
:mod:`.loop` (the compiled event loop and its turn structure), :mod:`.random_stream` (the
run's generator), :mod:`.jit` (the numba decorators), :mod:`.methods` (the methods by name),
:mod:`.reference` (a plain-Python stepper with the same rules, the oracle of the compiled loop
in the tests).

For the ``scored`` policy kind the compiled loop returns here whenever such an agent must
decide, with the features of the tasks available to it in a buffer, and resumes with the
chosen task.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numba as nb
import numpy as np

from .config import BountyConfig, corner_ring
from .layout import EngineState, build_state, expected_abs_table
from .loop import run as _run
from .methods import FEATURES, MethodSpec, choice_index, get_method
from .random_stream import rng_state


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


class _Engine:
    """Holds the state of one run; :meth:`run` drives the compiled loop."""

    def __init__(self, cfg: BountyConfig, method: MethodSpec, seed: int):
        self.cfg = cfg
        self.method = method
        self.seed = int(seed)
        self.state, world = build_state(cfg, method, self.seed)
        self.centres = world.centres
        C = cfg.n_classes
        feat = self.state.scratch.features
        # views of the feature buffer, one dict per candidate count
        self._views = [{name: feat[k, :n] for k, name in enumerate(FEATURES)}
                       for n in range(C + 1)]

    def run(self) -> None:
        state = self.state
        status = _run(*state)
        if status == 0:
            return
        score = self.method.scorer
        if score is None:
            raise RuntimeError("scored policy without a scoring function")
        call = _entry_point(state)
        views = self._views
        lp = state.loop
        cand = state.scratch.candidates
        while status == 1:
            n = int(lp["n_cand"][0])
            # who decides, one entry per task like every feature: per-agent policies use it
            views[n]["agent"] = np.full(n, lp["pending"][0], dtype=np.float64)
            sc = score(views[n])
            k = choice_index(sc, n)
            lp["choice"] = cand[k]
            status = call(*state)

    def result(self, experiment: str) -> RunResult:
        cfg = self.cfg
        st = self.state
        lp = st.loop[0]
        agents = st.agents
        learning = st.learning
        bins = st.records.bins
        counts = np.full(bins.shape, cfg.bin_size, np.float64)
        counts[-1] = cfg.steps - (len(bins) - 1) * cfg.bin_size
        last_n = cfg.steps - cfg.last_start
        probes: dict[str, np.ndarray] = {}
        if cfg.probe_steps:
            probes = {"steps": np.asarray(cfg.probe_steps),
                      "agents": st.records.probe_agents.copy(),
                      "tasks": st.records.probe_tasks.copy()}
        return RunResult(
            method=self.method.name,
            experiment=experiment,
            seed=self.seed,
            steps=cfg.steps,
            bin_size=cfg.bin_size,
            series=bins / counts,
            mean_total_bounty=float(lp["total"] / cfg.steps),
            last10_total_bounty=float(lp["last"] / last_n),
            final_total_bounty=float(lp["final"]),
            completions=int(lp["completions"]),
            losses=int(lp["losses"]),
            abandons=int(lp["abandons"]),
            decisions=int(lp["decisions"]),
            random_decisions=int(lp["random_decisions"]),
            event_steps=int(lp["event_steps"]),
            wins=agents.wins.copy(),
            agent_losses=agents.losses.copy(),
            earned=agents.earned.copy(),
            T=learning.T.copy(),
            P=learning.P.copy(),
            Pc=learning.Pc.copy(),
            R=learning.R.copy(),
            task_centres=self.centres.copy(),
            probes=probes,
        )


def _entry_point(state: EngineState):
    """The compiled loop for these argument types, called without the dispatcher's type
    resolution (which, for named tuples, takes a slow path on every call: it matters when
    the loop returns to Python for each scored decision)."""
    sig = tuple(nb.typeof(x) for x in state)
    overload = _run.overloads.get(sig)
    return overload.entry_point if overload is not None else _run


def simulate(cfg: BountyConfig, method: MethodSpec | str, seed: int = 0,
             experiment: str | None = None) -> RunResult:
    """Run one seed of ``method`` (a :class:`MethodSpec` or a name for
    :func:`~.methods.get_method`) in the world ``cfg``."""
    spec = get_method(method) if isinstance(method, str) else method
    eng = _Engine(cfg, spec, seed)
    eng.run()
    return eng.result(experiment or cfg.name)


def warmup() -> float:
    """Compile (or load from the numba cache) the engine; returns seconds."""
    import time

    t0 = time.perf_counter()
    cfg = BountyConfig(steps=50, n_classes=3)
    simulate(cfg, MethodSpec(name="warmup", kind="learn"), 0)
    return time.perf_counter() - t0


__all__ = ["BountyConfig", "FEATURES", "RunResult", "corner_ring", "expected_abs_table",
           "rng_state", "simulate", "warmup"]
