"""The DQN study's results read back from the run store: the thesis's table (the mean reward
over the last 200 steps of every type × vision × task), its five findings checked (see
:func:`findings`), and its figures (learning curves, Figures 5.1/5.4/5.7; best and worst agent, Figure 5.2; heatmaps,
Figure 5.3). No JAX: a study's database can be read anywhere.

Runs are pooled only within one configuration: the labels (type, task, window, history) and
every recorded setting (mini-batch, target period, steps, ...) equal; a database holding one
label set under several settings is refused rather than mixed.
"""

from __future__ import annotations

import json
import math
import sqlite3
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evoforage.analysis.palette import OKABE_ITO
from evoforage.analysis.stats import (ALPHA, holm, mann_whitney_p, pooled_sd, rank_test_power,
                                      seeds_to_detect)
from evoforage.errors import StoreError
from evoforage.progress import plural

from .layout import SIZE, TASK1_GOAL, TASK2_GOALS, wall_grid
from .study import AGENT_TYPE_NAMES, VISIONS, setting_of

REFERENCE = "PS-None"
PRIORITISED = ("PS-PS", "PS-PUS", "PUS-PS")
GOALS = {1: (TASK1_GOAL,), 2: TASK2_GOALS}  # task 3's goal is anywhere
#: The early window, in steps: the reports whose moving average enters finding 1, and the band
#: the learning curves shade. The thesis (section 5.1.1, reading its Figure 5.1a) places the
#: prioritised types' lead at the very start: they "quickly reach an average return of 0.25,
#: but then flatten out", and the others catch up "some iterations later"; it gives no step
#: count. The window opens at the first moving average (200 steps, when ε has also reached its
#: floor) and closes at 1 000 steps, a fiftieth of a run, so that it holds the rise and not the
#: plateau after it. One window, used by the table, the figures and the docs alike.
EARLY_WINDOW = (200, 1000)
#: The difference that "no difference" (finding 5) rules out, in reward a step over the last
#: 200 steps: 0.05, one goal (+10) more in those 200 steps. The finding holds in a block only if
#: the test had at least POWER to see it.
NO_DIFFERENCE = 0.05
POWER = 0.8


@dataclass
class LearnerRun:
    run_id: int
    type: str
    task: int
    window: int
    history: int
    seed: int
    steps: np.ndarray          # [S] steps made at each report
    moving_average: np.ndarray # [S, A], NaN before the window is full
    final: np.ndarray          # [A], mean reward over the last 200 steps
    first_above: np.ndarray    # [A], step of the threshold crossing, -1 never
    visits: np.ndarray | None  # [8, 8] greedy visit counts of the trained agents
    setting: str               # every recorded setting beyond the labels
    wall_seconds: float        # its share of its group's worker time (one core)

    @property
    def vision(self) -> str:
        return f"{self.window}x{self.history}"

    @property
    def score(self) -> float:
        """The thesis's metric of a run: the agents' mean reward over the last 200 steps."""
        return float(np.mean(self.final))


def load_runs(db) -> list[LearnerRun]:
    """Every finished DQN run of the database (unfinished ones are left out)."""
    from evoforage.store.db import RunStore

    path = Path(db)
    if not path.is_file():
        raise StoreError(f"no run database at {db}")
    # the store's reader: nothing is written beside the file, so a read-only share works
    store = RunStore(path, read_only=True)
    try:
        rows = store.conn.execute(
            "SELECT r.run_id, r.labels_json, r.config_json, r.seed, r.wall_seconds, e.generation,"
            " e.metrics_json"
            " FROM runs r JOIN evaluations e USING (run_id)"
            " WHERE r.problem = 'sharing' AND r.status = 'finished'"
            " AND json_extract(r.config_json, '$.learner') = 'dqn'"
            " ORDER BY r.run_id, e.generation").fetchall()
    except sqlite3.DatabaseError as err:
        raise StoreError(f"{db}: cannot read the run database ({err})") from None
    finally:
        store.close()
    chunks: dict[int, list] = {}
    heads: dict[int, tuple] = {}
    for run_id, labels, config, seed, wall, _, metrics in rows:
        try:
            chunks.setdefault(run_id, []).append(json.loads(metrics))
            if run_id not in heads:
                heads[run_id] = (json.loads(labels), json.loads(config), seed, wall)
        except json.JSONDecodeError:
            raise StoreError(f"{db}: run {run_id}: a stored row is not valid JSON") from None
    out = []
    for run_id, parts in chunks.items():
        labels, config, seed, wall = heads[run_id]
        last = parts[-1]
        try:
            world = config["run"]["world"]
            setting = json.dumps(setting_of(config), sort_keys=True)
            describe_setting(setting)  # every setting the table and figures name is there
            out.append(LearnerRun(
                run_id=run_id, type=labels["type"], task=int(world["task"]),
                window=int(world["window"]), history=int(world["history"]), seed=int(seed),
                steps=np.array([s for p in parts for s in p["step"]]),
                moving_average=np.array([row for p in parts for row in p["moving_average"]],
                                        dtype=float),
                final=np.array(last["final"], dtype=float),
                first_above=np.array(last["first_above"]),
                visits=None if last.get("visits") is None else np.array(last["visits"]),
                setting=setting, wall_seconds=float(wall)))
        except (KeyError, TypeError, ValueError) as err:
            raise StoreError(f"{db}: run {run_id}: its rows are not a DQN study run ({err})") from None
    _check_settings(out, db)
    return out


