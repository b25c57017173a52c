"""The typed primitive set of evolved bounty-hunting allocation policies (Wicke, Freelan &
Luke, "Bounty hunters and multiagent task allocation", AAMAS 2015).

A tree scores every available task for one deciding agent at once: its inputs are numpy
arrays with one entry per task, built only from what that agent can know, and the agent
commits to the argmax, as the hand-designed methods do. The same compiled tree therefore runs
vectorised over all tasks of a decision.

Inputs: ``B`` the task's bounty, ``T`` and ``P`` the agent's time and success estimates,
``PC`` the Complex product of P over the agents committed at the task's last completion, ``R``
the learned bounty rate, ``D`` the agent's distance to the task, ``N`` how many agents are
committed to it now, ``AGE`` steps since the task appeared.
"""

from __future__ import annotations

import numpy as np

from evoforage.engine.psets import TypedPrimitiveSet

#: GP input name -> the simulator's feature name
FEATURES = {"B": "bounty", "T": "T", "P": "P", "PC": "Pc", "R": "R", "D": "dist",
            "N": "committed", "AGE": "age"}


class Score: ...
class Condition: ...


def protected_div(a, b):
    """a / b, and 1 where |b| is tiny (the usual GP protection)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    safe = np.abs(b) > 1e-9
    return np.where(safe, a / np.where(safe, b, 1.0), 1.0)


def if_then_else(c, a, b):
    return np.where(c, a, b)


def build_pset(max_depth: int = 7) -> TypedPrimitiveSet:
    pset = TypedPrimitiveSet("bounty", [(name, Score) for name in FEATURES], Score)
    for func, name in ((np.add, "add"), (np.subtract, "sub"), (np.multiply, "mul"),
                       (protected_div, "div"), (np.minimum, "min"), (np.maximum, "max")):
        pset.add_primitive(func, [Score, Score], Score, name)
    pset.add_primitive(np.greater, [Score, Score], Condition, "GT")
    pset.add_primitive(if_then_else, [Condition, Score, Score], Score, "IF")
    for value in (0.0, 0.5, 1.0, 2.0, 10.0):
        pset.add_terminal(value, Score, repr(value))
    return pset.finalize(max_depth)
