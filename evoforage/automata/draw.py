"""Drawing a hierarchy of automata: one panel per automaton, states as boxes, rules on edges.

World-independent: it reads only the built hierarchy (:func:`~.model.build_hierarchy`).

**Layout.** Each automaton is laid out by grandalf's Sugiyama (layered) layout. grandalf is
chosen over the alternatives because it is pure Python and small: networkx has no layered
layout of its own (it hands that to Graphviz), and Graphviz's Python bindings need the
system's Graphviz programs, which a pip install does not bring. Each transition
``A -> B`` (all of A's rules that lead to B, numbered in the order they are tried) becomes
*two* edges through a vertex of its own, ``A -> [label] -> B``, so the layout places the
label's box like a state's: on its own edge, never over another label or a state. A state
box's size is its text's; the start state is the top layer, with an entry arrow. An edge
ends in an arrowhead where it meets the target's box (the segment is clipped to the box's
border). Edges the layout had to turn round to rank a cycle are drawn in their true
direction.

**Print size.** The figure is one journal column wide (:data:`COLUMN_INCHES`); a panel's
coordinates are points of the printed page, so text sizes are true print sizes; a panel too
wide for the column scales the drawing down as a whole (text too), no further than
:data:`MIN_FONT` points. Panels are stacked in one column, each as tall as its graph, so no
part of the canvas is left empty; all panels share one scale, so a font size means the same
in each. Tested in ``tests/automata/test_draw.py`` (layout
properties: labels on their own edges, no two boxes overlapping, arrowheads on the target's
border).
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass, field

from evoforage.automata.expressions import unparse
from evoforage.outputs import save_figure

#: one journal column (inches), the printed width of the figure
COLUMN_INCHES = 3.5
#: the font size (points) of state boxes at full scale; rule labels are one point smaller
FONT = 7.0
#: the smallest font (points) a panel is scaled down to
MIN_FONT = 4.5
LABEL_WRAP = 22  # characters per line of a rule
PAD = 2.5        # points of padding inside a box
MARGIN = 6.0     # points around a panel
TITLE = 9.0      # points of a panel's title
ARROW_GAP = 6.0  # points between the arrowheads on one side of a box

BASIC_FACE, AUTOMATON_FACE, DONE_FACE = "#d6e6f5", "#fbe3b5", "#dddddd"
EDGE_COLOUR, LABEL_COLOUR = "#333333", "#7a1f1f"


@dataclass
class Box:
    """A laid-out vertex: its centre and size in points, what it shows."""

    text: str
    w: float
    h: float
    kind: str                      # "basic", "automaton", "done", "label"
    x: float = 0.0
    y: float = 0.0

    def border_point(self, toward: tuple[float, float]) -> tuple[float, float]:
        """Where the segment from the centre toward ``toward`` leaves the box."""
        dx, dy = toward[0] - self.x, toward[1] - self.y
        if dx == 0 and dy == 0:
            return self.x, self.y
        sx = (self.w / 2) / abs(dx) if dx else float("inf")
        sy = (self.h / 2) / abs(dy) if dy else float("inf")
        s = min(sx, sy, 1.0)
        return self.x + dx * s, self.y + dy * s


@dataclass
class Panel:
    """One automaton laid out: its boxes (states, then labels), its edges as polylines from
    a box's border to a box's border (``arrow``: ends at a state), its extent in points."""

    title: str
    boxes: list[Box]
    start: int
    edges: list[tuple[list[tuple[float, float]], bool]] = field(default_factory=list)
    label_of: dict[int, tuple[int, int]] = field(default_factory=dict)  # label -> (from, to)
    width: float = 0.0
    height: float = 0.0


def _text_size(text: str, size: float) -> tuple[float, float]:
    """(width, height) in points of ``text`` (lines) at ``size`` points."""
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextToPath

    prop = FontProperties(size=size)
    measure = TextToPath()
    lines = text.split("\n")
    width = max(measure.get_text_width_height_descent(line or " ", prop, ismath=False)[0]
                for line in lines)
    return width, len(lines) * size * 1.25


def _atomic(rule: str) -> str:
    """The rule with each comparison kept on one line (no-break spaces around its
    operator)."""
    for op in ("<=", ">=", "==", "!=", "<", ">"):
        rule = rule.replace(f" {op} ", f"\u00a0{op}\u00a0")
    return rule


def _state_text(node, k: int) -> tuple[str, str]:
    """A state's box text as its file writes it (parameters unbound) and its kind."""
    state = node.automaton.states[node.automaton.state_names[k]]
    if state.automaton is not None:
        return f"{state.name}\n[{state.automaton}]", "automaton"
    kind = "done" if state.behaviour.name == "Done" else "basic"
    return f"{state.name}\n{state.behaviour}", kind


