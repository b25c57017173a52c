"""The typed primitive set of evolved bounty-hunting allocation policies (Wicke, Freelan &
Luke, "Bounty hunters and multiagent task allocation", AAMAS 2015).

A tree scores every available task for one deciding agent at once: its inputs are numpy
arrays with one entry per task, built only from what that agent can know, and the agent
commits to the argmax, as the hand-designed methods do. The same compiled tree therefore runs
vectorised over all tasks of a decision.

Inputs (one value per available task; everything is the deciding agent's own knowledge):

* ``B`` the task's bounty; ``AGE`` steps since it appeared; ``N`` how many other agents are
  committed to it now;
* the agent's learned estimates for the task's class: ``T`` its expected time to complete one,
  ``P`` its (Simple) success probability, ``PC`` Complex's product of its success probability
  against each agent committed at the class's last completion (1 if none), ``R`` its learned
  bounty rate (bounty per step);
* ``D`` the Manhattan distance from the agent's current home to the task.

Added for worlds whose homes move (the dynamic-tasks experiment rotates them), where what was
learned for the old home (``T``) goes stale but distances follow the current home:

* ``DPOS`` the distance from the agent's current position to the task (an agent decides when
  idle, and an idle agent stands at home, so ``DPOS == D`` under this world's rules; both are
  offered so that the choice stays the tree's if agents ever decide away from home);
* ``DC`` the distance from the current home to the class's centre (what Greedy divides by:
  the expected trip, where ``D`` is this instance's);
* ``GROW`` the bounty gained since the class was last completed (``B`` minus the start value:
  the bounty resets on completion and does not grow while the class waits to respawn).

``build_pset(inputs="original")`` offers the first eight only (the set of the runs made
before the others existed: a resumed run breeds as it did); ``inputs="all"`` offers every
input.  Trees of either set run on every input, so an old tree gives the same scores.
"""

from __future__ import annotations

import numpy as np

from evoforage.engine.psets import TypedPrimitiveSet

#: GP input name -> the simulator's feature name (:data:`evoforage.problems.bounty.FEATURES`)
FEATURES = {"B": "bounty", "T": "T", "P": "P", "PC": "Pc", "R": "R", "D": "dist",
            "N": "committed", "AGE": "age", "DPOS": "pos_dist", "DC": "centre_dist",
            "GROW": "growth"}
#: The inputs of each input set, in argument order
INPUT_SETS = {"original": ("B", "T", "P", "PC", "R", "D", "N", "AGE"),
              "all": tuple(FEATURES)}


class Score: ...
class Condition: ...


def protected_div(a, b):
    """a / b, and 1 where |b| is tiny (the usual GP protection)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    safe = np.abs(b) > 1e-9
    return np.where(safe, a / np.where(safe, b, 1.0), 1.0)


def if_then_else(c, a, b):
    return np.where(c, a, b)


def build_pset(max_depth: int = 7, inputs: str = "original") -> TypedPrimitiveSet:
    """The primitive set with the inputs of ``INPUT_SETS[inputs]`` as its arguments."""
    if inputs not in INPUT_SETS:
        raise ValueError(f"unknown input set {inputs!r} (known: {', '.join(INPUT_SETS)})")
    pset = TypedPrimitiveSet("bounty", [(name, Score) for name in INPUT_SETS[inputs]], Score)
    for func, name in ((np.add, "add"), (np.subtract, "sub"), (np.multiply, "mul"),
                       (protected_div, "div"), (np.minimum, "min"), (np.maximum, "max")):
        pset.add_primitive(func, [Score, Score], Score, name)
    pset.add_primitive(np.greater, [Score, Score], Condition, "GT")
    pset.add_primitive(if_then_else, [Condition, Score, Score], Score, "IF")
    for value in (0.0, 0.5, 1.0, 2.0, 10.0):
        pset.add_terminal(value, Score, repr(value))
    return pset.finalize(max_depth)
