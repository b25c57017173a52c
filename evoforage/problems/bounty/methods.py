"""Task-choice methods of the bounty-hunting world.

The methods of Wicke, Freelan and Luke, "Bounty Hunters and Multiagent Task Allocation"
(AAMAS 2015), as presented in Sean Luke's lectures on distributed task allocation.

Every agent keeps, per task class i, a time estimate ``T_i`` and a success
probability ``P_i`` (Complex: ``P_{i,a}`` per other agent a), all starting at
1, and a bounty-rate estimate ``R_i`` (starting at 1).  Updates, with
``t`` = steps from the decision to the arrival:

* own completion: ``T_i <- 0.9 T_i + 0.1 t``;
* Simple: win ``P_i <- 0.8 P_i + 0.2``; loss ``P_i <- 0.8 P_i``;
* Complex: win: ``P_{i,a} <- 0.8 P_{i,a} + 0.2`` for every agent a that was
  committed to the task when it was completed; loss:
  ``P_{i,w} <- 0.8 P_{i,w}`` for the winner w;
* ·P variants: after each of these updates every entry of the agent's P
  table(s) ``<- (1 - γ) P + γ``, γ = 0.001;
* ·R variants: with probability ε = 0.1 a decision picks a uniformly random
  available task instead.

Choice: ``argmax_i B_i P_i / T_i`` over the available tasks, where for
Complex ``P_i`` is the product of ``P_{i,a}`` over the agents a (other than
itself) that were committed to task class i at its last completion (1 if
none).  Ties go to the lowest class index (the original's strict ``>``
scan).  Every agent maintains all tables whatever its method (they cost
nothing and feed the ``scored`` features).

Where the paper is ambiguous, the choices made here (the original MASON
simulator was consulted where it helps):

* "presently committed to i" (the paper's wording) vs "committed at its last
  completion" (the original's ``getLastAgentsWorkingOnTask``): the latter.
* Exclusive: Simple's rule restricted to tasks nobody has committed to (no
  one can lose, so P stays 1 and the rule is B/T).
* Greedy: ``B / max(1, |home - centre|_1)`` over uncommitted tasks (the
  original's ``SemiOptimalValuator`` uses the class centre, and its tiny
  ``+0.0025`` tie-breaking term is omitted here).  The paper says Greedy
  "knows the true E(T_i)"; the distance to the centre underestimates that
  (``E|x + noise| >= |x|``, markedly so for classes near home), so
  ``greedy-expected`` uses the exact expectation over the respawn noise
  (``E|dx + round(5 Z)| + E|dy + round(5 Z)|``) instead.
* Auction: when an auction agent is idle, the idle auction agents and the
  free tasks are greedily paired by the highest ``B P / T`` (each agent's
  own tables); the agent takes the task it is paired with (or waits).
* Random: a uniformly random available task (non-exclusive).
* Abandonment (``simple-abandon``, ``complex-abandon``, or ``-abandon`` on
  any non-exclusive learning method): on every turn a committed agent
  re-evaluates ``argmax (B_i + R_i T_i) / T_i · P_i`` over the available
  tasks (its own task included) and switches when another task is strictly
  better.  Switching sends it home (the original's ``ResetJumpship``: "he
  must start all over again"), it starts walking next step, its ``t``
  restarts, no P update is made for the abandoned task.  It pays the bounty
  at completion (not at commitment).  On the step it arrives it completes
  rather than reconsiders.  Literally, ``T_i`` is the same estimate for the
  task being pursued as for the others, which undervalues it (the agent is
  already part-way there) and makes agents switch often; the
  ``-abandon-remaining`` variants (``simple-abandon-remaining``, ...) use
  ``max(1, T_i - elapsed)`` for the pursued task.  ``R_i`` is learned as an exponential average
  (rate 0.1) of the observed bounty increase per step of the same task
  instance, observed whenever the agent decides from idle (not on every
  reconsideration, to keep the per-step cost down); with the default
  constant rate it stays 1.
* The unreliable collaborators of experiment 4 do not run the method: they
  pick a random task nobody has committed to (the original ``BadValuator``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable, Mapping

import numpy as np

# Policy kinds, as the compiled engine encodes them (``Policy.kind``).
K_RANDOM = 0
K_LEARN = 1
K_GREEDY = 2
K_AUCTION = 3
K_RANDOM_FREE = 4  # the unreliable collaborators' rule (not a method: an agent role)
K_SCORED = 5

#: Features of a task offered to a ``scored`` method, in the order of the
#: engine's feature buffer rows.
FEATURES = (
    "bounty",  # current bounty B of the task
    "T",  # agent's learned expected time to complete it
    "P",  # agent's Simple success probability
    "Pc",  # agent's Complex product over last completers (1 if none)
    "R",  # agent's learned bounty rate for the class
    "dist",  # Manhattan distance from the agent's current home to the task
    "committed",  # number of (other) agents committed to the task
    "age",  # steps since the task appeared
    "task",  # class index (bookkeeping, not meant as a GP terminal)
    "centre_dist",  # Manhattan distance from the current home to the class centre
    "pos_dist",  # Manhattan distance from the agent's current position to the task
    "growth",  # bounty gained since the class's last completion (B - bounty_start)
)

#: ``score(features) -> scores``: ``features`` maps each name of
#: :data:`FEATURES` to a float64 array with one entry per task available to
#: the deciding agent; return an array of the same length (or a scalar).
#: The agent commits to the argmax (first on ties; NaN never wins).
ScoreFn = Callable[[Mapping[str, np.ndarray]], "np.ndarray | float"]

_KINDS = {
    "random": K_RANDOM,
    "learn": K_LEARN,
    "greedy": K_GREEDY,
    "auction": K_AUCTION,
    "scored": K_SCORED,
}


@dataclass(frozen=True)
class MethodSpec:
    """A task-choice method: the engine flags plus, for ``kind="scored"``, the
    scoring function.  ``epsilon`` is the ·R variants' probability of a random
    decision, ``gamma`` the ·P variants' drift of P towards 1."""

    name: str
    kind: str  # random | learn | greedy | auction | scored
    complex: bool = False
    epsilon: float = 0.0
    gamma: float = 0.0
    exclusive: bool = False
    abandon: bool = False
    #: abandonment only: value the task being pursued with its remaining
    #: expected time ``max(1, T_i - elapsed)`` instead of ``T_i``
    abandon_remaining: bool = False
    scorer: ScoreFn | None = None
    #: Greedy's time estimate: "centre" = distance from home to the class
    #: centre (the original's SemiOptimalValuator); "expected" = the exact
    #: expected distance to the task given the respawn noise.
    greedy_time: str = "centre"

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ValueError(f"unknown method kind {self.kind!r}")
        if self.kind == "scored" and self.scorer is None:
            raise ValueError("a scored method needs a scorer")
        if self.abandon_remaining and not self.abandon:
            raise ValueError("abandon_remaining needs abandon")
        if self.abandon and (self.exclusive or self.kind != "learn"):
            raise ValueError("abandonment is defined for non-exclusive learning methods")
        if self.greedy_time not in ("centre", "expected"):
            raise ValueError("greedy_time must be 'centre' or 'expected'")
        if not 0.0 <= self.epsilon <= 1.0 or not 0.0 <= self.gamma <= 1.0:
            raise ValueError("epsilon and gamma must lie in [0, 1]")

    def engine_flags(self) -> tuple[int, int, int, int, float, float]:
        aband = (2 if self.abandon_remaining else 1) if self.abandon else 0
        return (_KINDS[self.kind], int(self.complex), int(self.exclusive), aband,
                float(self.epsilon), float(self.gamma))

    # convenient for JSON output
    def describe(self) -> dict[str, object]:
        return {"name": self.name, "kind": self.kind, "complex": self.complex,
                "epsilon": self.epsilon, "gamma": self.gamma, "exclusive": self.exclusive,
                "abandon": self.abandon, "abandon_remaining": self.abandon_remaining,
                "greedy_time": self.greedy_time}