def layout_panel(node, nodes) -> Panel:
    """The automaton of ``node`` laid out at full scale (see the module docstring)."""
    from grandalf.graphs import Edge, Vertex, graph_core
    from grandalf.layouts import SugiyamaLayout

    auto = node.automaton
    args = ", ".join(f"{k}={v}" for k, v in node.args.items())
    boxes, stays = [], {}
    for k in range(len(auto.state_names)):
        text, kind = _state_text(node, k)
        boxes.append([text, kind])
    groups: dict[tuple[int, int], list[str]] = {}
    for k, name in enumerate(auto.state_names):
        # the rules as the file writes them (parameters unbound: the title binds them)
        for order, rule in enumerate(auto.states[name].rules):
            text = "else" if rule.condition is None else unparse(rule.condition)
            target = auto.index(rule.target)
            line = textwrap.fill(f"{order + 1}.\u00a0{_atomic(text)}", LABEL_WRAP,
                                 subsequent_indent="   ", break_long_words=False)
            if target == k:
                stays.setdefault(k, []).append(line)
            else:
                groups.setdefault((k, target), []).append(line)
    for k, lines in stays.items():  # a rule that keeps the state: inside the box
        boxes[k][0] += "\nstays if " + "\n".join(lines)
    panel = Panel(auto.name + (f"({args})" if args else ""), [], node.start)
    ends = [0] * len(boxes)  # edge ends on a state's busier side (at most)
    for k, target in groups:
        ends[k] += 1
        ends[target] += 1
    for (text, kind), n_ends in zip(boxes, ends):
        w, h = _text_size(text, FONT)
        # wide enough that the arrowheads on one side stand apart
        panel.boxes.append(Box(text, max(w + 2 * PAD, ARROW_GAP * (n_ends + 1) / 0.8),
                               h + 2 * PAD, kind))
    for (k, target), lines in groups.items():
        text = "\n".join(lines)
        w, h = _text_size(text, FONT - 1)
        panel.label_of[len(panel.boxes)] = (k, target)
        panel.boxes.append(Box(text, w + 2 * PAD, h + 2 * PAD, "label"))

    class _View:
        def __init__(self, box):
            self.w, self.h, self.xy = box.w, box.h, (0.0, 0.0)

    class _EdgeView:
        def setpath(self, pts):
            self.pts = [tuple(p) for p in pts]

    links = [(k, label) for label, (k, _) in panel.label_of.items()] + \
        [(label, target) for label, (_, target) in panel.label_of.items()]
    edges = []
    x_offset = 0.0
    # each connected part side by side (a state no rule reaches stands apart); the parts
    # are built here in a fixed order, since grandalf's own Graph orders a part's edges
    # through a set of objects hashed by address, which changes the layout run to run
    for part in _components(len(panel.boxes), links):
        vertices = {i: Vertex(i) for i in part}
        for i, v in vertices.items():
            v.view = _View(panel.boxes[i])
        part_edges = [Edge(vertices[a], vertices[b]) for a, b in links if a in vertices]
        for e in part_edges:
            e.view = _EdgeView()
        edges += part_edges
        sug = SugiyamaLayout(graph_core(list(vertices.values()), part_edges))
        sug.xspace, sug.yspace = 4.0, 14.0
        sug.dw, sug.dh = 6.0, 6.0  # a long edge's bend points: thin, not a median box
        root = vertices[node.start if node.start in vertices else part[0]]
        # the layers start at the start state and at each state no rule leads to (in index
        # order, so the picture is the same every run); an edge into the start from a state
        # it does not reach is turned, as a cycle's are, so the start stays on the top layer
        roots = [root] + [v for i, v in vertices.items() if v is not root and not v.e_in()]
        sug.g.get_scs_with_feedback(roots)
        turned = [e for e in part_edges if e.feedback or e.v[1] is root]
        sug.init_all(roots=roots, inverted_edges=turned)
        sug.draw(1)
        shift = x_offset - min(v.view.xy[0] - v.view.w / 2 for v in vertices.values())
        for i, v in vertices.items():
            panel.boxes[i].x = v.view.xy[0] + shift
            panel.boxes[i].y = v.view.xy[1]
        for e in part_edges:
            e.view.pts = [(x + shift, y) for x, y in e.view.pts]
        x_offset = max(panel.boxes[i].x + panel.boxes[i].w / 2 for i in part) + 16.0
    paths = []
    for e in edges:
        pts = list(e.view.pts)
        a, b = e.v[0].data, e.v[1].data
        if (pts[0][0], pts[0][1]) != (panel.boxes[a].x, panel.boxes[a].y):
            pts.reverse()  # grandalf gives a turned edge backwards
        paths.append((a, b, pts))
    ports = _ports(paths, panel.boxes)
    for k, (a, b, pts) in enumerate(paths):
        panel.edges.append((_route(pts, panel.boxes[a], panel.boxes[b], panel.boxes,
                                   ports[k, 0], ports[k, 1]),
                            panel.boxes[b].kind != "label"))
    # origin at the panel's top left, y down (layer 0, the start, at the top)
    x0 = min(b.x - b.w / 2 for b in panel.boxes)
    y0 = min(b.y - b.h / 2 for b in panel.boxes) - 16.0  # room for the entry arrow
    for b in panel.boxes:
        b.x, b.y = b.x - x0, b.y - y0
    panel.edges = [([(x - x0, y - y0) for x, y in pts], arrow) for pts, arrow in panel.edges]
    panel.width = max([b.x + b.w / 2 for b in panel.boxes]
                      + [x for pts, _ in panel.edges for x, _ in pts])
    panel.height = max([b.y + b.h / 2 for b in panel.boxes]
                       + [y for pts, _ in panel.edges for _, y in pts])
    return panel


