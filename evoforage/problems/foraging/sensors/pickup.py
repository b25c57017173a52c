"""Pickup sensor: a small rectangle at the robot's front that attaches free resources.

It gives the controller no input. When it overlaps a free resource (not collected, and with
fewer robots attached than the resource needs) after a physics step, the resource is welded
to the robot and a heuristic drives the robot towards the target area until the resource is
completely inside; the controller is not run meanwhile (see ``ForagingWorld``).

The rectangle is not a pymunk shape: the world tests it against the resources' corners
after each step (:func:`~evoforage.problems.foraging.geometry.pickup_contacts`), exactly as
a sensor shape would be tested at the end of the step, but without chipmunk checking it
against every nearby shape and calling back into Python.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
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

    def compiled_mounts(self):
        return []  # nothing to measure

    def attach_rectangle(self, robot_radius: float) -> np.ndarray:
        """Corners (4, 2) in the robot's frame, x ahead: from just inside the rim (2 cm) to
        ``depth`` beyond it, ``width`` wide."""
        cfg = self.configs[0]
        back, front, half = robot_radius - 0.02, robot_radius + cfg.depth, cfg.width / 2
        return np.array([(back, -half), (front, -half), (front, half), (back, half)])