def _check_settings(runs: list[LearnerRun], db) -> None:
    seen: dict[tuple, str] = {}
    for r in runs:
        key = (r.type, r.task, r.window, r.history)
        if seen.setdefault(key, r.setting) != r.setting:
            raise StoreError(f"{db}: {r.type} task {r.task} vision {r.vision} was run under two "
                             f"settings (run {r.run_id} differs); put each setting's study in "
                             f"its own database")


def describe_setting(setting: str) -> str:
    """The settings a run's figures and table name, from its :attr:`LearnerRun.setting`."""
    config = json.loads(setting)
    agent = config["run"]["agent"]
    return (f"{config['steps']:,} steps, B = {agent['batch_size']}, target period "
            f"{agent['target_period']}, {agent['optimizer']}, TD target {agent['td_target']}, "
            f"resets {agent['resets']}, insert at {agent['insert_priority']} priority")


def configurations(runs: list[LearnerRun]) -> dict[tuple, list[LearnerRun]]:
    """(task, vision, type) → its runs, in the thesis's order."""
    out: dict[tuple, list[LearnerRun]] = {}
    order = {t: i for i, t in enumerate(AGENT_TYPE_NAMES)}
    visions = {f"{n}x{h}": i for i, (n, h) in enumerate(VISIONS)}
    for r in sorted(runs, key=lambda r: (r.task, visions[r.vision], order[r.type], r.seed)):
        out.setdefault((r.task, r.vision, r.type), []).append(r)
    return out


def _early(run: LearnerRun) -> float:
    """The agents' mean moving average over the reports of :data:`EARLY_WINDOW`."""
    low, high = EARLY_WINDOW
    keep = (run.steps >= low) & (run.steps <= high)
    return float(np.nanmean(run.moving_average[keep]))


