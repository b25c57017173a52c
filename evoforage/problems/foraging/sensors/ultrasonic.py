"""Ultrasonic proximity sensor: a wide, long cone that reports distance, not kind."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from evoforage.problems.foraging.sensors.base import ConeSensor, ConeSensorConfig, GPInput


class UltrasonicConfig(ConeSensorConfig):
    """Defaults from the foraging report: 70 degrees, 4 m.

    ``dead_zone`` reproduces the original simulator's reading 1 - (d - 0.2) / 3.8, which is
    1.0 closer than 0.2 m; the report's reading (the default) is 1 - d / range.
    """

    type: Literal["ultrasonic"] = "ultrasonic"
    fov: float = Field(70.0, gt=0.0, le=360.0)
    range: float = Field(4.0, gt=0.0)
    dead_zone: float = Field(0.0, ge=0.0)

    @model_validator(mode="after")
    def _dead_zone_inside_range(self):
        if self.dead_zone >= self.range:
            raise ValueError("dead_zone must be smaller than range")
        return self


class UltrasonicSensor(ConeSensor):
    type_name = "ultrasonic"
    Config = UltrasonicConfig
    prefix = "U"

    report_kind = False  # an ultrasonic sensor cannot tell what it sees

    def gp_inputs(self):
        return [GPInput(name, "ProximityReading") for name in self.variable_names()]
