"""Exact cone sensing for all robots at once (numba-compiled).

A cone sensor sits on a robot's rim at ``bearing`` (radians, counter-clockwise from the
robot's heading) and sees the sector of radius ``range`` and half-angle ``fov / 2`` around
that direction. Its reading is the distance from the sensor to the nearest point of any
object *inside the sector*, and that object's kind. The nearest object hides whatever lies
behind it, so occlusion follows from "closest object only".

Objects are other robots (circles), resources (squares) and the four walls (segments on the
arena's inner faces). The nearest point of a convex object inside a sector is either the
object's own nearest point (when it lies in the sector) or a point where one of the two
boundary rays enters the object, so the test is exact: no sparse fan of rays.

The cone kernels take the robots, the mounts and the scene as named tuples (:class:`Robots`,
:class:`ConeMountArrays`, :class:`Scene`), which numba compiles as plain tuples of their
fields; :func:`sense_cones` is its steps in turn: the mounts' frames, every object as a circle,
the objects in a grid, then per robot its candidates bucketed by distance and per mount the
nearest object and wall.

``tests/foraging/test_geometry.py`` holds a plain, obviously correct reference (dense sampling of
the sector) that this kernel is checked against on random scenes.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from evoforage.primitives.foraging import KIND_NONE, KIND_RESOURCE, KIND_ROBOT, KIND_WALL

_TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")
def _angle_in_cone(dx, dy, dir_x, dir_y, cos_half):
    """True when the direction (dx, dy) lies within the cone around unit (dir_x, dir_y)."""
    norm = math.sqrt(dx * dx + dy * dy)
    if norm == 0.0:
        return True
    return (dx * dir_x + dy * dir_y) >= cos_half * norm - 1e-12


@njit(cache=True, inline="always")
def _ray_circle(ox, oy, ux, uy, cx, cy, radius):
    """Distance along the ray from (ox, oy) in unit direction (ux, uy) to the circle, or inf."""
    rx, ry = cx - ox, cy - oy
    t = rx * ux + ry * uy
    h2 = rx * rx + ry * ry - t * t
    r2 = radius * radius
    if h2 > r2:
        return np.inf
    s = math.sqrt(r2 - h2)
    if t + s < 0.0:
        return np.inf
    return max(t - s, 0.0)


@njit(cache=True, inline="always")
def _ray_segment(ox, oy, ux, uy, ax, ay, bx, by):
    """Distance along the ray to segment a-b, or inf when it misses."""
    ex, ey = bx - ax, by - ay
    denom = ux * ey - uy * ex
    if abs(denom) < 1e-15:
        return np.inf
    wx, wy = ax - ox, ay - oy
    t = (wx * ey - wy * ex) / denom
    s = (wx * uy - wy * ux) / denom
    if t < 0.0 or s < -1e-12 or s > 1.0 + 1e-12:
        return np.inf
    return t


@njit(cache=True, inline="always")
def _closest_on_segment(px, py, ax, ay, bx, by):
    ex, ey = bx - ax, by - ay
    len2 = ex * ex + ey * ey
    t = 0.0
    if len2 > 0.0:
        t = ((px - ax) * ex + (py - ay) * ey) / len2
        t = min(max(t, 0.0), 1.0)
    return ax + t * ex, ay + t * ey


@njit(cache=True, inline="always")
def _circle_misses_cone(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_, cx, cy, radius):
    """Cheap and conservative: True only when the circle cannot touch the infinite cone."""
    dx, dy = cx - ox, cy - oy
    if dx * dx + dy * dy <= radius * radius or _angle_in_cone(dx, dy, dir_x, dir_y, cos_half):
        return False
    for ux, uy in ((lx, ly), (rx_, ry_)):
        t = dx * ux + dy * uy
        if t >= 0.0 and abs(ux * dy - uy * dx) <= radius:
            return False
    return True


@njit(cache=True)
def _cone_circle(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_, cx, cy, radius):
    """Nearest distance from the sensor to the circle's part inside the (infinite) cone."""
    dx, dy = cx - ox, cy - oy
    dist = math.sqrt(dx * dx + dy * dy)
    if dist <= radius:
        return 0.0
    if _angle_in_cone(dx, dy, dir_x, dir_y, cos_half):
        return dist - radius
    return min(_ray_circle(ox, oy, lx, ly, cx, cy, radius),
               _ray_circle(ox, oy, rx_, ry_, cx, cy, radius))


