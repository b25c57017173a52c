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

``tests/test_geometry.py`` holds a plain, obviously correct reference (dense sampling of
the sector) that this kernel is checked against on random scenes.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

KIND_NONE = 0
KIND_ROBOT = 1
KIND_RESOURCE = 2
KIND_WALL = 3
KIND_NAMES = {KIND_NONE: "NONE", KIND_ROBOT: "ROBOT", KIND_RESOURCE: "RESOURCE", KIND_WALL: "WALL"}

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


@njit(cache=True)
def _cone_polygon(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_, xs, ys, n, closed):
    """Nearest distance to a convex polygon (closed) or a segment (n = 2, not closed)."""
    best = np.inf
    qx, qy = 0.0, 0.0
    inside = closed
    edges = n if closed else n - 1
    for e in range(edges):
        ax, ay = xs[e], ys[e]
        bx, by = xs[(e + 1) % n], ys[(e + 1) % n]
        if closed and (bx - ax) * (oy - ay) - (by - ay) * (ox - ax) < 0.0:
            inside = False  # the sensor is to the right of a counter-clockwise edge
        px, py = _closest_on_segment(ox, oy, ax, ay, bx, by)
        d = math.sqrt((px - ox) ** 2 + (py - oy) ** 2)
        if d < best:
            best, qx, qy = d, px, py
    if inside:
        return 0.0
    if _angle_in_cone(qx - ox, qy - oy, dir_x, dir_y, cos_half):
        return best
    hit = np.inf
    for e in range(edges):
        ax, ay = xs[e], ys[e]
        bx, by = xs[(e + 1) % n], ys[(e + 1) % n]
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


@njit(cache=True)
def sense_cones(robot_pos, robot_angle, robot_radius, mount_bearing, mount_half_fov,
                mount_range, corners, box_half, arena_w, arena_h, out_dist, out_kind):
    """Fill ``out_dist`` (N, K) and ``out_kind`` (N, K) for K cone mounts on each of N robots.

    ``out_dist`` is ``inf`` and ``out_kind`` KIND_NONE where the sector holds nothing.
    """
    n = robot_pos.shape[0]
    k_mounts = mount_bearing.shape[0]
    m = corners.shape[0]
    wall_x = np.array([0.0, arena_w, arena_w, 0.0])
    wall_y = np.array([0.0, 0.0, arena_h, arena_h])
    seg_x = np.empty(2)
    seg_y = np.empty(2)
    poly_x = np.empty(4)
    poly_y = np.empty(4)
    box_cx = np.empty(m)
    box_cy = np.empty(m)
    box_rad = np.empty(m)
    for b in range(m):
        box_cx[b] = 0.25 * (corners[b, 0, 0] + corners[b, 1, 0] + corners[b, 2, 0] + corners[b, 3, 0])
        box_cy[b] = 0.25 * (corners[b, 0, 1] + corners[b, 1, 1] + corners[b, 2, 1] + corners[b, 3, 1])
        box_rad[b] = box_half[b] * 1.4142135623730951
    # mount directions in the robot's frame: centre, left and right edge (cos, sin)
    local = np.empty((k_mounts, 6))
    for k in range(k_mounts):
        b, half = mount_bearing[k], mount_half_fov[k]
        local[k, 0], local[k, 1] = math.cos(b), math.sin(b)
        local[k, 2], local[k, 3] = math.cos(b + half), math.sin(b + half)
        local[k, 4], local[k, 5] = math.cos(b - half), math.sin(b - half)
    max_range = 0.0
    for k in range(k_mounts):
        max_range = max(max_range, mount_range[k])
    near_robots = np.empty(n, dtype=np.int64)
    near_boxes = np.empty(m, dtype=np.int64)
    for i in range(n):
        ch, sh = math.cos(robot_angle[i]), math.sin(robot_angle[i])
        # objects any of this robot's mounts could reach, found once for all its mounts
        px, py = robot_pos[i, 0], robot_pos[i, 1]
        reach = max_range + robot_radius
        n_near = 0
        for j in range(n):
            if j != i and (robot_pos[j, 0] - px) ** 2 + (robot_pos[j, 1] - py) ** 2 \
                    <= (reach + robot_radius) ** 2:
                near_robots[n_near] = j
                n_near += 1
        m_near = 0
        for b in range(m):
            if (box_cx[b] - px) ** 2 + (box_cy[b] - py) ** 2 <= (reach + box_rad[b]) ** 2:
                near_boxes[m_near] = b
                m_near += 1
        for k in range(k_mounts):
            dir_x = ch * local[k, 0] - sh * local[k, 1]
            dir_y = sh * local[k, 0] + ch * local[k, 1]
            lx = ch * local[k, 2] - sh * local[k, 3]
            ly = sh * local[k, 2] + ch * local[k, 3]
            rx_ = ch * local[k, 4] - sh * local[k, 5]
            ry_ = sh * local[k, 4] + ch * local[k, 5]
            cos_half = math.cos(mount_half_fov[k])
            ox = robot_pos[i, 0] + robot_radius * dir_x
            oy = robot_pos[i, 1] + robot_radius * dir_y
            best = mount_range[k]
            kind = KIND_NONE
            for jj in range(n_near):
                j = near_robots[jj]
                cx, cy = robot_pos[j, 0], robot_pos[j, 1]
                if math.sqrt((cx - ox) ** 2 + (cy - oy) ** 2) - robot_radius > best:
                    continue
                d = _cone_circle(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_,
                                 cx, cy, robot_radius)
                if d <= best:
                    best, kind = d, KIND_ROBOT
            for bb in range(m_near):
                b = near_boxes[bb]
                if math.sqrt((box_cx[b] - ox) ** 2 + (box_cy[b] - oy) ** 2) - box_rad[b] > best:
                    continue
                if _circle_misses_cone(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_,
                                       box_cx[b], box_cy[b], box_rad[b]):
                    continue
                for c in range(4):
                    poly_x[c] = corners[b, c, 0]
                    poly_y[c] = corners[b, c, 1]
                d = _cone_polygon(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_,
                                  poly_x, poly_y, 4, True)
                if d <= best:
                    best, kind = d, KIND_RESOURCE
            wall_gap = (oy, arena_w - ox, arena_h - oy, ox)  # to each wall's line
            for w in range(4):
                if wall_gap[w] > best:
                    continue
                seg_x[0], seg_y[0] = wall_x[w], wall_y[w]
                seg_x[1], seg_y[1] = wall_x[(w + 1) % 4], wall_y[(w + 1) % 4]
                d = _cone_polygon(ox, oy, dir_x, dir_y, cos_half, lx, ly, rx_, ry_,
                                  seg_x, seg_y, 2, False)
                if d <= best:
                    best, kind = d, KIND_WALL
            if kind == KIND_NONE:
                out_dist[i, k] = np.inf
            else:
                out_dist[i, k] = best
            out_kind[i, k] = kind


