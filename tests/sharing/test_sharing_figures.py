"""The sharing study's figures as a reader checks them, on hand-built runs (no training): one-line
titles, the threshold legend off the panels, heatmap panels filling the canvas on one colour
scale, colours from the colour-blind-safe palette, and the plots defaulting to what the
database holds (each refusal says what it does hold)."""

import json

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from evoforage.analysis.palette import OKABE_ITO
from evoforage.errors import StoreError
from evoforage.problems.sharing.layout import wall_grid
from evoforage.problems.sharing.results import (
    LearnerRun, plot_curves, plot_heatmaps, plot_settings, plot_threshold,
)

SETTING = json.dumps({"steps": 2000, "run": {"agent": {
    "batch_size": 8, "target_period": 100, "optimizer": "adam", "td_target": "double",
    "resets": "terminal", "insert_priority": "max"}}})


def run(run_id, type_, task, window, history, visits=True, agents=3, setting=SETTING):
    rng = np.random.default_rng(run_id)
    steps = np.arange(100, 2001, 100)
    average = np.cumsum(rng.uniform(0, 0.02, (len(steps), agents)), axis=0)
    average[0] = np.nan  # before the 200-step window is full
    counts = rng.integers(0, 50, (8, 8)) * ~wall_grid() if visits else None
    return LearnerRun(run_id=run_id, type=type_, task=task, window=window, history=history,
                      seed=run_id, steps=steps, moving_average=average,
                      final=average[-1], first_above=np.array([300, 900, -1][:agents]),
                      visits=counts, setting=setting, wall_seconds=1.0)


def smoke_like():
    """What the README's smoke study holds: PS-PS only, task 2, vision 3x1."""
    return [run(k, "PS-PS", 2, 3, 1) for k in range(2)]


def one_line(fig) -> str:
    title = fig._suptitle.get_text()
    assert "\n" not in title
    return title


def test_threshold_defaults_to_what_the_database_holds():
    fig = plot_threshold(smoke_like())
    assert one_line(fig) == "Best and worst agent of each run, task 2, 3 x 3 x 1"
    assert fig.texts[-1].get_text().startswith("each line the mean over the runs")
    (ax,) = fig.axes
    assert ax.get_legend() is None  # the legend sits below the panels, not over the lines
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == [
        "best agent (first past 0.1)", "worst agent (last)", "threshold 0.1"]
    best, worst, threshold = ax.get_lines()
    assert best.get_color() == worst.get_color() == OKABE_ITO[2]  # PS-PS, third type


def test_threshold_refusal_lists_what_the_database_holds():
    with pytest.raises(StoreError) as err:
        plot_threshold(smoke_like(), task=1, vision="3x1")
    assert str(err.value) == ("the database holds no finished run of task 1 vision 3x1; it holds "
                              "finished runs of: task 2 vision 3x1 (PS-PS 2)")


def test_heatmaps_default_to_a_type_that_has_them_and_fill_the_canvas():
    runs = smoke_like() + [run(5, "PS-PS", 2, 9, 5)]
    fig = plot_heatmaps(runs)
    assert one_line(fig).startswith("Where the trained PS-PS agents stand")
    panels = [ax for ax in fig.axes if ax.get_images()]
    assert [ax.get_title() for ax in panels] == ["task 2, 3 x 3 x 1 (2 runs)",
                                                 "task 2, 9 x 9 x 5 (1 run)"]
    # one colour scale for every panel, and the panels span most of the figure's width
    assert len({ax.get_images()[0].norm.vmax for ax in panels}) == 1
    left = min(ax.get_position().x0 for ax in panels)
    right = max(ax.get_position().x1 for ax in panels)
    assert left < 0.1 and right - left > 0.7