@njit(cache=True, inline="always")
def _cone_segment(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_, ax, ay, bx, by):
    """Nearest distance from the sensor to the part of segment a-b inside the cone, or inf."""
    px, py = _closest_on_segment(ox, oy, ax, ay, bx, by)
    if _angle_in_cone(px - ox, py - oy, dir_x, dir_y, cos_half):
        return math.sqrt((px - ox) ** 2 + (py - oy) ** 2)
    return min(_ray_segment(ox, oy, lx, ly, ax, ay, bx, by),
               _ray_segment(ox, oy, rx_, ry_, ax, ay, bx, by))


@njit(cache=True, inline="always")
def _cone_box(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_, corners, b):
    """Nearest distance from the sensor to the part of square ``b`` (its counter-clockwise
    corners) inside the cone, or inf; 0 when the sensor is inside the square."""
    best2 = np.inf
    qx, qy = 0.0, 0.0
    inside = True
    for e in range(4):
        ax, ay = corners[b, e, 0], corners[b, e, 1]
        bx, by = corners[b, (e + 1) % 4, 0], corners[b, (e + 1) % 4, 1]
        if (bx - ax) * (oy - ay) - (by - ay) * (ox - ax) < 0.0:
            inside = False  # the sensor is to the right of a counter-clockwise edge
        px, py = _closest_on_segment(ox, oy, ax, ay, bx, by)
        d2 = (px - ox) ** 2 + (py - oy) ** 2
        if d2 < best2:
            best2, qx, qy = d2, px, py
    if inside:
        return 0.0
    if _angle_in_cone(qx - ox, qy - oy, dir_x, dir_y, cos_half):
        return math.sqrt(best2)
    hit = np.inf
    for e in range(4):
        ax, ay = corners[b, e, 0], corners[b, e, 1]
        bx, by = corners[b, (e + 1) % 4, 0], corners[b, (e + 1) % 4, 1]
        hit = min(hit, _ray_segment(ox, oy, lx, ly, ax, ay, bx, by),
                  _ray_segment(ox, oy, rx_, ry_, ax, ay, bx, by))
    return hit


@njit(cache=True)
def box_corners_into(box_pos, box_angle, box_half, out):
    """Write the corners (M, 4, 2) of square resources, counter-clockwise, into ``out``."""
    sx = (-1.0, 1.0, 1.0, -1.0)
    sy = (-1.0, -1.0, 1.0, 1.0)
    for b in range(box_pos.shape[0]):
        c, s = math.cos(box_angle[b]), math.sin(box_angle[b])
        h = box_half[b]
        for k in range(4):
            lx, ly = sx[k] * h, sy[k] * h
            out[b, k, 0] = box_pos[b, 0] + c * lx - s * ly
            out[b, k, 1] = box_pos[b, 1] + s * lx + c * ly
    return out


def box_corners(box_pos, box_angle, box_half):
    """Corners (M, 4, 2) of square resources, counter-clockwise."""
    return box_corners_into(box_pos, box_angle, box_half, np.empty((box_pos.shape[0], 4, 2)))


@njit(cache=True, inline="always")
def _bounding_circles(corners, out):
    """Each square's centre and half diagonal (its bounding circle) into ``out`` (M, 3)."""
    for b in range(corners.shape[0]):
        out[b, 0] = 0.5 * (corners[b, 0, 0] + corners[b, 2, 0])
        out[b, 1] = 0.5 * (corners[b, 0, 1] + corners[b, 2, 1])
        out[b, 2] = 0.5 * math.sqrt((corners[b, 2, 0] - corners[b, 0, 0]) ** 2
                                    + (corners[b, 2, 1] - corners[b, 0, 1]) ** 2)


@njit(cache=True)
def _grid(points, cell, arena_w, arena_h):
    """Points (rows x, y, ...) sorted into square cells of side ``cell`` over the arena (a
    counting sort): (cells across, cells down, cell_start, in_cell); the points of cell c
    are ``in_cell[cell_start[c]:cell_start[c + 1]]``, in index order."""
    total = points.shape[0]
    gx, gy = int(arena_w / cell) + 1, int(arena_h / cell) + 1
    cell_of = np.empty(total, dtype=np.int64)
    cell_start = np.zeros(gx * gy + 1, dtype=np.int64)
    for j in range(total):
        c = (min(max(int(points[j, 1] / cell), 0), gy - 1) * gx
             + min(max(int(points[j, 0] / cell), 0), gx - 1))
        cell_of[j] = c
        cell_start[c + 1] += 1
    for c in range(gx * gy):
        cell_start[c + 1] += cell_start[c]
    in_cell = np.empty(total, dtype=np.int64)
    fill = cell_start[:-1].copy()
    for j in range(total):
        in_cell[fill[cell_of[j]]] = j
        fill[cell_of[j]] += 1
    return gx, gy, cell_start, in_cell