def no_difference(x, y, difference: float = NO_DIFFERENCE, alpha: float = ALPHA,
                  power: float = POWER) -> dict:
    """Whether samples ``x`` and ``y`` show "no difference": ``"does not hold"`` when the
    two-sided Mann–Whitney test finds one at ``alpha``; ``"holds"`` when it finds none and had
    at least ``power`` to find a shift of ``difference``; ``"undecided"`` otherwise. The power
    and the runs each sample would need are the shared rule's
    (:func:`evoforage.analysis.stats.rank_test_power` and
    :func:`~evoforage.analysis.stats.seeds_to_detect`, at the pooled standard deviation of the
    samples). Fewer than two runs in either sample: undecided."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    out = {"difference": difference, "p": mann_whitney_p(x, y), "power": 0.0, "runs_needed": None}
    if len(x) < 2 or len(y) < 2:
        return {**out, "verdict": "undecided"}
    sd = pooled_sd(x, y)
    out["power"] = rank_test_power(difference, sd, len(x), len(y), alpha=alpha)
    out["runs_needed"] = seeds_to_detect(difference, sd, alpha=alpha, power=power)
    verdict = ("does not hold" if out["p"] <= alpha else
               "holds" if out["power"] >= power else "undecided")
    return {**out, "verdict": verdict}


def best_and_worst(first_above) -> tuple[np.ndarray, np.ndarray]:
    """``(best, worst)`` agent index of every run [R]: the first and the last agent whose moving
    average exceeded the threshold (an agent that never did counts as last; ties go to the lower
    index)."""
    first = np.asarray(first_above)
    never = np.iinfo(np.int64).max
    when = np.where(first < 0, never, first.astype(np.int64))
    return np.argmin(when, axis=-1), np.argmax(when, axis=-1)


# --------------------------------------------------------------------------- the table
def table(runs: list[LearnerRun]) -> dict:
    """The last-200-step reward of every configuration (mean ± std over runs), its
    Mann–Whitney p-value against PS-None of the same task and vision, and Holm's verdict over
    the four comparisons of that task and vision."""
    if not runs:
        raise StoreError("the database holds no finished DQN study run (evoforage sharing study)")
    configs = configurations(runs)
    rows = []
    for (task, vision) in sorted({(t, v) for t, v, _ in configs}, key=lambda k: (k[0], _vorder(k[1]))):
        block = {ty: [r.score for r in configs[(task, vision, ty)]]
                 for ty in AGENT_TYPE_NAMES if (task, vision, ty) in configs}
        reference = block.get(REFERENCE)
        pvalues = ({ty: mann_whitney_p(v, reference) for ty, v in block.items() if ty != REFERENCE}
                   if reference is not None else {})
        significant = holm(pvalues)
        for ty, values in block.items():
            rows.append({"task": task, "vision": vision, "type": ty, "runs": len(values),
                         "mean": float(np.mean(values)),
                         "std": float(np.std(values, ddof=1)) if len(values) > 1 else math.nan,
                         "p": pvalues.get(ty), "significant": significant.get(ty)})
    return {"rows": rows, "setting": describe_setting(runs[0].setting), "alpha": ALPHA}


def markdown_table(out: dict) -> str:
    """:func:`table`'s rows as a Markdown table, one row per task × vision and a column per
    agent type (the README's layout): ``+0.245 ± 0.129``, with ``(p 7.3e-13\\*)`` beside every
    type but PS-None (``\\*``: significant after Holm); ``–`` where the type has no runs."""
    def cell(row) -> str:
        text = f"{row['mean']:+.3f}" if row["std"] != row["std"] else \
            f"{row['mean']:+.3f} ± {row['std']:.3f}"
        if row["p"] is not None:
            star = "\\*" if row["significant"] else ""
            text += f" (p {row['p']:.3g}{star})"
        return text

    blocks: dict[tuple, dict] = {}
    for row in out["rows"]:
        blocks.setdefault((row["task"], row["vision"]), {})[row["type"]] = row
    lines = ["| task | vision | " + " | ".join(AGENT_TYPE_NAMES) + " |",
             "|---|---|" + "---|" * len(AGENT_TYPE_NAMES)]
    for (task, vision), rows in blocks.items():
        n, h = vision.split("x")
        cells = [cell(rows[t]) if t in rows else "–" for t in AGENT_TYPE_NAMES]
        lines.append(f"| {task} | {n} × {n} × {h} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _vorder(vision: str) -> int:
    return [f"{n}x{h}" for n, h in VISIONS].index(vision)


# --------------------------------------------------------------------------- the findings
def findings(runs: list[LearnerRun]) -> list[dict]:
    """The thesis's five findings, each checked in every task × vision block of the study:

    1. prioritised sharing (PS-PS, PS-PUS, PUS-PS) learns faster early: its mean moving
       average over :data:`EARLY_WINDOW` is above PS-None's;
    2. PS-None ends highest: its last-200-step reward is above every other type's;
    3. PS-PS is the worst with the large observation spaces (9 × 9): lowest of the five;
    4. randomly sharing agents (PS-US) end below non-sharing ones (PS-None);
    5. (section 6.2) "in no benchmark does linearly reducing either the learning sampling or
       the messaging sampling make a difference with respect to each other": PS-PUS and
       PUS-PS end alike.

    For 1–4 a block "holds" when the ordering holds and every comparison in it is significant
    (Mann–Whitney, Holm over the block's comparisons), "holds, not significant" when the
    ordering holds only, and "does not hold" otherwise. Finding 5 is a claim of no difference:
    a block is :func:`no_difference`'s verdict on the two types' last-200-step rewards (each
    block tested alone at α, uncorrected, since a correction would only make a difference
    harder to find), "undecided" unless the test had the power to see a difference of
    :data:`NO_DIFFERENCE`.
    """
    configs = configurations(runs)
    blocks = sorted({(t, v) for t, v, _ in configs}, key=lambda k: (k[0], _vorder(k[1])))
    out = []

    def check(number, text, block_filter, comparisons):
        verdicts = []
        for task, vision in blocks:
            if not block_filter(vision):
                continue
            pairs = comparisons(task, vision)
            if not pairs:
                continue
            ordered = all(np.mean(hi) > np.mean(lo) for hi, lo in pairs.values())
            significant = holm({k: mann_whitney_p(hi, lo) for k, (hi, lo) in pairs.items()})
            verdict = ("holds" if ordered and all(significant.values()) else
                       "holds, not significant" if ordered else "does not hold")
            verdicts.append({"task": task, "vision": vision, "verdict": verdict,
                             "pairs": {k: [float(np.mean(hi)), float(np.mean(lo))]
                                       for k, (hi, lo) in pairs.items()}})
        out.append({"finding": number, "text": text, "blocks": verdicts})

    def scores(task, vision, ty, measure=lambda r: r.score):
        return [measure(r) for r in configs.get((task, vision, ty), [])]

    def prioritised_faster(task, vision):
        ref = scores(task, vision, REFERENCE, _early)
        return {ty: (scores(task, vision, ty, _early), ref) for ty in PRIORITISED
                if ref and scores(task, vision, ty)}

    def none_highest(task, vision):
        ref = scores(task, vision, REFERENCE)
        return {ty: (ref, scores(task, vision, ty)) for ty in AGENT_TYPE_NAMES
                if ty != REFERENCE and ref and scores(task, vision, ty)}

    def ps_ps_worst(task, vision):
        worst = scores(task, vision, "PS-PS")
        return {ty: (scores(task, vision, ty), worst) for ty in AGENT_TYPE_NAMES
                if ty != "PS-PS" and worst and scores(task, vision, ty)}

    def random_below(task, vision):
        ref, us = scores(task, vision, REFERENCE), scores(task, vision, "PS-US")
        return {"PS-US": (ref, us)} if ref and us else {}

    every = lambda vision: True  # noqa: E731
    low, high = EARLY_WINDOW
    check(1, f"prioritised sharing learns faster early (the moving average over steps "
             f"{low:,}-{high:,})", every, prioritised_faster)
    check(2, "PS-None ends highest", every, none_highest)
    check(3, "PS-PS is the worst with the large observation spaces (9 x 9)",
          lambda vision: vision.startswith("9x"), ps_ps_worst)
    check(4, "randomly sharing agents (PS-US) end below non-sharing ones (PS-None)",
          every, random_below)

    verdicts = []
    for task, vision in blocks:
        learning, messaging = scores(task, vision, "PUS-PS"), scores(task, vision, "PS-PUS")
        if not (learning and messaging):
            continue
        test = no_difference(learning, messaging)
        note = (f"p = {test['p']:.3g}; power {test['power']:.2f} to see a difference of "
                f"{NO_DIFFERENCE} with {len(learning)} and {len(messaging)} runs"
                + (f" (needs about {test['runs_needed']} runs of each for {POWER})"
                   if test["runs_needed"] is not None else ""))
        verdicts.append({"task": task, "vision": vision, "verdict": test["verdict"], "note": note,
                         "test": test, "pairs": {"PUS-PS vs PS-PUS": [float(np.mean(learning)),
                                                                      float(np.mean(messaging))]}})
    out.append({"finding": 5, "text": "reducing the learning or the messaging sampling's "
                                      "prioritisation (PUS-PS against PS-PUS) makes no "
                                      "difference", "blocks": verdicts})
    return out


# --------------------------------------------------------------------------- the figures
#: One colour per agent type in every figure, from the colour-blind-safe palette, yellow left
#: out (too pale for a thin line on white).
COLOURS = dict(zip(AGENT_TYPE_NAMES, (OKABE_ITO[k] for k in (0, 1, 2, 4, 5))))


def _grid(n_rows, n_cols, width=3.6, height=2.8, sharey=False, extra_height=0.9,
          extra_width=0.4):
    """Panels of ``width`` x ``height`` inches, the figure no wider than they are (a single
    panel must fill its canvas, not sit in a fixed-width one)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(n_rows, n_cols, squeeze=False, sharey=sharey,
                             figsize=(width * n_cols + extra_width, height * n_rows + extra_height))
    return fig, axes


def _step_axis(ax) -> None:
    """Steps in thousands, a few ticks: narrow panels must not run their labels together."""
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(5))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x / 1000:g}k" if x else "0"))
    ax.set_xlabel("step")