def test_heatmap_refusals_list_what_the_database_holds():
    with pytest.raises(StoreError) as err:
        plot_heatmaps(smoke_like(), "PS-None")
    assert str(err.value) == ("the database holds no heatmap of PS-None; it holds heatmaps of "
                              "PS-PS (1 task x vision)")
    with pytest.raises(StoreError) as err:
        plot_heatmaps([run(0, "PS-US", 1, 3, 1, visits=False)])
    assert str(err.value) == ("the database holds no heatmap of PS-None; it holds finished runs, "
                              "none with a heatmap (a study run with --heatmap-steps 0 records "
                              "none), of: task 1 vision 3x1 (PS-US 1)")


def test_curves_have_a_one_line_title_and_palette_colours():
    runs = [run(k, ty, 1, 3, 1) for k, ty in enumerate(("PS-None", "PS-US", "PUS-PS"))]
    fig = plot_curves(runs)
    one_line(fig)
    (ax,) = fig.axes
    assert [line.get_color() for line in ax.get_lines()] == [OKABE_ITO[0], OKABE_ITO[1],
                                                            OKABE_ITO[5]]  # no pale yellow
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [
        "PS-None (1 run)", "PS-US (1 run)", "PUS-PS (1 run)"]


@pytest.mark.parametrize("draw", [plot_threshold, plot_heatmaps, plot_curves])
def test_a_smoke_study_s_lone_panel_is_one_column_with_every_text_inside_the_canvas(draw):
    # one column (3.5 in) as a paper prints it: the title, the legends, the colour bar's
    # labels and the settings line under the panels all on the canvas, none cut at an edge
    fig = draw(smoke_like())
    assert fig.get_figwidth() == pytest.approx(3.5)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    canvas = fig.bbox
    artists = [fig._suptitle, *fig.texts, *fig.legends]
    artists += [a for ax in fig.axes for a in (ax.title, ax.xaxis.label, ax.yaxis.label,
                                               *ax.get_yticklabels(), ax.get_legend()) if a]
    for artist in artists:
        if artist.get_visible() and (not hasattr(artist, "get_text") or artist.get_text()):
            box = artist.get_window_extent(renderer)
            assert (box.x0 >= -1 and box.x1 <= canvas.x1 + 1 and box.y0 >= -1
                    and box.y1 <= canvas.y1 + 1), (getattr(artist, "get_text", str)(), box)


BOOTSTRAP = SETTING.replace('"terminal"', '"bootstrap"')


def test_two_settings_share_a_panel_per_vision_solid_against_dashed():
    types = ("PS-None", "PS-US", "PS-PS")
    terminal = [run(k, ty, 1, 3, v, setting=SETTING) for k, (ty, v) in
                enumerate([(ty, v) for ty in types for v in (1, 5)] * 2)]
    bootstrap = [run(100 + k, ty, 1, 3, 1, setting=BOOTSTRAP) for k, ty in
                 enumerate(types * 3)] + [run(200, "PS-PUS", 1, 3, 1, setting=BOOTSTRAP)]
    fig = plot_settings(terminal, bootstrap)
    assert one_line(fig) == "Task 1 under two settings"
    (ax,) = fig.axes  # only 3 x 3 x 1 is in both; PS-PUS is not compared
    lines = ax.get_lines()
    assert [(ln.get_color(), ln.get_linestyle()) for ln in lines] == [
        (OKABE_ITO[k], style) for k in (0, 1, 2) for style in ("-", "--")]
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == [
        "PS-None", "PS-US", "PS-PS", "solid: resets terminal (2 runs each)",
        "dashed: resets bootstrap (3 runs each)"]


def test_two_settings_refuse_one_setting_twice_and_no_shared_vision():
    runs = [run(k, "PS-None", 1, 3, 1) for k in range(2)]
    with pytest.raises(StoreError, match="same setting"):
        plot_settings(runs, [run(9, "PS-None", 1, 3, 1)])
    with pytest.raises(StoreError, match="share no vision of task 1.*task 1 vision 9x5"):
        plot_settings(runs, [run(9, "PS-None", 1, 9, 5, setting=BOOTSTRAP)])
