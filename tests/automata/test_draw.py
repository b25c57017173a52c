"""The drawing's layout keeps the promises of ``evoforage/automata/draw.py``: each rule label
on its own edge, no box over another, arrowheads on the target's border, one column wide,
the same picture every run."""

import struct

import pytest

from evoforage.automata.draw import COLUMN_INCHES, draw_hierarchy, layout_panel, panels_of
from evoforage.problems.foraging.automata.vocabulary import build_hierarchy, load_automaton


#: a state no rule leads to ("lost") with rules of its own, one of them into the start
ORPHAN = """
name: orphan
start: ahead
states:
  ahead:
    behaviour: Forward
    transitions:
      - if TimeInState >= 5: done
  lost:
    behaviour: RotateLeft(0.5)
    transitions:
      - if CanSee(resource): ahead
      - if TimeInState >= 12: done
  done:
    behaviour: Done
"""


def orphan_hierarchy(tmp_path):
    path = tmp_path / "orphan.yaml"
    path.write_text(ORPHAN)
    return build_hierarchy(load_automaton(path))


def hierarchies():
    return [build_hierarchy(load_automaton("forager")),
            build_hierarchy(load_automaton("goto"), args=("resource",))]


def overlap(a, b) -> bool:
    return abs(a.x - b.x) < (a.w + b.w) / 2 - 1e-6 and abs(a.y - b.y) < (a.h + b.h) / 2 - 1e-6


def on_border(box, point, tol=1e-6) -> bool:
    x, y = point
    inside = abs(x - box.x) <= box.w / 2 + tol and abs(y - box.y) <= box.h / 2 + tol
    edge = abs(abs(x - box.x) - box.w / 2) < tol or abs(abs(y - box.y) - box.h / 2) < tol
    return inside and edge


@pytest.mark.parametrize("which", [0, 1, "orphan"])
def test_labels_sit_on_their_own_edges_and_no_box_covers_another(which, tmp_path):
    nodes = orphan_hierarchy(tmp_path) if which == "orphan" else hierarchies()[which]
    for node in panels_of(nodes):
        panel = layout_panel(node, nodes)
        boxes = panel.boxes
        assert not [(i, j) for i in range(len(boxes)) for j in range(i)
                    if overlap(boxes[i], boxes[j])]
        # one label per (state, next state), holding each of its rules once, numbered
        auto = node.automaton
        wanted = {(k, auto.index(r.target)) for k, name in enumerate(auto.state_names)
                  for r in auto.states[name].rules if auto.index(r.target) != k}
        assert set(panel.label_of.values()) == wanted
        # each label's two edges: source -> label (no arrowhead), label -> target (arrowhead)
        ends = {}
        for pts, arrow in panel.edges:
            start = next(i for i, b in enumerate(boxes) if on_border(b, pts[0]))
            end = next(i for i, b in enumerate(boxes) if on_border(b, pts[-1]))
            ends.setdefault(start, []).append((end, arrow))
            if arrow:  # the arrowhead's segment ends on the target state's border
                assert boxes[end].kind != "label"
        for label, (k, target) in panel.label_of.items():
            assert (label, False) in ends[k]
            assert ends[label] == [(target, True)]


def test_the_picture_is_one_column_wide_and_the_same_every_run(tmp_path):
    nodes = hierarchies()[0]
    draw_hierarchy(nodes, str(tmp_path / "a.png"))
    draw_hierarchy(nodes, str(tmp_path / "b.png"))
    a, b = (tmp_path / "a.png").read_bytes(), (tmp_path / "b.png").read_bytes()
    width, height = struct.unpack(">II", a[16:24])  # the PNG header's IHDR
    assert width == round(COLUMN_INCHES * 300)
    assert height > width  # three panels stacked in the column
    assert a == b


def test_a_state_no_rule_reaches_is_drawn_and_the_start_stays_on_top(tmp_path):
    nodes = orphan_hierarchy(tmp_path)
    (node,) = panels_of(nodes)
    panel = layout_panel(node, nodes)
    states = panel.boxes[:len(node.automaton.state_names)]
    start = states[node.start]
    assert all(start.y - start.h / 2 <= b.y - b.h / 2 + 1e-6 for b in panel.boxes)
    draw_hierarchy(nodes, str(tmp_path / "a.png"))
    draw_hierarchy(nodes, str(tmp_path / "b.png"))
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
