"""An episode of tree controllers in one compiled loop, Python only between events.

:meth:`ForagingWorld.step` is the reference: sense (each plugin's ``measure``), run the
trees, actuate, write the velocities, step the space, read the bodies back, then weld
pickups and credit collections. :func:`advance` does the same, in the same order, with the
same kernels, for as many steps as it can, and hands back to Python at the end of a step that
needs Python: a pickup to weld, a resource entering or leaving the target area, the step
limit, or the random stream running dry. Python then runs the step's tail
(``world._after_step()``) exactly as :meth:`~ForagingWorld.step` does. So an episode here is
bit for bit the episode of the reference loop (``tests/world/test_compiled_episode.py``); only
the readings of robots carrying a resource, which no tree reads, are not computed (their rows
of ``world.inputs`` keep older values).

It applies when every sensor of the morphology has ``compiled_mounts()`` (all built-ins
do) and the controller has ``compiled_control()`` (:class:`TreeTeamController` with the numba
interpreter); other episodes step through Python.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from evoforage.problems.foraging.chipmunk import pull, push, step
from evoforage.problems.foraging.fast_trees import _NO_UNIFORMS, _evaluate
from evoforage.problems.foraging.geometry import (
    box_corners_into, cone_readings, pickup_contacts, resources_inside, target_readings,
)
from evoforage.problems.foraging.sensors.base import ConeMounts, TargetMounts
from evoforage.problems.foraging.world import actuate

#: why :func:`advance` returned
STEP_NEEDS_PYTHON = 0  # the last step has a pickup, a collection change or hit the limit
NEED_UNIFORMS = 1      # no step taken: the random stream needs refilling first


def compiled_sensing(world) -> tuple | None:
    """The morphology's mounts as kernel parameters, or None if a plugin has no kernel."""
    cone = {f: [] for f in ("bearing", "half_fov", "range", "dead_zone", "report_kind", "column")}
    target = {f: [] for f in ("radius", "threshold", "column")}
    column = 0
    for plugin in world.morphology.plugins:
        groups = plugin.compiled_mounts()
        if groups is None:
            return None
        for group in groups:
            k = len(group.radius if isinstance(group, TargetMounts) else group.bearing)
            columns = np.arange(column, column + k)
            if isinstance(group, ConeMounts):
                for f in ("bearing", "half_fov", "range", "dead_zone", "report_kind"):
                    cone[f].append(np.asarray(getattr(group, f)))
                cone["column"].append(columns)
            elif isinstance(group, TargetMounts):
                target["radius"].append(group.radius)
                target["threshold"].append(group.threshold)
                target["column"].append(columns)
            else:
                return None
            column += k
    if column != world.n_inputs:
        return None  # the plugins' inputs and mounts disagree: let measure() decide

    def joined(parts, dtype):
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype)

    n = world.n_robots
    k_cone = sum(len(c) for c in cone["column"])
    cones = (joined(cone["bearing"], np.float64), joined(cone["half_fov"], np.float64),
             joined(cone["range"], np.float64), joined(cone["dead_zone"], np.float64),
             joined(cone["report_kind"], np.bool_), joined(cone["column"], np.int64),
             np.empty((n, k_cone)), np.empty((n, k_cone), dtype=np.int64))
    targets = (joined(target["radius"], np.float64), joined(target["threshold"], np.float64),
               joined(target["column"], np.int64))
    return cones, targets


