"""Plots over run databases, shared by ``evoforage plot`` and the notebooks.

Each function takes a read-only connection (see :func:`evoforage.analysis.data.open_db`) and
returns a matplotlib Figure::

    fig = fitness_over_generations(open_db("runs/evoforage.db"))
    fig.savefig("fitness.png")
"""

from __future__ import annotations

# no backend is chosen here: in Jupyter the inline backend shows each figure; the CLI picks
# Agg where it writes a file
import matplotlib.pyplot as plt
import numpy as np

from evoforage.analysis import data


def _empty(message: str):
    fig, ax = plt.subplots(figsize=(6, 3))
    ax.text(0.5, 0.5, message, ha="center", va="center")
    ax.set_axis_off()
    return fig


def _band(ax, frame, column, label, colour):
    """Median and interquartile band across runs of one configuration."""
    g = frame.groupby("generation")[column]
    med, q1, q3 = g.median(), g.quantile(0.25), g.quantile(0.75)
    ax.plot(med.index, med.values, color=colour, label=label)
    if frame.run_id.nunique() > 1:
        ax.fill_between(med.index, q1.values, q3.values, color=colour, alpha=0.2, lw=0)


def fitness_over_generations(conn, run_ids=None):
    """Best and mean, team and individual fitness per generation, one panel per configuration."""
    gens = data.generations(conn, run_ids)
    if gens.empty:
        return _empty("no generations recorded")
    configs = list(dict.fromkeys(gens.configuration))
    fig, axes = plt.subplots(len(configs), 2, figsize=(10, 3.2 * len(configs)), squeeze=False)
    for row, config in enumerate(configs):
        frame = gens[gens.configuration == config]
        runs = frame.run_id.nunique()
        for col, (kind, colours) in enumerate((("team", ("#1f4e79", "#7fb3d5")),
                                               ("individual", ("#d1495b", "#f4a3ae")))):
            ax = axes[row, col]
            _band(ax, frame, f"best_{kind}_fitness", f"best {kind}", colours[0])
            _band(ax, frame, f"mean_{kind}_fitness", f"mean {kind}", colours[1])
            ax.set_title(f"{config} ({runs} run{'s' * (runs > 1)}): {kind} fitness", fontsize=9)
            ax.set_xlabel("generation")
            ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def team_vs_individual(conn, run_ids=None):
    """Every evaluated team: team fitness against its best member's individual fitness.

    Selfish high scorers in poor teams sit bottom right; cooperative teams top right.
    """
    ev = data.evaluations(conn, run_ids)
    ev = ev[ev.team_fitness.notna()]
    if ev.empty:
        return _empty("no team evaluations recorded")
    fig, ax = plt.subplots(figsize=(6.5, 5))
    sc = ax.scatter(ev.max_individual_fitness, ev.team_fitness, c=ev.generation, cmap="viridis",
                    s=10, alpha=0.6)
    fig.colorbar(sc, ax=ax, label="generation")
    ax.set_xlabel("best member's individual fitness")
    ax.set_ylabel("team fitness")
    ax.set_title("team vs individual fitness of evaluated teams", fontsize=10)
    fig.tight_layout()
    return fig


def study_bars(conn, run_ids=None):
    """Figure 11 / 12 analogues: last-generation best team and individual fitness per
    morphology and task (mean ± std over seeds), sorted by the large task."""
    table = data.study_table(conn, run_ids)
    if table.empty:
        return _empty("no foraging runs recorded")
    tasks = [t for t in ("small", "medium", "large") if t in set(table.task)] or sorted(set(table.task))
    tasks += sorted(set(table.task) - set(tasks))
    sort_task = "large" if "large" in tasks else tasks[-1]
    order = (table[table.task == sort_task].sort_values("team_mean", ascending=False).morphology.tolist())
    order += sorted(set(table.morphology) - set(order))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    width = 0.8 / len(tasks)
    x = np.arange(len(order))
    for ax, kind in zip(axes, ("team", "individual")):
        for k, task in enumerate(tasks):
            sub = table[table.task == task].set_index("morphology").reindex(order)
            ax.bar(x + k * width, sub[f"{kind}_mean"], width, yerr=sub[f"{kind}_std"].fillna(0),
                   label=task, capsize=2)
        ax.set_xticks(x + width * (len(tasks) - 1) / 2, order)
        ax.set_title(f"max {kind} fitness at the last generation (mean ± std over seeds)", fontsize=9)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def tree_size_over_generations(conn, run_ids=None):
    """Mean and maximum tree size per generation: bloat."""
    gens = data.generations(conn, run_ids)
    if gens.empty:
        return _empty("no generations recorded")
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for config, frame in gens.groupby("configuration", sort=False):
        _band(ax, frame, "mean_size", f"{config} mean", None)
        ax.plot(frame.groupby("generation").max_size.max(), ls=":", lw=1, label=f"{config} max")
    ax.set_xlabel("generation")
    ax.set_ylabel("nodes")
    ax.legend(fontsize=7)
    ax.set_title("tree size over generations", fontsize=10)
    fig.tight_layout()
    return fig


def _tree_layout(text: str):
    """Nodes (label, depth) and parent links of a printed tree."""
    nodes, links, stack, token = [], [], [], ""

    def push(label):
        nodes.append(label)
        if stack:
            links.append((stack[-1], len(nodes) - 1))
        return len(nodes) - 1

    last = None
    for ch in text + " ":
        if ch in "(), ":
            if token:
                last = push(token)
                token = ""
            if ch == "(":
                stack.append(last)
            elif ch == ")":
                stack.pop()
        else:
            token += ch
    return nodes, links


def best_tree(conn, run_id: int):
    """The run's best tree drawn as a tree."""
    text, fitness = data.best_tree(conn, run_id)
    if text.startswith("["):
        text = text[1:-1].split('", "')[0].strip('"')
    nodes, links = _tree_layout(text)
    children = {i: [] for i in range(len(nodes))}
    for parent, child in links:
        children[parent].append(child)
    pos, next_x = {}, [0]

    def place(i, depth):
        if not children[i]:
            pos[i] = (next_x[0], -depth)
            next_x[0] += 1
        else:
            for c in children[i]:
                place(c, depth + 1)
            xs = [pos[c][0] for c in children[i]]
            pos[i] = (sum(xs) / len(xs), -depth)

    place(0, 0)
    width = max(4.0, 0.9 * next_x[0])
    depth = -min(y for _, y in pos.values()) + 1
    fig, ax = plt.subplots(figsize=(min(width, 30), 1.1 * depth + 1))
    for parent, child in links:
        (x0, y0), (x1, y1) = pos[parent], pos[child]
        ax.plot([x0, x1], [y0, y1], color="#999999", lw=0.8, zorder=1)
    for i, label in enumerate(nodes):
        x, y = pos[i]
        leaf = not children[i]
        ax.text(x, y, label, ha="center", va="center", fontsize=7, zorder=2,
                bbox=dict(boxstyle="round,pad=0.25", fc="#cfe8d5" if leaf else "#dbe7f3",
                          ec="#555555", lw=0.5))
    ax.set_axis_off()
    ax.set_title(f"run {run_id}: best tree (fitness {fitness:.2f}, {len(nodes)} nodes)", fontsize=9)
    fig.tight_layout()
    return fig


KINDS = {"fitness": fitness_over_generations, "cooperation": team_vs_individual,
         "study": study_bars, "size": tree_size_over_generations, "tree": best_tree}