FOOTER = 5  # points: the small type under the panels


def _title(fig, title: str, setting: str, note: str = "", fontsize: float = 9) -> float:
    """One short line of title above the panels; under them, in small type wrapped to the
    figure's width, what the marks mean (``note``) and the run's setting (the figure says what
    it was made from; the title stays one line inside the canvas). Returns the footer's height
    as a fraction of the figure's, for the layout to keep clear."""
    fig.suptitle(title, fontsize=fontsize)
    text = f"{note}; {setting}" if note else setting
    lines = textwrap.wrap(text, max(30, int(fig.get_figwidth() * 22)))  # 5-pt characters a line
    fig.text(0.5, 0.01, "\n".join(lines), ha="center", va="bottom", fontsize=FOOTER,
             color="0.35", linespacing=1.2)
    return (len(lines) * FOOTER * 1.2 / 72 + 0.05) / fig.get_figheight()


def _held(configs, what: str) -> str:
    """What the database holds, for an error: each task and vision with its types and runs."""
    blocks: dict[tuple, list[str]] = {}
    for (t, v, ty), group in configs.items():
        blocks.setdefault((t, v), []).append(f"{ty} {len(group)}")
    if not blocks:
        return "it holds no finished DQN run"
    return f"it holds {what}: " + "; ".join(
        f"task {t} vision {v} ({', '.join(types)})"
        for (t, v), types in sorted(blocks.items(), key=lambda kv: (kv[0][0], _vorder(kv[0][1]))))


