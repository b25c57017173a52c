"""Target-area (bottom) sensor: how much of the sensor's footprint lies in the target area."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from evoforage.problems.foraging.geometry import footprint_fraction
from evoforage.problems.foraging.sensors.base import GPInput, Sensor, SensorConfig


class TargetAreaConfig(SensorConfig):
    """A disc under the robot's centre; GP sees ``fraction >= threshold`` as a Boolean."""

    type: Literal["target_area"] = "target_area"
    radius: float = Field(0.15, gt=0.0, description="footprint radius, metres")
    threshold: float = Field(0.5, ge=0.0, le=1.0)


class TargetAreaSensor(Sensor):
    type_name = "target_area"
    Config = TargetAreaConfig
    prefix = "ON_TARGET"

    def measure(self, state):
        out = self.empty(state)
        depth = state.target_depth(state.robot_pos)
        for k, cfg in enumerate(self.configs):
            fraction = footprint_fraction(depth, cfg.radius)
            out[:, k, 0] = fraction >= cfg.threshold
            out[:, k, 1] = fraction
        return out

    def variable_names(self):
        return [cfg.name or ("ON_TARGET" if k == 0 else f"ON_TARGET{k}")
                for k, cfg in enumerate(self.configs)]

    def gp_inputs(self):
        return [GPInput(name, "Boolean") for name in self.variable_names()]