GAMMA_P = 0.001
EPSILON_R = 0.1

#: The paper's methods (Table 1 order aside), by lower-case name.
METHODS: dict[str, MethodSpec] = {
    "random": MethodSpec("Random", "random"),
    "simple": MethodSpec("Simple", "learn"),
    "complex": MethodSpec("Complex", "learn", complex=True),
    "simpler": MethodSpec("SimpleR", "learn", epsilon=EPSILON_R),
    "complexr": MethodSpec("ComplexR", "learn", complex=True, epsilon=EPSILON_R),
    "simplep": MethodSpec("SimpleP", "learn", gamma=GAMMA_P),
    "complexp": MethodSpec("ComplexP", "learn", complex=True, gamma=GAMMA_P),
    "exclusive": MethodSpec("Exclusive", "learn", exclusive=True),
    "auction": MethodSpec("Auction", "auction", exclusive=True),
    "greedy": MethodSpec("Greedy", "greedy", exclusive=True),
    "greedy-expected": MethodSpec("Greedy-Expected", "greedy", exclusive=True,
                                  greedy_time="expected"),
}

#: The methods of the paper's tables (the default of ``bounty table``).
TABLE_METHODS = ("random", "complexr", "simpler", "complexp", "simplep", "complex", "simple",
                 "auction", "exclusive", "greedy")
#: Plus the abandonment variants.
ALL_METHODS = TABLE_METHODS + ("greedy-expected", "simple-abandon", "complex-abandon",
                                "simple-abandon-remaining", "complex-abandon-remaining")

