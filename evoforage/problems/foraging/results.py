"""The foraging study's results: the report's Figures 11 / 12 as a table
(``evoforage foraging table``, ``sweep``'s closing table) and as bars (``evoforage foraging plot
study``), read from a run database with :func:`evoforage.analysis.data.open_db`::

    from evoforage.analysis.data import open_db
    from evoforage.problems.foraging.results import by_large_task, study_bars, study_table
    conn = open_db("runs/reduced-morphology-study.db")
    print(by_large_task(study_table(conn)))
    study_bars(conn).savefig("study.png")
"""

from __future__ import annotations

import math
import sqlite3

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from evoforage.analysis.data import generations
from evoforage.analysis.plots import (COLOURS, MAX_COLOURED, configurations_without,
                                      describe_configurations, empty_figure, suptitle)


def study_table(conn: sqlite3.Connection, run_ids: list[int] | None = None) -> pd.DataFrame:
    """The foraging study's Figures 11 / 12 as a table: per morphology x task (and any other
    configuration difference), the maximum team and individual fitness at the last
    generation, mean and std over seeds."""
    gens = generations(conn, run_ids)
    if gens.empty or "morphology" not in gens:
        return pd.DataFrame()
    gens = gens[gens.problem == "foraging"]
    if gens.empty:
        return pd.DataFrame()
    last = gens.loc[gens.groupby("run_id").generation.idxmax()]
    table = last.groupby(["morphology", "task", "configuration"]).agg(
        team_mean=("best_team_fitness", "mean"), team_std=("best_team_fitness", "std"),
        individual_mean=("best_individual_fitness", "mean"),
        individual_std=("best_individual_fitness", "std"), runs=("run_id", "count"))
    table = table.reset_index()
    if table.configuration.nunique() == table[["morphology", "task"]].drop_duplicates().shape[0]:
        table = table.drop(columns="configuration")  # nothing but morphology and task differs
    return table


def by_large_task(table: pd.DataFrame) -> pd.DataFrame:
    """The study table in the report's order: morphologies by their team fitness on the large
    task (best first), tasks small, medium, large within each."""
    if table.empty:
        return table
    order = table[table.task == "large"].sort_values("team_mean", ascending=False)
    rank = {m: i for i, m in enumerate(dict.fromkeys(order.morphology))}
    return table.sort_values(["morphology", "task"], key=lambda col: col.map(
        rank).fillna(len(rank)) if col.name == "morphology" else col.map(
        {"small": 0, "medium": 1, "large": 2}).fillna(3), kind="stable")


def _study_summary(gens):
    """Last-generation best team and individual fitness of each run, summarised per
    morphology x series (every other label and setting): median and quartiles over seeds."""
    last = gens.loc[gens.groupby("run_id").generation.idxmax()]
    out = {}
    for key, frame in last.groupby(["morphology", "series"]):
        row = {"runs": frame.run_id.nunique()}
        for kind in ("team", "individual"):
            v = frame[f"best_{kind}_fitness"]
            row[kind] = (v.median(), v.quantile(0.25), v.quantile(0.75))
        out[key] = row
    return out


def study_bars(conn, run_ids=None):
    """Figure 11 / 12 analogues: the last generation's best team and individual fitness per
    morphology and task, median over seeds with the interquartile range as error bars
    (inside the data's range, so never below 0 for a non-negative measure), sorted by the
    largest task's team fitness."""
    gens = generations(conn, run_ids)
    if gens.empty or "morphology" not in gens:
        return empty_figure("no foraging runs recorded")
    gens = gens[gens.problem == "foraging"].copy()
    if gens.empty:
        return empty_figure("no foraging runs recorded")
    _, common, _ = describe_configurations(conn, gens, ignore=("morphology",))
    # a series is a configuration without its morphology: the task, and whatever else differs
    gens["series"] = gens.run_id.map(configurations_without(conn, gens, ("morphology",)))
    series_names, _, series_keys = describe_configurations(
        conn, gens.assign(configuration=gens.series), ignore=("morphology",))
    gens["series"] = gens.series.map(series_names)
    summary = _study_summary(gens)
    task_rank = {"small": 0, "medium": 1, "large": 2}
    first_task = gens.sort_values("run_id").drop_duplicates("series").set_index("series").task
    series = sorted(first_task.index, key=lambda s: (task_rank.get(first_task[s], 3),
                                                     first_task[s], s))
    sort_series = next((s for s in reversed(series) if first_task[s] == "large"), series[-1])

    def sort_key(m):
        team = summary.get((m, sort_series), {"team": (math.nan,)})["team"][0]
        return (math.isnan(team), -team if not math.isnan(team) else 0, m)

    morphs = sorted(set(gens.morphology), key=sort_key)
    shown = series[:MAX_COLOURED]
    fig, axes = plt.subplots(1, 2, figsize=(min(max(7.5, 0.8 * len(morphs) + 2.6), 10.0), 4.0),
                             layout="constrained")
    width = 0.8 / len(shown)
    x = np.arange(len(morphs))
    for ax, kind in zip(axes, ("team", "individual")):
        for k, s in enumerate(shown):
            med, lo, hi = (np.array([summary.get((m, s), {kind: (np.nan,) * 3})[kind][j]
                                     for m in morphs]) for j in range(3))
            ax.bar(x + k * width, med, width, color=COLOURS[k], label=s,
                   yerr=np.vstack([med - lo, hi - med]), capsize=2,
                   error_kw={"lw": 0.8, "ecolor": "#333333"})
        ax.set_xticks(x + width * (len(shown) - 1) / 2, morphs)
        ax.set_xlabel("morphology")
        ax.set_ylabel(f"best {kind} fitness, last generation")
        ax.set_title(f"{kind} fitness", fontsize=10)
        ax.grid(axis="y", alpha=0.3, lw=0.5)
    seeds = sorted({r["runs"] for r in summary.values()})
    seeds_text = f"{seeds[0]}" if len(seeds) == 1 else f"{seeds[0]}–{seeds[-1]}"
    handles, labels = axes[0].get_legend_handles_labels()
    if len(shown) > 1:
        fig.legend(handles, labels, loc="outside lower center", ncols=min(len(shown), 4),
                   fontsize=8, frameon=False, title=series_keys or None, title_fontsize=8)
    left_out = (f"; {len(series) - len(shown)} more series not shown"
                if len(series) > len(shown) else "")
    sorted_by = f" on the {sort_series} task" if len(series) > 1 else ""
    suptitle(fig, [f"foraging{', ' + common if common else ''}: best fitness at the last "
                    f"generation, median over {seeds_text} seed{'s' * (seeds[-1] > 1)} (error "
                    f"bars: interquartile range); morphologies sorted by team fitness"
                    f"{sorted_by}{left_out}"], False)
    return fig