def _components(n: int, links: list[tuple[int, int]]) -> list[list[int]]:
    """The connected parts of the vertices ``0 .. n-1``, each sorted, in order of their
    smallest vertex."""
    part = list(range(n))

    def find(i):
        while part[i] != i:
            part[i] = part[part[i]]
            i = part[i]
        return i

    for a, b in links:
        part[find(a)] = find(b)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return sorted(groups.values())


def _ports(paths: list, boxes: list[Box]) -> dict:
    """Where each edge leaves its source and enters its target: the ends on one side of a
    box spread evenly along it, ordered by where their other end lies, so arrowheads and
    lines do not meet in one point. ``{(edge, 0 or 1): x}``."""
    sides: dict[tuple[int, int], list] = {}
    for k, (a, b, pts) in enumerate(paths):
        down = pts[1][1] > pts[0][1]
        sides.setdefault((a, 1 if down else -1), []).append((pts[1][0], k, 0))
        sides.setdefault((b, -1 if down else 1), []).append((pts[-2][0], k, 1))
    ports = {}
    for (box, side), ends in sides.items():
        bx = boxes[box]
        ends.sort()
        usable = bx.w * 0.8
        for i, (_, k, end) in enumerate(ends):
            ports[k, end] = bx.x - usable / 2 + usable * (i + 1) / (len(ends) + 1)
    return ports


def _route(pts: list, a: Box, b: Box, boxes: list[Box], x_out: float, x_in: float
           ) -> list[tuple[float, float]]:
    """An edge's polyline through its layout points (centres of ``a``, of the dummy vertices
    of a long edge, of ``b``): vertical inside each layer's band (as tall as the layer's
    tallest box), diagonal only in the gaps between layers, where no box is; it leaves
    ``a`` at ``x_out`` and enters ``b`` at ``x_in`` (:func:`_ports`) through the sides facing
    the next layer, so the arrowhead sits on ``b``'s border."""
    def half_band(y):
        return max((bx.h / 2 for bx in boxes if abs(bx.y - y) < 1e-6), default=0.0)

    def sign(d):
        return 1.0 if d > 0 else -1.0

    if any(abs(p[1] - q[1]) < 1e-6 for p, q in zip(pts, pts[1:])):  # one layer: straight
        return [a.border_point(pts[1]), *pts[1:-1], b.border_point(pts[-2])]
    out = []
    last = len(pts) - 1
    for i, (x, y) in enumerate(pts):
        hb = half_band(y)
        if i == 0:
            d = sign(pts[1][1] - y)
            out += [(x_out, y + d * a.h / 2), (x_out, y + d * hb)]
        elif i == last:
            d = sign(y - pts[-2][1])
            out += [(x_in, y - d * hb), (x_in, y - d * b.h / 2)]
        else:
            d = sign(y - pts[i - 1][1])
            out += [(x, y - d * hb), (x, y + d * hb)]
    route = [out[0]]
    for p in out[1:]:
        if abs(p[0] - route[-1][0]) > 1e-9 or abs(p[1] - route[-1][1]) > 1e-9:
            route.append(p)
    return route


def panels_of(nodes) -> list:
    """Each automaton of the hierarchy once (by name and arguments), root first."""
    panels, seen = [], set()
    for node in nodes:
        key = (node.automaton.name, tuple(sorted(node.args.items())))
        if key not in seen:
            seen.add(key)
            panels.append(node)
    return panels


