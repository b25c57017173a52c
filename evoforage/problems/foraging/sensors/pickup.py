"""Pickup sensor: a small rectangle at the robot's front that attaches free resources.

It gives the controller no input. When it touches a free resource (not collected, and with
fewer robots attached than the resource needs) the resource is welded to the robot and a
heuristic drives the robot towards the target area until the resource is completely inside;
the controller tree is not evaluated meanwhile (see ``ForagingWorld``).
"""

from __future__ import annotations

from typing import Literal

import pymunk
from pydantic import Field

from evoforage.problems.foraging.sensors.base import Sensor, SensorConfig


class PickupConfig(SensorConfig):
    """The original simulator's 0.1 m (depth) x 0.2 m (width) rectangle."""

    type: Literal["pickup"] = "pickup"
    depth: float = Field(0.1, gt=0.0)
    width: float = Field(0.2, gt=0.0)


class PickupSensor(Sensor):
    type_name = "pickup"
    Config = PickupConfig

    def __init__(self, configs):
        super().__init__(configs)
        if len(self.configs) != 1:
            raise ValueError("a morphology may have at most one pickup sensor")

    def measure(self, state, out):
        pass  # no controller input

    def install(self, world):
        cfg = self.configs[0]
        r = world.params.robot_radius
        for robot_index, body in enumerate(world.robot_bodies):
            shape = pymunk.Poly(body, [(r - 0.02, -cfg.width / 2), (r + cfg.depth, -cfg.width / 2),
                                       (r + cfg.depth, cfg.width / 2), (r - 0.02, cfg.width / 2)])
            shape.sensor = True
            shape.collision_type = world.COLLISION_PICKUP
            shape.robot_index = robot_index
            world.space.add(shape)

        touching = world.touching

        def pair(arbiter):
            a, b = arbiter.shapes
            if hasattr(a, "resource_index"):  # chipmunk may report the pair either way round
                a, b = b, a
            return a.robot_index, b.resource_index

        def begin(arbiter, space, data):
            touching.add(pair(arbiter))

        def separate(arbiter, space, data):
            touching.discard(pair(arbiter))

        world.space.on_collision(world.COLLISION_PICKUP, world.COLLISION_RESOURCE,
                                 begin=begin, separate=separate)