def run_compiled(world, control, limit: int) -> None:
    """Step ``world`` (reset, with its controller reset) until done or ``limit`` steps.

    ``control`` is the controller's ``compiled_control()``: (packed programs, robot_program,
    UniformStream, drives out, uniforms needed per step).
    """
    cones, targets = world._compiled_sensing
    packed, robot_program, stream, drives, need = control
    p = world.params
    io = world.body_io
    physics = (io.addresses, io.counts[0], io.counts[1], io.rows, p.dt, world._records,
               world._velocities, 2 * world.n_robots, world.box_half, world.box_corners)
    w, h = world.task.arena_size
    sensing = (world.params.robot_radius, float(w), float(h), world.target_axis,
               world.target_line, world.target_below, world.inputs)
    actuation = (float(p.drive_range[0]), float(p.drive_range[1]), p.max_wheel_speed,
                 world._turn_scale, world.target_direction, world.attached_to)
    has_pickup = world.pickup_rect is not None
    events = (has_pickup, world.pickup_rect if has_pickup else np.zeros((4, 2)),
              world.n_attached, world.robots_needed, world.collected_mask, world._inside,
              world._pairs)
    while not world.done and world.step_count < limit:
        if need and stream.buffer.shape[0] - stream.pos < need:
            stream.reserve(need)
        steps, stream.pos, reason = advance(
            physics, sensing, cones, targets,
            (packed, robot_program, stream.buffer if need else _NO_UNIFORMS, stream.pos, need,
             drives), actuation, events, world.step_count, limit)
        world.step_count += steps
        if reason == STEP_NEEDS_PYTHON:
            world._after_step()


@njit(cache=True)
def advance(physics, sensing, cones, targets, control, actuation,
            events, step_count, limit):
    """Steps until one needs Python; returns (steps taken, random stream position, why)."""
    addresses, read_count, write_count, rows, dt, records, velocities, first_box, box_half, \
        corners = physics
    robot_radius, arena_w, arena_h, target_axis, target_line, target_below, inputs = sensing
    c_bearing, c_half_fov, c_range, c_dead_zone, c_report_kind, c_column, dist, kind = cones
    t_radius, t_threshold, t_column = targets
    packed, robot_program, uniforms, u0, need, drives = control
    lo, hi, max_speed, turn_scale, target_direction, attached_to = actuation
    has_pickup, pickup_rect, n_attached, robots_needed, collected, inside, pairs = events
    n = attached_to.shape[0]
    m = box_half.shape[0]
    robot_pos = records[:n, 1:3]
    robot_angle = records[:n, 0]
    active = np.empty(n, dtype=np.bool_)
    taken = 0
    while True:
        if need and uniforms.shape[0] - u0 < need:
            return taken, u0, NEED_UNIFORMS
        # sense, as the plugins' measure() calls would, for the robots whose trees run (the
        # readings of a robot carrying a resource are read by nothing)
        for i in range(n):
            active[i] = attached_to[i] < 0
        if c_bearing.shape[0]:
            cone_readings(robot_pos, robot_angle, robot_radius, c_bearing, c_half_fov, c_range,
                          c_dead_zone, c_report_kind, c_column, corners, box_half, arena_w,
                          arena_h, active, dist, kind, inputs)
        if t_radius.shape[0]:
            target_readings(robot_pos, target_axis, target_line, target_below, t_radius,
                            t_threshold, t_column, active, inputs)
        # act: the trees of the robots not carrying a resource
        u0 = _evaluate(packed, robot_program, inputs, active, uniforms, u0, drives)
        # step the physics
        actuate(drives, records, attached_to, lo, hi, max_speed, turn_scale, target_direction,
                velocities)
        push(addresses, write_count)
        step(addresses, dt)
        pull(addresses, read_count, rows)
        box_corners_into(records[first_box:first_box + m, 1:3], records[first_box:first_box + m, 0],
                         box_half, corners)
        taken += 1
        # the step's tail needs Python only when something happens
        if has_pickup and pickup_contacts(robot_pos, robot_angle, pickup_rect, corners,
                                          attached_to, n_attached, robots_needed, collected,
                                          arena_w, arena_h, pairs) > 0:
            return taken, u0, STEP_NEEDS_PYTHON
        if resources_inside(corners, target_axis, target_line, target_below, collected, inside):
            return taken, u0, STEP_NEEDS_PYTHON
        if step_count + taken >= limit:
            return taken, u0, STEP_NEEDS_PYTHON