def plot_curves(runs: list[LearnerRun]):
    """The thesis's Figures 5.1, 5.4 and 5.7: a row per task, a panel per vision setting, the
    agents' moving-average reward over the steps for each type (mean over runs, band: the
    interquartile range of the runs)."""
    configs = configurations(runs)
    tasks = sorted({t for t, _, _ in configs})
    visions = sorted({v for _, v, _ in configs}, key=_vorder)
    lone = len(tasks) * len(visions) == 1  # one panel: one column (3.5 in) wide
    fig, axes = _grid(len(tasks), len(visions), width=3.1 if lone else 3.6,
                      height=2.4 if lone else 2.8, extra_height=0.9)
    for i, task in enumerate(tasks):
        for j, vision in enumerate(visions):
            ax = axes[i][j]
            n, h = vision.split("x")
            ax.set_title(f"task {task}, {n} x {n} x {h}", fontsize=9)
            ax.axvspan(*EARLY_WINDOW, color="grey", alpha=0.12, lw=0)  # finding 1's window
            if not any(configs.get((task, vision, ty)) for ty in AGENT_TYPE_NAMES):
                # a study still running: say so rather than draw empty axes
                ax.text(0.5, 0.5, "no finished runs yet", ha="center", va="center",
                        transform=ax.transAxes, color="grey")
                ax.set_xticks([])
                ax.set_yticks([])
                continue
            for ty in AGENT_TYPE_NAMES:
                group = configs.get((task, vision, ty))
                if not group:
                    continue
                steps = group[0].steps
                curves = np.array([np.mean(r.moving_average, axis=1) for r in group])  # NaN before 200 steps
                keep = ~np.isnan(curves).any(axis=0)
                ax.plot(steps[keep], curves[:, keep].mean(axis=0), color=COLOURS[ty], lw=1.2,
                        label=f"{ty} ({plural(len(group), 'run')})")
                lo, hi = np.percentile(curves[:, keep], [25, 75], axis=0)
                ax.fill_between(steps[keep], lo, hi, color=COLOURS[ty], alpha=0.12, lw=0)
            _step_axis(ax)
            if j == 0:
                ax.set_ylabel("moving-average reward")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=6, loc="best")
    low, high = EARLY_WINDOW
    footer = _title(fig, "DQN learning curves, mean over runs", describe_setting(runs[0].setting),
                    f"band: the interquartile range of the runs; grey: the early window "
                    f"({low:,}-{high:,} steps)")
    fig.tight_layout(rect=(0, footer, 1, 1))
    return fig