@njit(cache=True, inline="always")
def _cells_within(x, y, reach, cell, gx, gy):
    """The columns x0..x1 and rows y0..y1 of the cells within ``reach`` of (x, y)."""
    return (min(max(int((x - reach) / cell), 0), gx - 1), min(max(int((x + reach) / cell), 0), gx - 1),
            min(max(int((y - reach) / cell), 0), gy - 1), min(max(int((y + reach) / cell), 0), gy - 1))


class Robots(NamedTuple):
    """The robots as the cone kernels see them: N circles, each an object the others see."""

    pos: np.ndarray       # float64 (N, 2)
    angle: np.ndarray     # float64 (N,): headings, radians
    radius: float
    measured: np.ndarray  # bool (N,): the robots whose readings are computed


class ConeMountArrays(NamedTuple):
    """K cone mounts, one entry per mount (radians and metres; the kernels' form of
    :class:`~.sensors.base.ConeMounts`)."""

    bearing: np.ndarray      # float64: counter-clockwise from the robot's heading
    half_fov: np.ndarray     # float64
    range: np.ndarray        # float64
    dead_zone: np.ndarray    # float64: read by cone_readings only
    report_kind: np.ndarray  # bool: read by cone_readings only


class Scene(NamedTuple):
    """What the robots see besides each other: the resources and the arena's walls."""

    corners: np.ndarray  # float64 (M, 4, 2): each square resource's corners, counter-clockwise
    width: float         # the arena, metres: its walls' inner faces are x = 0, x = width,
    height: float        # y = 0 and y = height


