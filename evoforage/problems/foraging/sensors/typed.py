"""Typed proximity sensor: a narrow, short cone that reports the closest object and its kind."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from evoforage.problems.foraging.sensors.base import ConeSensor, ConeSensorConfig, GPInput


class TypedConfig(ConeSensorConfig):
    """Defaults from the foraging report: 15 degrees, 1 m."""

    type: Literal["typed"] = "typed"
    fov: float = Field(15.0, gt=0.0, le=360.0)
    range: float = Field(1.0, gt=0.0)


class TypedSensor(ConeSensor):
    type_name = "typed"
    Config = TypedConfig
    prefix = "T"

    report_kind = True  # reading 1 - d / range and the kind of the closest object

    def gp_inputs(self):
        return [GPInput(name, "TypedProximityReading") for name in self.variable_names()]
