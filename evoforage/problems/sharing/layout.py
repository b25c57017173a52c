"""The map, the moves and the goal locations, shared by the JAX world and its Python reference.
Plain numpy, no JAX: the reference must not depend on the compiled path."""

from __future__ import annotations

import numpy as np

# The thesis draws its 8 × 8 map only as a figure (Figure 4.3: yellow walls, blue floor); the
# text gives no cell list. This map is a reconstruction that keeps every stated property: 8 × 8,
# coordinates [x, y] with [0, 0] top left, the goals [5, 5], [2, 6] and [2, 3] on floor, all floor
# cells connected, and a distinct wall footprint for every floor cell once the window is 5 × 5 or
# larger (the thesis: uniqueness "only breaks down when very small ranges of vision are used").
# Rows are y (top to bottom), columns are x (left to right); '#' is wall.
MAP_ROWS = (
    "........",
    ".##..#..",
    ".....#..",
    ".#.....#",
    ".#.##...",
    "....#...",
    "#.....#.",
    "...#....",
)
SIZE = 8

# Actions (1) Up, (2) Down, (3) Left, (4) Right of the thesis, numbered 0..3 here, as [dx, dy].
MOVES = np.array([[0, -1], [0, 1], [-1, 0], [1, 0]], dtype=np.int32)

# Task 1's goal; task 2's rotation, in order; task 3 draws its goals.
TASK1_GOAL = (5, 5)
TASK2_GOALS = ((5, 5), (2, 6), (2, 3))


def wall_grid() -> np.ndarray:
    """The map as a boolean [y, x] array, True on walls."""
    return np.array([[c == "#" for c in row] for row in MAP_ROWS], dtype=bool)
