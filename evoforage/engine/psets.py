"""Typed primitive sets on top of DEAP, with the table that keeps initialisation from dead ends.

DEAP's ``gp.generate`` raises ``IndexError: The gp.generate function tried to add a terminal
of type ...`` when it reaches the depth limit at a type that has no terminal. Here every
primitive set carries a *completability table*: ``can_build[type][d]`` says whether a tree of
that type fits in ``d`` more levels. Generators and mutation only pick nodes that can finish,
and :meth:`TypedPrimitiveSet.finalize` rejects a set in which some type can never be built.

Usage::

    pset = TypedPrimitiveSet("demo", inputs=[("x", float)], returns=float)
    pset.add_primitive(operator.add, [float, float], float, "add")
    pset.add_terminal(1.0, float, "one")
    pset.add_dynamic_terminal(lambda: random_value(), float, "Noise")  # new value per call
    pset.finalize(max_depth=7)
"""

from __future__ import annotations

from typing import Any, Callable

from deap import gp


class PrimitiveSetError(ValueError):
    """The primitive set cannot build some type (or is otherwise unusable)."""


class TypedPrimitiveSet:
    """A strongly typed primitive set: DEAP's ``PrimitiveSetTyped`` plus the engine's metadata.

    Types are Python classes; a subclass may stand wherever its base class is asked for (DEAP's
    rule), which is how "a float that is not a literal" is expressed.
    """

    def __init__(self, name: str, inputs: list[tuple[str, type]], returns: type):
        self.name = name
        self.returns = returns
        self.input_names = [n for n, _ in inputs]
        self.deap = gp.PrimitiveSetTyped(name, [t for _, t in inputs], returns)
        self.deap.renameArguments(**{f"ARG{i}": n for i, (n, _) in enumerate(inputs)})
        self.dynamic_terminals: dict[str, Callable[[], Any]] = {}
        self.can_build: dict[type, list[bool]] = {}
        self.max_depth: int | None = None
        #: the set's numba interpreter (:class:`evoforage.engine.interpreter.TreeInterpreter`),
        #: or None: its trees then run as Python closures only
        self.interpreter = None

    # -- building
    def add_primitive(self, func: Callable, arg_types: list[type], ret_type: type, name: str):
        self._check_name(name)
        self.deap.addPrimitive(func, list(arg_types), ret_type, name=name)

    def add_terminal(self, value: Any, ret_type: type, name: str):
        """A constant leaf. ``name`` is how it prints in a tree (e.g. ``0.5``)."""
        self._check_name(name)
        self.deap.addTerminal(value, ret_type, name=name)

    def add_dynamic_terminal(self, func: Callable[[], Any], ret_type: type, name: str):
        """A leaf whose value is ``func()`` each time the tree runs (e.g. RandomBearing)."""
        self._check_name(name)
        self.deap.addTerminal(func, ret_type, name=name)
        self.dynamic_terminals[name] = func

    def _check_name(self, name: str):
        if name in self.deap.mapping:
            raise PrimitiveSetError(f"{self.name}: duplicate primitive name {name!r}")

    # -- the completability table
    @property
    def types(self) -> list[type]:
        """Every type that appears, in a fixed order (first registration)."""
        seen: list[type] = []
        for t in list(self.deap.primitives) + list(self.deap.terminals):
            if t not in seen:
                seen.append(t)
        return seen

    def finalize(self, max_depth: int) -> "TypedPrimitiveSet":
        """Build ``can_build`` up to ``max_depth`` and reject types that can never be built."""
        self.max_depth = max_depth
        table = {t: [bool(self.deap.terminals.get(t))] for t in self.types}
        for depth in range(1, max_depth + 1):
            for t in self.types:
                ok = table[t][depth - 1] or any(
                    all(table[a][depth - 1] for a in prim.args)
                    for prim in self.deap.primitives.get(t, []))
                table[t].append(ok)
        self.can_build = table
        missing = [t.__name__ for t in self.types if not table[t][max_depth]]
        if missing:
            raise PrimitiveSetError(
                f"primitive set {self.name!r}: no tree of type {', '.join(missing)} can be "
                f"built within depth {max_depth}; add a terminal or a primitive that makes it")
        return self

    def buildable(self, t: type, depth: int) -> bool:
        return depth >= 0 and self.can_build[t][min(depth, self.max_depth)]

    def terminals_for(self, t: type) -> list:
        return self.deap.terminals.get(t, [])

    def primitives_for(self, t: type, depth: int) -> list:
        """Primitives returning ``t`` whose arguments all fit in ``depth - 1`` more levels."""
        if depth <= 0:
            return []
        return [p for p in self.deap.primitives.get(t, [])
                if all(self.buildable(a, depth - 1) for a in p.args)]
