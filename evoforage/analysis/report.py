"""Tables over a run database, shared by ``evoforage report`` and the notebooks."""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

from evoforage.store.db import RunStore


def report_rows(store: RunStore) -> list[dict]:
    """One row per run: what it was, how far it got, best and final-generation fitness."""
    rows = []
    for run in store.runs():
        gens = store.generations(run["run_id"])
        minimise = run["config"].get("direction") == "min"
        pick = min if minimise else max

        def best(col):
            vals = [g[col] for g in gens if g[col] is not None]
            return pick(vals) if vals else None

        final = gens[-1] if gens else {}
        team_mode = "/".join(x for x in (run["team_composition"], run["selection_level"]) if x) or None
        rows.append({"run_id": run["run_id"], "problem": run["problem"],
                     "morphology": run["morphology"], "task": run["task"],
                     "team_mode": team_mode, "preset": run["preset"], "seed": run["seed"],
                     "generations_done": run["generations_done"],
                     "generations_planned": run["generations_planned"], "status": run["status"],
                     "best_team_fitness": best("best_team_fitness"),
                     "final_team_fitness": final.get("best_team_fitness"),
                     "best_individual_fitness": best("best_individual_fitness"),
                     "final_individual_fitness": final.get("best_individual_fitness"),
                     "wall_seconds": run["wall_seconds"]})
    return rows


def _mean_std(values):
    vals = [v for v in values if v is not None and not math.isnan(v)]
    if not vals:
        return None, None
    return float(np.mean(vals)), float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0


def group_rows(rows: list[dict]) -> list[dict]:
    """Mean and standard deviation of the best fitness across runs of one configuration."""
    groups = defaultdict(list)
    for r in rows:
        groups[(r["problem"], r["morphology"], r["task"], r["team_mode"])].append(r)
    out = []
    for (problem, morph, task, mode), members in sorted(groups.items(), key=lambda kv: str(kv[0])):
        tm, ts = _mean_std([m["best_team_fitness"] for m in members])
        im, is_ = _mean_std([m["best_individual_fitness"] for m in members])
        out.append({"problem": problem, "morphology": morph, "task": task, "team_mode": mode,
                    "runs": len(members), "team_mean": tm, "team_std": ts,
                    "individual_mean": im, "individual_std": is_})
    return out


def pretty_tree(text: str, indent: str = "  ") -> str:
    """A tree string laid out one node per line, children indented."""
    lines, depth, token = [], 0, ""
    for ch in text:
        if ch in "(),":
            if token.strip():
                lines.append(indent * depth + token.strip())
            token = ""
            if ch == "(":
                depth += 1
            elif ch == ")":
                depth -= 1
        else:
            token += ch
    if token.strip():
        lines.append(indent * depth + token.strip())
    return "\n".join(lines)