@njit(cache=True)
def cone_readings(robot_pos, robot_angle, robot_radius, mount_bearing, mount_half_fov,
                  mount_range, dead_zone, report_kind, corners, box_half, arena_w, arena_h,
                  dist, kind, out):
    """Cone sensor records (N, K, 4) in one pass: value, distance, bearing, kind.

    value = 1 - (d - dead_zone) / (range - dead_zone), clipped to [0, 1]; 0 with nothing in
    view, when the distance column holds the range. ``report_kind`` False reports kind 0.
    """
    sense_cones(robot_pos, robot_angle, robot_radius, mount_bearing, mount_half_fov,
                mount_range, corners, box_half, arena_w, arena_h, dist, kind)
    for i in range(dist.shape[0]):
        for k in range(dist.shape[1]):
            d = dist[i, k]
            if kind[i, k] == KIND_NONE:
                out[i, k, 0] = 0.0
                out[i, k, 1] = mount_range[k]
            else:
                v = 1.0 - (d - dead_zone[k]) / (mount_range[k] - dead_zone[k])
                out[i, k, 0] = min(max(v, 0.0), 1.0)
                out[i, k, 1] = d
            out[i, k, 2] = mount_bearing[k]
            out[i, k, 3] = kind[i, k] if report_kind else 0.0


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
def target_readings(robot_pos, axis, line, below, radius, threshold, out):
    """Target-area records (N, K, 4): value = fraction >= threshold, raw = the fraction."""
    for i in range(robot_pos.shape[0]):
        coord = robot_pos[i, axis]
        depth = line - coord if below else coord - line
        for k in range(radius.shape[0]):
            f = disc_fraction(depth, radius[k])
            out[i, k, 0] = 1.0 if f >= threshold[k] else 0.0
            out[i, k, 1] = f
            out[i, k, 2] = 0.0
            out[i, k, 3] = 0.0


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
