"""The strongly typed primitive set of the foraging controllers (SPEC §A, document §3.2).

A tree maps one robot's sensor readings to a WheelDrive. The set is assembled from the
morphology: one reading variable per sensor, and only the functions whose argument types the
morphology can provide (a morphology with no typed sensor has no ObjectType, and so on).
No arithmetic and no trigonometry, as the document found them to hurt evolution.

Run-time values: WheelDrive ``(left, right)``; a reading ``(value, distance, bearing, kind)``
(see ``READING_COLUMNS``); Bearing radians in [0, 2 pi); ObjectType the kind code;
Boolean ``bool``; the float types ``float``.

Choices the document leaves open:

* ``GT(FloatVariable, GPFloat)``: the first argument must be variable, so two literals are
  never compared. ``GT(literal, x)`` is then ``IF`` with swapped branches of ``GT(x, literal)``.
* ``ReadingToBearing`` exists because the document's §3.2.2 says a reading "can be converted
  into a bearing"; ``original_bearing_literals`` adds the original's per-sensor bearing
  literals and 0, pi/2, pi, 3 pi/2.
"""

from __future__ import annotations

import math
from typing import Callable

from evoforage.engine.psets import TypedPrimitiveSet
from evoforage.problems.foraging.geometry import KIND_RESOURCE, KIND_ROBOT, KIND_WALL


class WheelDrive: ...
class ProximityReading: ...
class TypedProximityReading(ProximityReading): ...
class Bearing: ...
class GPFloat: ...
class FloatLiteral(GPFloat): ...
class FloatVariable(GPFloat): ...
class ObjectType: ...
class ScaleFactor: ...
class Boolean: ...


GP_TYPES = {cls.__name__: cls for cls in (
    WheelDrive, ProximityReading, TypedProximityReading, Bearing, GPFloat, FloatLiteral,
    FloatVariable, ObjectType, ScaleFactor, Boolean)}

TWO_PI = 2.0 * math.pi


def _clamp(x: float) -> float:
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


def wheel_drive_from_floats(a, b):
    return (_clamp(a), _clamp(b))


def wheel_drive_from_bearing(bearing):
    """Scalar twin of ``world.drive_towards_bearing`` (the document's Figure 5)."""
    f, t = math.cos(bearing), math.sin(bearing)
    if f < 0:
        left, right = f + t, f - t
    else:
        left, right = f - t, f + t
    scale = max(abs(left), abs(right), 1e-12)
    return (left / scale, right / scale)


def reading_to_float(r):
    return r[0]


def reading_to_distance(r):
    return r[1]


def reading_to_bearing(r):
    return r[2] % TWO_PI


def reading_present(r):
    return r[0] != 0.0


def reading_is_of_type(r, kind):
    return r[3] == kind


def scale_wheel_drive(s, w):
    return (s * w[0], s * w[1])


def greater_than(a, b):
    return a > b


def if_then_else(cond, a, b):
    return a if cond else b


class RandomSource:
    """RandomBearing's draws: a uniform in [0, 1) from whichever generator is bound now.

    Trees are compiled once per worker and reused; each episode binds its own generator.
    """

    def __init__(self):
        self.rng = None

    def __call__(self) -> float:
        if self.rng is None:
            raise RuntimeError("RandomBearing needs an episode generator: bind RandomSource.rng")
        return self.rng.random()


#: names a sensor variable may not take (every function and terminal of the set)
RESERVED_NAMES = frozenset(
    ["WheelDriveFromFloats", "WheelDriveFromBearing", "ScaleWheelDrive", "ReadingToFloat",
     "ReadingToDistance", "ReadingToBearing", "ReadingPresent", "GT", "ReadingIsOfType",
     "SpotTurnLeft", "SpotTurnRight", "RandomBearing", "RESOURCE", "ROBOT", "WALL",
     "B0", "B90", "B180", "B270"] + [f"IF_{name}" for name in GP_TYPES])


