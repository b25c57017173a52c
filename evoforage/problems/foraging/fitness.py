"""Fitness credit (the foraging report's rules): individual credit for collected resources,
team fitness.

When a resource enters the target area its value is shared equally among its participants
(the robots attached to it, else those inside a growing "blame" box, see
``ForagingWorld._participants``). A resource knocked back out takes the credit it earned
back from *its* participants, by the same rule. The total individual fitness therefore always
equals the value of the resources in the target area.
"""

from __future__ import annotations

import numpy as np

from evoforage.problems.foraging.config import SIZES, FitnessConfig


class CreditLedger:
    """Individual fitness of one episode and the events that made it."""

    def __init__(self, n_robots: int, rules: FitnessConfig, step_limit: int):
        self.rules = rules
        self.step_limit = step_limit
        self.individual = np.zeros(n_robots)
        self.credit_held = {}  # resource -> value it currently holds in the ledger
        self.knocked_out = {s: 0 for s in SIZES}
        self.events: list[dict] = []

    def _share(self, robots: list[int], amount: float) -> None:
        if robots:
            self.individual[robots] += amount / len(robots)

    def collect(self, resource: int, size: str, value: float, robots: list[int], step: int):
        if self.rules.time_scaled_value:
            value *= 1.0 - 0.9 * step / self.step_limit
        self._share(robots, value)
        # credit that finds nobody is not held, so a later knock-out takes nothing back
        self.credit_held[resource] = value if robots else 0.0
        self.events.append({"step": step, "event": "collected", "resource": resource,
                            "size": size, "robots": robots, "value": value})

    def knock_out(self, resource: int, size: str, robots: list[int], step: int):
        value = self.credit_held.pop(resource, 0.0)
        if not robots or self.rules.knockout_debits == "collectors":
            # take the credit back from those who earned it (also when nobody is to blame)
            robots = [e["robots"] for e in self.events
                      if e["event"] == "collected" and e["resource"] == resource][-1]
        self._share(robots, -value)
        self.knocked_out[size] += 1
        self.events.append({"step": step, "event": "knocked_out", "resource": resource,
                            "size": size, "robots": robots, "value": -value})


def team_fitness(total_individual: float, total_value: float, finished: bool, steps: int,
                 step_limit: int, rules: FitnessConfig) -> float:
    """Team fitness: individual sum normalised to 100, plus the completion bonus.

    ``document``: B = bonus * (1 - S_c / S_t) when every resource was collected.
    ``original``: the original code's integer division gave the bonus only to runs that did
    *not* finish; kept for comparison.
    """
    score = 100.0 * total_individual / total_value if total_value > 0 else 0.0
    if rules.bonus_rule == "document":
        if finished:
            score += rules.bonus * (1.0 - steps / step_limit)
    elif not finished:
        score += rules.bonus
    return float(score)