@njit(cache=True)
def sense_cones(robots, mounts, scene, out_dist, out_kind):
    """Fill ``out_dist`` (N, K) and ``out_kind`` (N, K) for the K cone ``mounts``
    (:class:`ConeMountArrays`) on each of the N :class:`Robots` in the :class:`Scene`; rows of
    robots whose ``measured`` is False are left as they are (every robot is still an object
    the others see).

    ``out_dist`` is ``inf`` and ``out_kind`` KIND_NONE where the sector holds nothing.

    Speed, not semantics: a robot's candidates come from the grid cells within its reach; they
    are visited nearest first (bucketed by a lower bound of their distance), so a mount stops
    looking as soon as everything left is farther than what it already sees; one outside the
    cone or farther than the best so far is skipped before the exact test. One body, not
    helpers: numba's inlined helpers cost this loop 15 % (measured), and it is most of a
    typed-sensor step.
    """
    robot_pos, robot_angle, robot_radius, measured = (robots.pos, robots.angle, robots.radius,
                                                      robots.measured)
    mount_bearing, mount_half_fov, mount_range = mounts.bearing, mounts.half_fov, mounts.range
    corners, arena_w, arena_h = scene.corners, scene.width, scene.height
    n = robot_pos.shape[0]
    k_mounts = mount_bearing.shape[0]
    m = corners.shape[0]
    # per mount, in the robot's frame: centre, left and right edge (cos, sin), cos and sin of
    # the half fov
    mount = np.empty((k_mounts, 8))
    max_range = 0.0
    for k in range(k_mounts):
        b, half = mount_bearing[k], mount_half_fov[k]
        mount[k, 0], mount[k, 1] = math.cos(b), math.sin(b)
        mount[k, 2], mount[k, 3] = math.cos(b + half), math.sin(b + half)
        mount[k, 4], mount[k, 5] = math.cos(b - half), math.sin(b - half)
        mount[k, 6], mount[k, 7] = math.cos(half), math.sin(half)
        max_range = max(max_range, mount_range[k])
    # every object as a circle: robots, then resources (their bounding circles)
    total = n + m
    obj = np.empty((total, 3))
    for j in range(n):
        obj[j, 0], obj[j, 1], obj[j, 2] = robot_pos[j, 0], robot_pos[j, 1], robot_radius
    _bounding_circles(corners, obj[n:])
    # a grid of cells at least a quarter of a reach wide and holding some 2 objects each,
    # objects sorted into it (a counting sort), so a robot looks only at the cells its
    # sensors can reach: linear in the swarm, not quadratic
    widest = robot_radius
    for j in range(total):
        widest = max(widest, obj[j, 2])
    grid_reach = max_range + robot_radius + widest
    cell = max(grid_reach / 4.0, math.sqrt(arena_w * arena_h * 2.0 / max(total, 1)), 1e-6)
    gx, gy, cell_start, in_cell = _grid(obj, cell, arena_w, arena_h)
    # candidates of one robot, ordered by distance bucket: a counting sort, O(candidates)
    n_buckets = 16  # distance buckets a robot's candidates are sorted into
    width = (max_range + robot_radius) / n_buckets
    per_width = 1.0 / width
    near = np.empty(total, dtype=np.int64)
    bucket = np.empty(total, dtype=np.int64)
    ordered = np.empty(total, dtype=np.int64)
    # per object, seen from the robot's centre: unit direction, and cos and sin of the widest
    # angle by which a sensor on the rim can see it off that direction
    view = np.empty((total, 4))
    start = np.empty(n_buckets + 1, dtype=np.int64)
    for i in range(n):
        if not measured[i]:
            continue
        px, py = robot_pos[i, 0], robot_pos[i, 1]
        ch, sh = math.cos(robot_angle[i]), math.sin(robot_angle[i])
        count = 0
        start[:] = 0
        x0, x1, y0, y1 = _cells_within(px, py, grid_reach, cell, gx, gy)
        for row in range(y0, y1 + 1):
            for t in range(cell_start[row * gx + x0], cell_start[row * gx + x1 + 1]):
                j = in_cell[t]
                dx, dy = obj[j, 0] - px, obj[j, 1] - py
                # a lower bound of the distance from any of the robot's sensors to object j
                reach = max_range + robot_radius + obj[j, 2]
                d2 = dx * dx + dy * dy
                if j == i or d2 > reach * reach:
                    continue
                d = math.sqrt(d2)
                lower = d - obj[j, 2] - robot_radius
                q = min(max(int(lower * per_width), 0), n_buckets - 1)
                per_d = 1.0 / d if d > 0.0 else np.inf
                spread = (obj[j, 2] + robot_radius) * per_d
                if spread < 1.0:
                    view[j, 0], view[j, 1] = dx * per_d, dy * per_d
                    view[j, 2], view[j, 3] = math.sqrt(1.0 - spread * spread), spread
                else:  # it overlaps the rim: any mount may see it
                    view[j, 0], view[j, 1], view[j, 2], view[j, 3] = 1.0, 0.0, -1.0, 0.0
                near[count], bucket[count] = j, q
                start[q + 1] += 1
                count += 1
        for q in range(n_buckets):
            start[q + 1] += start[q]
        for c in range(count):
            q = bucket[c]
            ordered[start[q]] = near[c]
            start[q] += 1
        # start[q] is now the end of bucket q, the start of bucket q + 1
        for k in range(k_mounts):
            dir_x = ch * mount[k, 0] - sh * mount[k, 1]
            dir_y = sh * mount[k, 0] + ch * mount[k, 1]
            lx = ch * mount[k, 2] - sh * mount[k, 3]
            ly = sh * mount[k, 2] + ch * mount[k, 3]
            rx_ = ch * mount[k, 4] - sh * mount[k, 5]
            ry_ = sh * mount[k, 4] + ch * mount[k, 5]
            cos_half, sin_half = mount[k, 6], mount[k, 7]
            ox = px + robot_radius * dir_x
            oy = py + robot_radius * dir_y
            best = mount_range[k]
            kind = KIND_NONE
            q = 0
            for c in range(count):
                while c >= start[q]:
                    q += 1
                if q * width > best:
                    break  # every object left is at least this far
                j = ordered[c]
                # outside the cone widened by the most a rim sensor sees off the centre line:
                # angle(direction, mount) > half fov + spread (only when that is below pi)
                if (view[j, 2] + cos_half > 0.0 and view[j, 0] * dir_x + view[j, 1] * dir_y
                        < cos_half * view[j, 2] - sin_half * view[j, 3]):
                    continue
                cx, cy, radius = obj[j, 0], obj[j, 1], obj[j, 2]
                if (cx - ox) ** 2 + (cy - oy) ** 2 > (best + radius) ** 2:
                    continue
                if j < n:
                    d = _cone_circle(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_,
                                     cx, cy, radius)
                    if d <= best:
                        best, kind = d, KIND_ROBOT
                else:
                    if _circle_misses_cone(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_,
                                           cx, cy, radius):
                        continue
                    d = _cone_box(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_, corners,
                                  j - n)
                    if d <= best:
                        best, kind = d, KIND_RESOURCE
            # the walls' inner faces, each only when its line is within the best distance
            if oy <= best:
                d = _cone_segment(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_,
                                  0.0, 0.0, arena_w, 0.0)
                if d <= best:
                    best, kind = d, KIND_WALL
            if arena_w - ox <= best:
                d = _cone_segment(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_,
                                  arena_w, 0.0, arena_w, arena_h)
                if d <= best:
                    best, kind = d, KIND_WALL
            if arena_h - oy <= best:
                d = _cone_segment(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_,
                                  arena_w, arena_h, 0.0, arena_h)
                if d <= best:
                    best, kind = d, KIND_WALL
            if ox <= best:
                d = _cone_segment(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_,
                                  0.0, arena_h, 0.0, 0.0)
                if d <= best:
                    best, kind = d, KIND_WALL
            out_dist[i, k] = np.inf if kind == KIND_NONE else best
            out_kind[i, k] = kind


