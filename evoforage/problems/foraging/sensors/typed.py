"""Typed proximity sensor: a narrow, short cone that reports the closest object and its kind."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from evoforage.problems.foraging.sensors.base import ConeSensor, ConeSensorConfig, GPInput


class TypedConfig(ConeSensorConfig):
    """Defaults from the document: 15 degrees, 1 m."""

    type: Literal["typed"] = "typed"
    fov: float = Field(15.0, gt=0.0, le=360.0)
    range: float = Field(1.0, gt=0.0)


class TypedSensor(ConeSensor):
    type_name = "typed"
    Config = TypedConfig
    prefix = "T"

    def measure(self, state):
        dist, kind = self.cone_distances(state)
        value = np.where(np.isfinite(dist), 1.0 - dist / self.range, 0.0)
        return self.fill_record(self.empty(state), dist, kind, value)

    def gp_inputs(self):
        return [GPInput(name, "TypedProximityReading") for name in self.variable_names()]