#: the types the two-settings figure compares: no sharing, random and prioritised sharing
COMPARED_TYPES = ("PS-None", "PS-US", "PS-PS")


def _settings_apart(a: str, b: str) -> tuple[str, str]:
    """What tells two runs' settings apart, as ``name value`` of each side."""
    def flat(d, prefix=""):
        out = {}
        for k, v in d.items():
            if isinstance(v, dict):
                out.update(flat(v, f"{prefix}{k}."))
            else:
                out[f"{prefix}{k}"] = v
        return out

    fa, fb = flat(json.loads(a)), flat(json.loads(b))
    keys = sorted(k for k in set(fa) | set(fb) if fa.get(k) != fb.get(k))
    return (", ".join(f"{k.rsplit('.', 1)[-1]} {fa.get(k)}" for k in keys),
            ", ".join(f"{k.rsplit('.', 1)[-1]} {fb.get(k)}" for k in keys))


def plot_settings(runs: list[LearnerRun], other: list[LearnerRun], task: int = 1,
                  types=COMPARED_TYPES):
    """Two studies that differ in one setting (e.g. the reset rule) in one figure: a panel per
    vision both hold on ``task``, each type's mean moving average over its runs, solid for
    ``runs`` and dashed for ``other``, one colour per type."""
    if {r.setting for r in runs} & {r.setting for r in other}:
        raise StoreError("the two databases hold runs of the same setting; --against takes a "
                         "study that differs in one (e.g. --resets)")
    solid, dashed = configurations(runs), configurations(other)
    visions = sorted({v for t, v, ty in solid if t == task and ty in types}
                     & {v for t, v, ty in dashed if t == task and ty in types}, key=_vorder)
    if not visions:
        raise StoreError(f"the two databases share no vision of task {task} with "
                         f"{', '.join(types)}: the first {_held(solid, 'these')}; the second "
                         f"{_held(dashed, 'these')}")
    label_a, label_b = _settings_apart(runs[0].setting, other[0].setting)
    fig, axes = _grid(1, len(visions), width=3.1 if len(visions) == 1 else 3.6, height=2.6,
                      extra_height=1.1)
    for ax, vision in zip(axes[0], visions):
        n, h = vision.split("x")
        ax.set_title(f"task {task}, {n} x {n} x {h}", fontsize=9)
        ax.axvspan(*EARLY_WINDOW, color="grey", alpha=0.12, lw=0)
        for ty in types:
            for configs, style in ((solid, "-"), (dashed, "--")):
                group = configs.get((task, vision, ty))
                if not group:
                    continue
                curves = np.array([np.mean(r.moving_average, axis=1) for r in group])
                keep = ~np.isnan(curves).any(axis=0)
                ax.plot(group[0].steps[keep], curves[:, keep].mean(axis=0), color=COLOURS[ty],
                        ls=style, lw=1.1)
        _step_axis(ax)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("moving-average reward")
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=COLOURS[ty], lw=1.5) for ty in types] + [
        Line2D([], [], color="0.3", ls="-"), Line2D([], [], color="0.3", ls="--")]
    runs_of = {}
    for configs in (solid, dashed):
        for (t, v, ty), group in configs.items():
            if t == task and v in visions and ty in types:
                runs_of.setdefault(id(configs), set()).add(len(group))
    n_a, n_b = (", ".join(str(k) for k in sorted(runs_of[id(c)])) for c in (solid, dashed))
    low, high = EARLY_WINDOW
    footer = _title(fig, f"Task {task} under two settings", describe_setting(runs[0].setting),
                    f"lines: the mean over runs; grey: the early window ({low:,}-{high:,} "
                    f"steps); the setting of the solid lines")
    fig.legend(handles, list(types) + [f"solid: {label_a} ({n_a} runs each)",
                                       f"dashed: {label_b} ({n_b} runs each)"],
               loc="lower center", ncol=2, fontsize=6, frameon=False,
               bbox_to_anchor=(0.5, footer))
    rows = math.ceil(len(handles) / 2)  # the legend's, 6-pt lines
    fig.tight_layout(rect=(0, footer + rows * 6 * 1.5 / 72 / fig.get_figheight(), 1, 1))
    return fig