#: Resolvers of methods named ``prefix:rest``, by prefix: ``fn(rest) -> MethodSpec``
#: (typically :func:`scored` around an evolved tree), or the import path
#: ``"package.module:function"`` of such a function, imported on first use.  ``run:RUN_ID``
#: is the best policy of a bounty evolution run, ``file:PATH`` a policy file (``bounty
#: export`` writes one); they are named by path because the GP side builds on this module,
#: which must not import it back.
METHOD_RESOLVERS: dict[str, "Callable[[str], MethodSpec] | str"] = {
    "run": "evoforage.problems.bounty.problem:run_method",
    "file": "evoforage.problems.bounty.policyfile:file_method",
}


def _resolver(prefix: str) -> "Callable[[str], MethodSpec] | None":
    fn = METHOD_RESOLVERS.get(prefix)
    if isinstance(fn, str):
        import importlib

        module, _, attr = fn.partition(":")
        fn = METHOD_RESOLVERS[prefix] = getattr(importlib.import_module(module), attr)
    return fn


class UnknownMethod(ValueError):
    pass


def get_method(name: str) -> MethodSpec:
    """Look a method up by name, case-insensitively (``ComplexP``,
    ``complexp``, ``simple-abandon``, ``run:ID`` once a resolver exists)."""
    if not isinstance(name, str) or not name.strip():
        raise UnknownMethod("empty method name")
    raw = name.strip()
    if ":" in raw:
        prefix, rest = raw.split(":", 1)
        fn = _resolver(prefix.lower())
        if fn is None:
            raise UnknownMethod(f"unknown method {raw!r}: no resolver for '{prefix}:' methods")
        return fn(rest)
    key = raw.lower()
    if key in METHODS:
        return METHODS[key]
    for suffix, remaining, label in (("-abandon", False, "-Abandon"),
                                     ("-abandon-remaining", True, "-AbandonRem")):
        if key.endswith(suffix):
            base = METHODS.get(key[: -len(suffix)])
            if base is not None and base.kind == "learn" and not base.exclusive:
                return replace(base, name=base.name + label, abandon=True,
                               abandon_remaining=remaining)
    known = ", ".join(ALL_METHODS)
    raise UnknownMethod(f"unknown method {raw!r} (known: {known})")


def scored(score: ScoreFn, *, name: str = "Scored", exclusive: bool = False,
           gamma: float = 0.0, epsilon: float = 0.0, vectorised: bool = True) -> MethodSpec:
    """A method whose idle agents commit to the argmax of ``score`` over the
    tasks available to them.

    ``score`` receives a mapping from the names in :data:`FEATURES` to
    float64 arrays (one element per available task of the deciding agent;
    the arrays are views into a buffer reused for the next decision — copy
    them if you keep them) and returns an array of scores of that length.
    ``vectorised=False`` wraps a scalar function ``score(**row) -> float``
    called once per task (slower).  The agent's T, P, Pc and R tables are
    learned exactly as for Simple/Complex (``gamma`` adds the ·P drift
    towards 1, ``epsilon`` random decisions); ``exclusive`` restricts the
    choice to tasks nobody has committed to.
    """
    fn = score
    if not vectorised:
        def fn(features: Mapping[str, np.ndarray], _f=score) -> np.ndarray:
            n = len(features["bounty"])
            keys = list(features)
            return np.fromiter(
                (_f(**{k: float(features[k][i]) for k in keys}) for i in range(n)),
                dtype=np.float64, count=n)
    return MethodSpec(name, "scored", exclusive=exclusive, gamma=gamma, epsilon=epsilon, scorer=fn)


def choice_index(scores: "np.ndarray | float", n: int) -> int:
    """The index a scored agent commits to: the highest of ``n`` scores, the first on ties;
    NaN never wins; a scalar score ties every task (the first is taken)."""
    arr = np.asarray(scores, dtype=np.float64)
    if arr.ndim == 0:
        return 0
    if arr.shape != (n,):
        arr = np.broadcast_to(arr, (n,))
    k = int(arr.argmax())
    if arr[k] != arr[k]:  # NaN present: argmax stops at the first NaN
        clean = np.where(np.isnan(arr), -np.inf, arr)
        k = int(clean.argmax())
    return k


def simple_score(features: Mapping[str, np.ndarray]) -> np.ndarray:
    """Simple's rule as a scorer (``B P / T``): a reference for the hook."""
    return features["bounty"] * features["P"] / features["T"]


def complex_score(features: Mapping[str, np.ndarray]) -> np.ndarray:
    """Complex's rule as a scorer (``B Pc / T``)."""
    return features["bounty"] * features["Pc"] / features["T"]


__all__ = [
    "ALL_METHODS", "FEATURES", "K_AUCTION", "K_GREEDY", "K_LEARN", "K_RANDOM", "K_RANDOM_FREE",
    "K_SCORED", "METHODS", "METHOD_RESOLVERS", "MethodSpec", "ScoreFn",
    "TABLE_METHODS", "UnknownMethod", "choice_index", "complex_score", "get_method", "scored",
    "simple_score",
]