@njit(cache=True)
def cone_readings(robots, mounts, column, scene, dist, kind, out):
    """Cone sensor records in one pass: value, distance, bearing, kind of mount ``k`` go to
    ``out[:, column[k]]``.

    value = 1 - (d - dead_zone) / (range - dead_zone), clipped to [0, 1]; 0 with nothing in
    view, when the distance column holds the range. A mount whose ``report_kind`` is False
    reports kind 0. Only the rows of robots whose ``measured`` is True are written. ``dist``
    and ``kind`` (N, K) are scratch.
    """
    sense_cones(robots, mounts, scene, dist, kind)
    measured, bearing, mount_range = robots.measured, mounts.bearing, mounts.range
    dead_zone, report_kind = mounts.dead_zone, mounts.report_kind
    for i in range(dist.shape[0]):
        if not measured[i]:
            continue
        for k in range(dist.shape[1]):
            d = dist[i, k]
            c = column[k]
            if kind[i, k] == KIND_NONE:
                out[i, c, 0] = 0.0
                out[i, c, 1] = mount_range[k]
            else:
                v = 1.0 - (d - dead_zone[k]) / (mount_range[k] - dead_zone[k])
                out[i, c, 0] = min(max(v, 0.0), 1.0)
                out[i, c, 1] = d
            out[i, c, 2] = bearing[k]
            out[i, c, 3] = kind[i, k] if report_kind[k] else 0.0


@njit(cache=True)
def cone_readings_from_python(pos, angle, radius, measured, bearing, half_fov, mount_range,
                              dead_zone, report_kind, column, corners, width, height, dist,
                              kind, out):
    """:func:`cone_readings` for a caller in Python, its named tuples built here: numba types
    a named-tuple argument in Python on every call (3.5 µs a call more than these arrays,
    measured), while the compiled episode builds them once in compiled code."""
    cone_readings(Robots(pos, angle, radius, measured),
                  ConeMountArrays(bearing, half_fov, mount_range, dead_zone, report_kind),
                  column, Scene(corners, width, height), dist, kind, out)


@njit(cache=True)
def disc_fraction(signed_depth, radius):
    """Fraction of a disc of ``radius`` inside a half-plane; ``signed_depth`` is the distance
    of its centre from the boundary, positive inside. Exact circular-segment area."""
    a = min(abs(signed_depth) / radius, 1.0)
    segment = (math.acos(a) - a * math.sqrt(1.0 - a * a)) / math.pi  # smaller cap / disc
    return 1.0 - segment if signed_depth >= 0.0 else segment


def footprint_fraction(signed_depth, radius: float) -> np.ndarray:
    """:func:`disc_fraction` over an array of depths."""
    depths = np.atleast_1d(np.asarray(signed_depth, dtype=np.float64))
    return np.array([disc_fraction(float(d), float(radius)) for d in depths]).reshape(np.shape(signed_depth))


@njit(cache=True)
def target_readings(robot_pos, axis, line, below, radius, threshold, column, measured, out):
    """Target-area records of mount ``k`` in ``out[:, column[k]]``: value = fraction >=
    threshold, raw = the fraction; only for robots whose ``measured`` is True."""
    for i in range(robot_pos.shape[0]):
        if not measured[i]:
            continue
        coord = robot_pos[i, axis]
        depth = line - coord if below else coord - line
        for k in range(radius.shape[0]):
            f = disc_fraction(depth, radius[k])
            c = column[k]
            out[i, c, 0] = 1.0 if f >= threshold[k] else 0.0
            out[i, c, 1] = f
            out[i, c, 2] = 0.0
            out[i, c, 3] = 0.0