def build_pset(gp_inputs, random_source: Callable[[], float] | None = None,
               max_depth: int = 7, original_bearing_literals: bool = False,
               sensor_bearings: dict[str, float] | None = None) -> TypedPrimitiveSet:
    """The foraging primitive set for a morphology's GP inputs.

    ``gp_inputs``: ``[GPInput(name, gp_type_name), ...]`` in the order the controller passes
    readings. ``random_source`` supplies RandomBearing's draws (a uniform in [0, 1)), usually a
    :class:`RandomSource` whose generator each episode rebinds.
    """
    unknown = [i.gp_type for i in gp_inputs if i.gp_type not in GP_TYPES]
    if unknown:
        raise ValueError(f"sensors give unknown GP types {unknown}; known: {sorted(GP_TYPES)}")
    inputs = [(i.name, GP_TYPES[i.gp_type]) for i in gp_inputs]
    pset = TypedPrimitiveSet("foraging", inputs, WheelDrive)
    types = {t for _, t in inputs}
    has_reading = any(issubclass(t, ProximityReading) for t in types)
    has_typed = TypedProximityReading in types
    has_bool = Boolean in types or has_reading

    pset.add_primitive(wheel_drive_from_floats, [GPFloat, GPFloat], WheelDrive, "WheelDriveFromFloats")
    pset.add_primitive(wheel_drive_from_bearing, [Bearing], WheelDrive, "WheelDriveFromBearing")
    pset.add_primitive(scale_wheel_drive, [ScaleFactor, WheelDrive], WheelDrive, "ScaleWheelDrive")
    if has_reading:
        pset.add_primitive(reading_to_float, [ProximityReading], FloatVariable, "ReadingToFloat")
        pset.add_primitive(reading_to_distance, [ProximityReading], FloatVariable, "ReadingToDistance")
        pset.add_primitive(reading_to_bearing, [ProximityReading], Bearing, "ReadingToBearing")
        pset.add_primitive(reading_present, [ProximityReading], Boolean, "ReadingPresent")
        pset.add_primitive(greater_than, [FloatVariable, GPFloat], Boolean, "GT")
    if has_typed:
        pset.add_primitive(reading_is_of_type, [TypedProximityReading, ObjectType], Boolean,
                           "ReadingIsOfType")
    if has_bool:
        if_types = [WheelDrive, Bearing, GPFloat, ScaleFactor, Boolean]
        if has_reading:
            if_types += [FloatVariable, ProximityReading]
        if has_typed:
            if_types += [TypedProximityReading, ObjectType]
        for t in if_types:
            pset.add_primitive(if_then_else, [Boolean, t, t], t, f"IF_{t.__name__}")

    pset.add_terminal((-1.0, 1.0), WheelDrive, "SpotTurnLeft")
    pset.add_terminal((1.0, -1.0), WheelDrive, "SpotTurnRight")
    draw = random_source if random_source is not None else RandomSource()
    pset.add_dynamic_terminal(lambda: draw() * TWO_PI, Bearing, "RandomBearing")
    for v in (0.0, 0.5, 1.0):
        pset.add_terminal(v, FloatLiteral, repr(v))
    for v in (0.25, 0.5, 0.75):
        pset.add_terminal(v, ScaleFactor, f"x{v}")
    if has_typed:
        for name, code in (("RESOURCE", KIND_RESOURCE), ("ROBOT", KIND_ROBOT), ("WALL", KIND_WALL)):
            pset.add_terminal(code, ObjectType, name)
    if original_bearing_literals:
        for deg in (0, 90, 180, 270):
            pset.add_terminal(math.radians(deg), Bearing, f"B{deg}")
        for name, deg in (sensor_bearings or {}).items():
            pset.add_terminal(math.radians(deg) % TWO_PI, Bearing, f"B_{name}")
    return pset.finalize(max_depth)
