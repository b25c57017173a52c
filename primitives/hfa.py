"""The typed primitive set of an automaton's transition trees: a tree returns the next state.

One tree per state of a fixed automaton skeleton (the engine's multi-tree individuals): the
tree of state ``s`` is that state's transition function T(s, f) -> s' over the features f
the morphology provides (HiTAB's transition functions, Luke & Ziparo 2010, here evolved
rather than learned from demonstration). The states' behaviours stay fixed.

Types: ``State`` (a state's index as a float, the tree's return type), ``Flag`` (a boolean
feature or test), ``Number`` (a numeric feature: a distance in metres, a direction in
radians, steps in the state), ``Threshold`` (a numeric literal). Functions: ``LT`` and
``GT`` (a Number against a Threshold: a feature is always compared with a literal, never two
literals), ``AND``, ``OR``, ``NOT`` and ``IF_State`` (Flag, State, State). Terminals: one
``S_<name>`` per state, the thresholds :data:`THRESHOLDS`, and the features as inputs.
"""

from __future__ import annotations

from evoforage.engine.psets import TypedPrimitiveSet


class State: ...
class Flag: ...
class Number: ...
class Threshold: ...


#: the literals a numeric feature is compared with: distances (m), directions (rad), steps
THRESHOLDS = (0.0, 0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 5.0, 10.0, 20.0, 50.0)


def less_than(a, b):
    return a < b


def greater_than(a, b):
    return a > b


def both(a, b):
    return a and b


def either(a, b):
    return a or b


def negate(a):
    return not a


def if_then_else(cond, a, b):
    return a if cond else b


def build_pset(features: list[tuple[str, bool]], states: list[str],
               max_depth: int = 7) -> TypedPrimitiveSet:
    """The set for ``features`` (``(name, is_boolean)``, in the order the controller passes
    them) and the skeleton's ``states`` (``S_<name>`` returns the state's index)."""
    inputs = [(name, Flag if boolean else Number) for name, boolean in features]
    pset = TypedPrimitiveSet("hfa", inputs, State)
    has_number = any(not b for _, b in features)
    if has_number:
        pset.add_primitive(less_than, [Number, Threshold], Flag, "LT")
        pset.add_primitive(greater_than, [Number, Threshold], Flag, "GT")
    pset.add_primitive(both, [Flag, Flag], Flag, "AND")
    pset.add_primitive(either, [Flag, Flag], Flag, "OR")
    pset.add_primitive(negate, [Flag], Flag, "NOT")
    pset.add_primitive(if_then_else, [Flag, State, State], State, "IF_State")
    for k, name in enumerate(states):
        pset.add_terminal(float(k), State, f"S_{name}")
    if has_number:
        for v in THRESHOLDS:
            pset.add_terminal(v, Threshold, repr(v))
    return pset.finalize(max_depth)
