"""Target-area (bottom) sensor: how much of the sensor's footprint lies in the target area."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from evoforage.problems.foraging.geometry import target_readings
from evoforage.problems.foraging.sensors.base import (
    GPInput, Sensor, SensorConfig, TargetMounts,
)


class TargetAreaConfig(SensorConfig):
    """A disc under the robot's centre; GP sees ``fraction >= threshold`` as a Boolean."""

    type: Literal["target_area"] = "target_area"
    radius: float = Field(0.15, gt=0.0, description="footprint radius, metres")
    threshold: float = Field(0.5, ge=0.0, le=1.0)


class TargetAreaSensor(Sensor):
    type_name = "target_area"
    Config = TargetAreaConfig
    prefix = "ON_TARGET"

    def __init__(self, configs):
        super().__init__(configs)
        self.radius = np.array([c.radius for c in self.configs], dtype=np.float64)
        self.threshold = np.array([c.threshold for c in self.configs], dtype=np.float64)
        self._columns = np.arange(self.n_mounts)

    def measure(self, state, out):
        target_readings(state.robot_pos, state.target_axis, state.target_line,
                        state.target_below, self.radius, self.threshold, self._columns,
                        self.every_robot(state.robot_pos.shape[0]), out)

    def compiled_mounts(self):
        return [TargetMounts(self.radius, self.threshold)]

    def variable_names(self):
        return [cfg.name or ("ON_TARGET" if k == 0 else f"ON_TARGET{k}")
                for k, cfg in enumerate(self.configs)]

    def gp_inputs(self):
        return [GPInput(name, "Boolean") for name in self.variable_names()]