def draw_hierarchy(nodes, path: str, inputs: tuple = ()) -> None:
    """One panel per automaton of the hierarchy (each used automaton once, root first),
    stacked in one column of :data:`COLUMN_INCHES`: states as boxes (a sub-automaton's state
    thick-framed and naming it, Done states grey, the start state with an entry arrow),
    transitions as arrows through a box of their rules, numbered in the order they are
    tried. Written through :func:`evoforage.outputs.save_figure`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    width_pt = COLUMN_INCHES * 72
    laid = [layout_panel(node, nodes) for node in panels_of(nodes)]
    # one scale for every panel, so a font size means the same in each
    scale = max(MIN_FONT / FONT, min([1.0] + [(width_pt - 2 * MARGIN) / p.width
                                              for p in laid]))
    scales = [scale] * len(laid)
    heights = [p.height * s + 2 * MARGIN + TITLE * 1.6 for p, s in zip(laid, scales)]
    total = sum(heights)
    fig = plt.figure(figsize=(COLUMN_INCHES, total / 72))
    top = total
    for panel, scale, h in zip(laid, scales, heights):
        top -= h
        ax = fig.add_axes((0, top / total, 1, h / total))
        ax.set_axis_off()
        ax.set_xlim(0, width_pt)
        ax.set_ylim(h, 0)  # points, y down
        _draw_panel(ax, panel, scale, width_pt, h)
    try:
        save_figure(fig, path, inputs, dpi=300)
    finally:
        plt.close(fig)


def _draw_panel(ax, panel: Panel, scale: float, width_pt: float, height_pt: float) -> None:
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch, Rectangle

    ox = (width_pt - panel.width * scale) / 2
    oy = TITLE * 1.6 + MARGIN

    def at(x, y):
        return ox + x * scale, oy + y * scale

    ax.text(width_pt / 2, MARGIN / 2, panel.title, ha="center", va="top", fontsize=TITLE,
            fontweight="bold")
    ax.add_patch(Rectangle((1, 1), width_pt - 2, height_pt - 2, fill=False, ec="#bbbbbb",
                           lw=0.5))
    for pts, arrow in panel.edges:
        xy = [at(x, y) for x, y in pts]
        for a, b in zip(xy[:-2], xy[1:-1]):
            ax.plot([a[0], b[0]], [a[1], b[1]], color=EDGE_COLOUR, lw=0.7, zorder=1,
                    solid_capstyle="butt")
        ax.add_patch(FancyArrowPatch(xy[-2], xy[-1], arrowstyle="-|>" if arrow else "-",
                                     mutation_scale=6, lw=0.7, color=EDGE_COLOUR,
                                     shrinkA=0, shrinkB=0, zorder=1))
    for k, box in enumerate(panel.boxes):
        x, y = at(box.x, box.y)
        w, h = box.w * scale, box.h * scale
        if box.kind == "label":
            ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h, boxstyle="square,pad=0",
                                        fc="white", ec="#d9a0a0", lw=0.4, zorder=3))
            ax.text(x - w / 2 + PAD * scale, y, box.text, ha="left", va="center",
                    fontsize=(FONT - 1) * scale, color=LABEL_COLOUR, zorder=4,
                    linespacing=1.1)
            continue
        face = {"basic": BASIC_FACE, "automaton": AUTOMATON_FACE, "done": DONE_FACE}[box.kind]
        ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h,
                                    boxstyle=f"round,pad=0,rounding_size={2 * scale}",
                                    fc=face, ec="black",
                                    lw=1.6 if box.kind == "automaton" else 0.6, zorder=3))
        name, _, rest = box.text.partition("\n")
        ax.text(x, y, f"$\\bf{{{_tex_escape(name)}}}$\n{rest}" if rest else name,
                ha="center", va="center", fontsize=FONT * scale, zorder=4, linespacing=1.1)
        if k == panel.start:
            ax.add_patch(FancyArrowPatch((x, y - h / 2 - 12 * scale), (x, y - h / 2),
                                         arrowstyle="-|>", mutation_scale=6, lw=0.9,
                                         color="black", shrinkA=0, shrinkB=0, zorder=2))
            ax.text(x + 2 * scale, y - h / 2 - 8 * scale, "start", ha="left", va="center",
                    fontsize=(FONT - 1) * scale, zorder=4)


def _tex_escape(name: str) -> str:
    return name.replace("\\", "").replace("_", r"\_").replace(" ", r"\ ").replace("$", "")