@njit(cache=True)
def resources_inside(corners, axis, line, below, previous, out):
    """out[b] = every corner of resource b is inside the target area; returns whether any
    resource changed state since ``previous``."""
    changed = False
    for b in range(corners.shape[0]):
        inside = True
        for k in range(4):
            coord = corners[b, k, axis]
            if (line - coord if below else coord - line) < 0.0:
                inside = False
        out[b] = inside
        changed |= inside != previous[b]
    return changed


@njit(cache=True, inline="always")
def _separated(ax, ay, bx, by, px, py, qx, qy):
    """True when an edge normal of polygon p (the edge a-b) separates the quads p and q."""
    nx, ny = ay - by, bx - ax
    p_lo, p_hi, q_lo, q_hi = np.inf, -np.inf, np.inf, -np.inf
    for c in range(4):
        d = px[c] * nx + py[c] * ny
        p_lo, p_hi = min(p_lo, d), max(p_hi, d)
        d = qx[c] * nx + qy[c] * ny
        q_lo, q_hi = min(q_lo, d), max(q_hi, d)
    return p_hi <= q_lo or q_hi <= p_lo


@njit(cache=True)
def pickup_contacts(robot_pos, robot_angle, rect, corners, attached_to, n_attached,
                    robots_needed, collected, arena_w, arena_h, pairs):
    """(robot, resource) pairs whose pickup rectangle overlaps the resource, for free robots
    and resources that are not collected and have room for another robot, written to
    ``pairs`` in (robot, resource) order; returns their number.

    ``rect`` (4, 2) is the rectangle's corners in the robot's frame (x ahead). Two convex
    quadrilaterals overlap when none of their four edge directions separates them. Each robot
    looks only at the resources in the grid cells within its reach.
    """
    px = np.empty(4)
    py = np.empty(4)
    qx = np.empty(4)
    qy = np.empty(4)
    reach = 0.0
    for c in range(4):
        reach = max(reach, math.sqrt(rect[c, 0] ** 2 + rect[c, 1] ** 2))
    m = corners.shape[0]
    box = np.empty((m, 3))
    _bounding_circles(corners, box)
    widest = 0.0
    for b in range(m):
        widest = max(widest, box[b, 2])
    cell = max(reach + widest, math.sqrt(arena_w * arena_h * 4.0 / max(m, 1)))
    gx, gy, cell_start, in_cell = _grid(box, cell, arena_w, arena_h)
    hits = np.empty(m, dtype=np.int64)
    count = 0
    for i in range(robot_pos.shape[0]):
        if attached_to[i] >= 0:
            continue
        placed = False  # the rectangle's corners, computed once something is near
        n_hits = 0
        x0, x1, y0, y1 = _cells_within(robot_pos[i, 0], robot_pos[i, 1], reach + widest, cell,
                                       gx, gy)
        for row in range(y0, y1 + 1):
            for t in range(cell_start[row * gx + x0], cell_start[row * gx + x1 + 1]):
                b = in_cell[t]
                if collected[b] or n_attached[b] >= robots_needed[b]:
                    continue
                if ((box[b, 0] - robot_pos[i, 0]) ** 2 + (box[b, 1] - robot_pos[i, 1]) ** 2
                        > (reach + box[b, 2]) ** 2):
                    continue
                if not placed:
                    ch, sh = math.cos(robot_angle[i]), math.sin(robot_angle[i])
                    for c in range(4):
                        px[c] = robot_pos[i, 0] + ch * rect[c, 0] - sh * rect[c, 1]
                        py[c] = robot_pos[i, 1] + sh * rect[c, 0] + ch * rect[c, 1]
                    placed = True
                for c in range(4):
                    qx[c], qy[c] = corners[b, c, 0], corners[b, c, 1]
                if (_separated(px[0], py[0], px[1], py[1], px, py, qx, qy)
                        or _separated(px[1], py[1], px[2], py[2], px, py, qx, qy)
                        or _separated(qx[0], qy[0], qx[1], qy[1], px, py, qx, qy)
                        or _separated(qx[1], qy[1], qx[2], qy[2], px, py, qx, qy)):
                    continue
                # keep this robot's hits in resource order (there are rarely two)
                k = n_hits
                while k > 0 and hits[k - 1] > b:
                    hits[k] = hits[k - 1]
                    k -= 1
                hits[k] = b
                n_hits += 1
        for k in range(n_hits):
            pairs[count, 0], pairs[count, 1] = i, hits[k]
            count += 1
    return count