def _threshold_block(configs, task, vision) -> tuple[int, str]:
    """The task and vision the threshold figure shows: the ones asked for, or (None) the first
    the database holds, in the thesis's order; a StoreError that lists what it holds."""
    held = sorted({(t, v) for t, v, _ in configs}, key=lambda k: (k[0], _vorder(k[1])))
    pick = [(t, v) for t, v in held if task in (None, t) and vision in (None, v)]
    if not pick:
        asked = " ".join(x for x in (f"task {task}" if task is not None else "",
                                     f"vision {vision}" if vision is not None else "") if x)
        raise StoreError(f"the database holds no finished run of {asked}; "
                         + _held(configs, "finished runs of"))
    return pick[0]


def plot_threshold(runs: list[LearnerRun], task: int | None = None, vision: str | None = None):
    """The thesis's Figure 5.2: for each type, the moving average of every run's best agent
    (the first to exceed the reward threshold) and worst agent (the last), averaged over runs.
    ``task`` / ``vision`` None: the first the database holds (task 1, 3x1 in a whole study)."""
    from matplotlib.lines import Line2D

    configs = configurations(runs)
    task, vision = _threshold_block(configs, task, vision)
    types = [ty for ty in AGENT_TYPE_NAMES if (task, vision, ty) in configs]
    # two panels a row: the figure is one column (3.5 in) wide, as a paper prints it
    cols = min(2, len(types))
    rows = -(-len(types) // cols)
    fig, axes = _grid(rows, cols, width=1.6 if cols == 2 else 3.1, height=1.35 if cols == 2 else 2.2,
                      sharey=True, extra_height=0.75, extra_width=0.3 if cols == 2 else 0.4)
    flat = [ax for row in axes for ax in row]
    for ax, ty in zip(flat, types):
        group = configs[(task, vision, ty)]
        best, worst = best_and_worst(np.array([r.first_above for r in group]))
        steps = group[0].steps
        for which, picks, style in (("best", best, "-"), ("worst", worst, "--")):
            curve = np.array([r.moving_average[:, a] for r, a in zip(group, picks)])
            keep = ~np.isnan(curve).any(axis=0)
            ax.plot(steps[keep], curve[:, keep].mean(axis=0), style, color=COLOURS[ty], lw=1.1,
                    label=f"{which} agent")
        ax.axhline(0.1, color="black", lw=0.7, ls=":", label="threshold 0.1")
        ax.set_title(f"{ty} ({plural(len(group), 'run')})", fontsize=7, pad=2)
        _step_axis(ax)
        ax.tick_params(labelsize=6)
        ax.xaxis.label.set_size(6)
        if ax in (row[0] for row in axes):
            ax.set_ylabel("moving-avg. reward", fontsize=6)
        ax.grid(alpha=0.3)
    for ax in flat[len(types):]:
        ax.set_axis_off()
    # one legend for every panel, off the lines: in an empty slot, else below the panels
    handles = [Line2D([], [], color="0.2", ls="-", label="best agent (first past 0.1)"),
               Line2D([], [], color="0.2", ls="--", label="worst agent (last)"),
               Line2D([], [], color="black", ls=":", lw=0.7, label="threshold 0.1")]
    n, h = vision.split("x")
    footer = _title(fig, f"Best and worst agent of each run, task {task}, {n} x {n} x {h}",
                    describe_setting(runs[0].setting),
                    "each line the mean over the runs of the panel's type", fontsize=7)
    if len(flat) > len(types):
        flat[-1].legend(handles=handles, loc="center", fontsize=6, frameon=False)
        bottom = footer
    else:
        fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=6, frameon=False,
                   bbox_to_anchor=(0.5, footer), borderaxespad=0.2, handlelength=1.6,
                   columnspacing=0.9, handletextpad=0.4)
        bottom = footer + 0.2 / fig.get_figheight()
    # the title's line kept clear: the panels' own titles start under it
    fig.tight_layout(rect=(0, bottom, 1, 1 - 0.16 / fig.get_figheight()), pad=0.3, h_pad=0.4,
                     w_pad=0.3)
    return fig


def plot_heatmaps(runs: list[LearnerRun], agent_type: str | None = None):
    """The thesis's Figure 5.3 (5.6, 5.9): a row per task, a panel per vision setting, how
    often the trained agents of ``agent_type`` stood on each cell over the greedy steps with
    learning off, summed over the runs, as a share of all visits; walls grey. ``agent_type``
    None: PS-None (the thesis's) if the database holds its heatmaps, else the first type that
    has some."""
    from matplotlib.colors import ListedColormap, Normalize
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.ticker import PercentFormatter

    configs = configurations(runs)
    with_maps = {ty: [(t, v) for t, v, y in configs if y == ty
                      and any(r.visits is not None for r in configs[(t, v, y)])]
                 for ty in AGENT_TYPE_NAMES}
    if agent_type is None:
        agent_type = next((ty for ty in (REFERENCE, *AGENT_TYPE_NAMES) if with_maps[ty]),
                          REFERENCE)
    keys = with_maps.get(agent_type, [])
    if not keys:
        holding = [f"{ty} ({len(k)} task x vision)" for ty, k in with_maps.items() if k]
        raise StoreError(f"the database holds no heatmap of {agent_type}; "
                         + (f"it holds heatmaps of {', '.join(holding)}" if holding else
                            _held(configs, "finished runs, none with a heatmap (a study run "
                                           "with --heatmap-steps 0 records none), of")))
    tasks = sorted({t for t, _ in keys})
    visions = sorted({v for _, v in keys}, key=_vorder)
    side = 1.65 if len(tasks) * len(visions) > 1 else 2.75  # a lone panel: one column wide
    # room on the right for the colour bar, its ticks and its label
    bar_room = 0.75
    fig, axes = _grid(len(tasks), len(visions), width=side, height=side + 0.05, extra_height=0.9,
                      extra_width=bar_room)
    walls = wall_grid()
    shares = {}
    for task in tasks:
        for vision in visions:
            group = [r for r in configs.get((task, vision, agent_type), []) if r.visits is not None]
            if group:
                counts = np.sum([r.visits for r in group], axis=0).astype(float)
                shares[(task, vision)] = (np.ma.masked_array(counts / counts.sum(), mask=walls),
                                          len(group))
    # one scale for every panel, so that panels compare by colour
    norm = Normalize(vmin=0, vmax=max(float(sh.max()) for sh, _ in shares.values()))
    image = None
    for i, task in enumerate(tasks):
        for j, vision in enumerate(visions):
            ax = axes[i][j]
            if (task, vision) not in shares:
                ax.set_axis_off()
                continue
            share, count = shares[(task, vision)]
            image = ax.imshow(share, cmap="viridis", norm=norm)
            ax.imshow(np.ma.masked_array(np.ones(walls.shape), mask=~walls),
                      cmap=ListedColormap(["#8c8c8c"]))
            for gx, gy in GOALS.get(task, ()):
                ax.plot(gx, gy, "x", color="white", ms=6, mew=2)
            ax.set_xticks([])
            ax.set_yticks([])
            n, h = vision.split("x")
            ax.set_title(f"task {task}, {n} x {n} x {h} ({plural(count, 'run')})", fontsize=7)
    width, height = fig.get_figwidth(), fig.get_figheight()
    footer = _title(fig, f"Where the trained {agent_type} agents stand",
                    describe_setting(runs[0].setting),
                    "visits over the greedy steps with learning off, summed over the runs")
    top, bottom = 1 - 0.45 / height, footer + 0.3 / height
    right = 1 - bar_room / width
    fig.subplots_adjust(left=0.1 / width, right=right, top=top, bottom=bottom, wspace=0.08,
                        hspace=0.25)
    bar = fig.colorbar(image, cax=fig.add_axes((right + 0.06 / width, bottom + 0.05,
                                                0.08 / width, top - bottom - 0.1)),
                       format=PercentFormatter(xmax=1, decimals=1))
    bar.set_label("share of visits", fontsize=7)
    bar.ax.tick_params(labelsize=6)
    fig.legend(handles=[Patch(color="#8c8c8c", label="wall"),
                        Line2D([], [], marker="x", ls="", color="black", mew=2,
                               label="goal (an agent reaching it respawns)")],
               loc="lower center", ncol=2, fontsize=6, frameon=False,
               bbox_to_anchor=(0.5, footer), borderaxespad=0.1)
    return fig
