"""A numba interpreter for the foraging GP trees: every robot's tree in one call per step.

The Python path (:func:`evoforage.engine.trees.compile_tree`, one closure call per robot) costs
some 10 µs per robot and step. Here the trees of a team are encoded once into flat arrays and
one ``@njit`` kernel runs all active robots' programs, with results identical (bit for bit)
to the closures of :mod:`primitives.foraging`.

Usage (one team, one episode)::

    programs = compile_programs(trees, pset)      # once per team; may raise UnsupportedPrimitive
    robot_program = np.arange(n_robots)           # heterogeneous; np.zeros(n) if homogeneous
    out = np.zeros((n_robots, 2))
    # per step:
    u = rng.random(random_draws_needed(programs, robot_program, active))
    evaluate_programs(programs, robot_program, inputs, active, u, out)

Encoding. A tree becomes a run of ``(opcode, int operand)`` rows plus a parallel ``(float,
float)`` operand row for literals, in evaluation order: children left to right, then the
node. ``IF_<T>(c, a, b)`` compiles to ``c JUMP_IF_FALSE a JUMP b``, so only the taken branch
runs; this is safe because every primitive is pure and cannot raise. RandomBearing is the
only impure leaf: each one carries its rank among the tree's RandomBearing leaves in prefix
order (the order in which the Python closure, which evaluates both IF branches, draws), and
reads ``uniforms[base + rank]``, so a skipped branch still "consumes" its draws and the stream
stays aligned with the Python path.

Values on the stack are at most two floats: a WheelDrive, or a scalar (float, Bearing,
ScaleFactor, ObjectType code, Boolean as 0.0/1.0). A reading is always one of the inputs
(readings have no literals and no primitive makes one except ``IF_`` choosing between
readings), so it is held by reference, as its input index. Common patterns are fused
(``ReadingToFloat(U0)`` is one op, ``GT(x, 0.5)`` and ``ScaleWheelDrive(x0.5, w)`` take their
literal as an operand).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from deap import gp

from primitives import foraging as F

TWO_PI = 2.0 * math.pi


class UnsupportedPrimitive(NotImplementedError):
    """A tree uses a node the interpreter does not know: use the Python closures instead."""


# ----------------------------------------------------------------------------- opcodes
# pushes
OP_READING = 0      # push reference to input a
OP_BOOLVAR = 1      # push inputs[a, 0] != 0
OP_CONST = 2        # push (f0, f1)
OP_RANDOM = 3       # push uniforms[base + a] * 2 pi
# reading accessors on a reference at the top of the stack
OP_R_FLOAT = 4
OP_R_DIST = 5
OP_R_BEAR = 6
OP_R_PRESENT = 7
OP_R_ISTYPE = 8     # pop kind, pop reference
# the same, fused with the input variable a (push)
OP_V_FLOAT = 9
OP_V_DIST = 10
OP_V_BEAR = 11
OP_V_PRESENT = 12
OP_V_ISTYPE = 13    # pop kind
OP_V_ISTYPE_C = 14  # kind literal f0 (push)
# the rest
OP_GT = 15
OP_GT_C = 16        # second argument the literal f0
OP_WD_FLOATS = 17
OP_WD_BEARING = 18
OP_SCALE = 19
OP_SCALE_C = 20     # scale factor the literal f0
OP_JUMP_IF_FALSE = 21  # pop condition; if false go to program start + a
OP_JUMP = 22        # go to program start + a

OP_NAMES = {v: k for k, v in globals().items() if k.startswith("OP_") and isinstance(v, int)}

# primitive name -> (the function primitives.foraging binds to it, opcode)
_PRIMITIVES = {
    "WheelDriveFromFloats": (F.wheel_drive_from_floats, OP_WD_FLOATS),
    "WheelDriveFromBearing": (F.wheel_drive_from_bearing, OP_WD_BEARING),
    "ScaleWheelDrive": (F.scale_wheel_drive, OP_SCALE),
    "ReadingToFloat": (F.reading_to_float, OP_R_FLOAT),
    "ReadingToDistance": (F.reading_to_distance, OP_R_DIST),
    "ReadingToBearing": (F.reading_to_bearing, OP_R_BEAR),
    "ReadingPresent": (F.reading_present, OP_R_PRESENT),
    "ReadingIsOfType": (F.reading_is_of_type, OP_R_ISTYPE),
    "GT": (F.greater_than, OP_GT),
}
_FUSED_VAR = {OP_R_FLOAT: OP_V_FLOAT, OP_R_DIST: OP_V_DIST, OP_R_BEAR: OP_V_BEAR,
              OP_R_PRESENT: OP_V_PRESENT}
_DYNAMIC = {"RandomBearing"}


# ----------------------------------------------------------------------------- encoding
@dataclass(frozen=True)
class EncodedTree:
    """One tree's program, jump targets relative to its own start. Cacheable per tree text."""

    code: np.ndarray      # int32 (L, 2): opcode, operand
    fval: np.ndarray      # float64 (L, 2): literal operands
    n_random: int         # RandomBearing leaves (draws per evaluation)
    max_stack: int
    max_input: int        # highest input index used, -1 if none

    def __len__(self) -> int:
        return self.code.shape[0]


@dataclass(frozen=True)
class Programs:
    """Several trees' programs, concatenated; ``stack`` is the kernel's scratch (so one
    Programs object must not be evaluated from two threads at once)."""

    code: np.ndarray      # int32 (L, 2)
    fval: np.ndarray      # float64 (L, 2)
    starts: np.ndarray    # int64 (P + 1,): program p is rows starts[p]:starts[p+1]
    n_random: np.ndarray  # int64 (P,)
    n_inputs: int         # inputs.shape[1] must be at least this
    stack: np.ndarray     # float64 (max stack, 2)
    total_random: int     # sum of n_random: 0 means no program draws at all

    @property
    def n_programs(self) -> int:
        return self.n_random.shape[0]


def _literal(value, ret, name):
    """(f0, f1) of a literal terminal, or UnsupportedPrimitive."""
    def number(v):
        if isinstance(v, (bool, int, float, np.integer, np.floating)):
            f = float(v)
            if f == v or f != f:
                return f
        raise UnsupportedPrimitive(f"literal {name!r} = {value!r} is not a plain number")

    if issubclass(ret, F.ProximityReading):
        raise UnsupportedPrimitive(f"reading literal {name!r} is not supported")
    if issubclass(ret, F.WheelDrive):
        if not (isinstance(value, tuple) and len(value) == 2):
            raise UnsupportedPrimitive(f"WheelDrive literal {name!r} = {value!r} is not a pair")
        return number(value[0]), number(value[1])
    return number(value), 0.0


def encode_tree(tree: gp.PrimitiveTree, pset) -> EncodedTree:
    """Encode one tree (a foraging primitive set's) or raise :class:`UnsupportedPrimitive`."""
    context = pset.deap.context
    inputs = {name: k for k, name in enumerate(pset.input_names)}
    nodes = list(tree)
    if not nodes:
        raise UnsupportedPrimitive("empty tree")
    # nested form: (node, [children])
    pos = 0

    def nest():
        nonlocal pos
        if pos >= len(nodes):
            raise UnsupportedPrimitive("incomplete tree")
        node = nodes[pos]
        pos += 1
        return node, [nest() for _ in range(node.arity)]

    root = nest()
    if pos != len(nodes):
        raise UnsupportedPrimitive("trailing nodes after the end of the tree")

    code: list[list[int]] = []
    fval: list[tuple[float, float]] = []
    state = {"sp": 0, "max": 0, "rand": 0, "max_input": -1}

    def emit(op, arg=0, f=(0.0, 0.0), push=0):
        code.append([op, arg])
        fval.append(f)
        state["sp"] += push
        state["max"] = max(state["max"], state["sp"])
        return len(code) - 1

    def input_of(sub):
        """Input index if ``sub`` is a reading variable, else None."""
        node, _ = sub
        if isinstance(node, gp.Terminal) and isinstance(node.value, str) and node.value in inputs:
            if issubclass(node.ret, F.ProximityReading):
                return inputs[node.value]
        return None

    def literal_of(sub):
        """(f0, f1) if ``sub`` is a literal terminal, else None."""
        node, _ = sub
        if not isinstance(node, gp.Terminal):
            return None
        name = node.value
        if not isinstance(name, str):
            return _literal(name, node.ret, repr(name))
        if name in inputs or name in pset.dynamic_terminals:
            return None
        if name not in context:
            raise UnsupportedPrimitive(f"terminal {name!r} is not in the primitive set")
        return _literal(context[name], node.ret, name)

    def use_input(k):
        state["max_input"] = max(state["max_input"], k)
        return k

    def terminal(node):
        name = node.value
        if isinstance(name, str) and name in inputs:
            k = use_input(inputs[name])
            if node.ret is F.Boolean:
                emit(OP_BOOLVAR, k, push=1)
            elif issubclass(node.ret, F.ProximityReading):
                emit(OP_READING, k, push=1)
            else:
                raise UnsupportedPrimitive(
                    f"input {name!r} of type {node.ret.__name__} is not supported")
            return
        if isinstance(name, str) and name in pset.dynamic_terminals:
            if name not in _DYNAMIC or node.ret is not F.Bearing:
                raise UnsupportedPrimitive(f"dynamic terminal {name!r} is not supported")
            emit(OP_RANDOM, state["rand"], push=1)
            state["rand"] += 1
            return
        emit(OP_CONST, 0, literal_of((node, [])), push=1)

    def primitive(node, children):
        name = node.name
        func = context.get(name)
        if name.startswith("IF_"):
            if func is not F.if_then_else or node.arity != 3:
                raise UnsupportedPrimitive(f"primitive {name!r} is not the foraging IF")
            cond, a, b = children
            visit(cond)
            jf = emit(OP_JUMP_IF_FALSE, push=-1)
            visit(a)
            j = emit(OP_JUMP)
            state["sp"] -= 1  # branch b starts where a did
            code[jf][1] = len(code)
            visit(b)
            code[j][1] = len(code)
            return
        known = _PRIMITIVES.get(name)
        if known is None or func is not known[0] or node.arity != len(children):
            raise UnsupportedPrimitive(f"primitive {name!r} is not known to the interpreter")
        op = known[1]
        if op in _FUSED_VAR:
            (child,) = children
            k = input_of(child)
            if k is not None:
                emit(_FUSED_VAR[op], use_input(k), push=1)
            else:
                visit(child)
                emit(op)
        elif op == OP_R_ISTYPE:
            reading, kind = children
            k = input_of(reading)
            lit = literal_of(kind)
            if k is not None and lit is not None:
                emit(OP_V_ISTYPE_C, use_input(k), lit, push=1)
            elif k is not None:
                visit(kind)
                emit(OP_V_ISTYPE, use_input(k))
            else:
                visit(reading)
                visit(kind)
                emit(OP_R_ISTYPE, push=-1)
        elif op == OP_GT:
            a, b = children
            visit(a)
            lit = literal_of(b)
            if lit is not None:
                emit(OP_GT_C, 0, lit)
            else:
                visit(b)
                emit(OP_GT, push=-1)
        elif op == OP_SCALE:
            s, w = children
            lit = literal_of(s)
            if lit is not None:
                visit(w)
                emit(OP_SCALE_C, 0, lit)
            else:
                visit(s)
                visit(w)
                emit(OP_SCALE, push=-1)
        elif op == OP_WD_FLOATS:
            a, b = children
            visit(a)
            visit(b)
            emit(op, push=-1)
        else:  # OP_WD_BEARING
            (child,) = children
            visit(child)
            emit(op)

    def visit(sub):
        node, children = sub
        if isinstance(node, gp.Primitive):
            primitive(node, children)
        else:
            terminal(node)

    if not issubclass(root[0].ret, F.WheelDrive):
        raise UnsupportedPrimitive(f"tree returns {root[0].ret.__name__}, not WheelDrive")
    visit(root)
    assert state["sp"] == 1, state
    return EncodedTree(np.array(code, dtype=np.int32).reshape(-1, 2),
                       np.array(fval, dtype=np.float64).reshape(-1, 2),
                       state["rand"], state["max"], state["max_input"])


def link_programs(encoded: list[EncodedTree], n_inputs: int | None = None) -> Programs:
    """Concatenate encoded trees (e.g. from a per-tree-text cache) into one Programs."""
    if not encoded:
        raise ValueError("no programs")
    lengths = np.array([len(e) for e in encoded], dtype=np.int64)
    starts = np.zeros(len(encoded) + 1, dtype=np.int64)
    np.cumsum(lengths, out=starts[1:])
    n_random = np.array([e.n_random for e in encoded], dtype=np.int64)
    needed = max(e.max_input for e in encoded) + 1
    return Programs(
        code=np.ascontiguousarray(np.concatenate([e.code for e in encoded]), dtype=np.int32),
        fval=np.ascontiguousarray(np.concatenate([e.fval for e in encoded]), dtype=np.float64),
        starts=starts, n_random=n_random,
        n_inputs=needed if n_inputs is None else max(needed, n_inputs),
        stack=np.zeros((max(e.max_stack for e in encoded), 2)),
        total_random=int(n_random.sum()))


def compile_programs(trees: list[gp.PrimitiveTree], pset) -> Programs:
    """Encode ``trees`` (program p is ``trees[p]``) for :func:`evaluate_programs`.

    Raises :class:`UnsupportedPrimitive` if some tree uses a node the interpreter does not
    know (a third-party primitive, a dynamic terminal other than RandomBearing, a primitive
    name bound to another function than :mod:`primitives.foraging`'s); the caller should then
    fall back to :func:`evoforage.engine.trees.compile_tree`.
    """
    return link_programs([encode_tree(t, pset) for t in trees])


# ----------------------------------------------------------------------------- kernel
@numba.njit(inline="always")
def _clamp(x):
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


@numba.njit(inline="always")
def _mod_two_pi(x):
    """Python's ``x % (2 pi)`` (CPython float_rem)."""
    r = np.fmod(x, TWO_PI)
    if r != 0.0:
        if r < 0.0:
            r += TWO_PI
    else:
        r = 0.0
    return r


@numba.njit(cache=True, boundscheck=False, nogil=True)
def _evaluate(code, fval, starts, nrand, n_inputs, robot_program, inputs, active, uniforms,
              out, stack):
    n = active.shape[0]
    if (robot_program.shape[0] < n or inputs.shape[0] < n or out.shape[0] < n
            or out.shape[1] < 2):
        raise ValueError("robot_program, inputs and out need a row per robot of active")
    if inputs.shape[1] < n_inputs or inputs.shape[2] < 4:
        raise ValueError("inputs has too few inputs or columns for these programs")
    n_prog = nrand.shape[0]
    n_uni = uniforms.shape[0]
    u = 0
    for i in range(n):
        if not active[i]:
            continue
        p = robot_program[i]
        if p < 0 or p >= n_prog:
            raise IndexError("robot_program refers to a program that does not exist")
        if u + nrand[p] > n_uni:
            raise ValueError("too few uniforms: draw random_draws_needed(...) of them")
        s = starts[p]
        e = starts[p + 1]
        j = s
        sp = 0
        while j < e:
            op = code[j, 0]
            a = code[j, 1]
            if op == OP_READING:
                stack[sp, 0] = a
                sp += 1
            elif op == OP_V_FLOAT:
                stack[sp, 0] = inputs[i, a, 0]
                sp += 1
            elif op == OP_V_DIST:
                stack[sp, 0] = inputs[i, a, 1]
                sp += 1
            elif op == OP_V_BEAR:
                stack[sp, 0] = _mod_two_pi(inputs[i, a, 2])
                sp += 1
            elif op == OP_V_PRESENT:
                stack[sp, 0] = 1.0 if inputs[i, a, 0] != 0.0 else 0.0
                sp += 1
            elif op == OP_BOOLVAR:
                stack[sp, 0] = 1.0 if inputs[i, a, 0] != 0.0 else 0.0
                sp += 1
            elif op == OP_CONST:
                stack[sp, 0] = fval[j, 0]
                stack[sp, 1] = fval[j, 1]
                sp += 1
            elif op == OP_RANDOM:
                stack[sp, 0] = uniforms[u + a] * TWO_PI
                sp += 1
            elif op == OP_JUMP_IF_FALSE:
                sp -= 1
                if stack[sp, 0] == 0.0:
                    j = s + a
                    continue
            elif op == OP_JUMP:
                j = s + a
                continue
            elif op == OP_GT_C:
                stack[sp - 1, 0] = 1.0 if stack[sp - 1, 0] > fval[j, 0] else 0.0
            elif op == OP_GT:
                sp -= 1
                stack[sp - 1, 0] = 1.0 if stack[sp - 1, 0] > stack[sp, 0] else 0.0
            elif op == OP_V_ISTYPE_C:
                stack[sp, 0] = 1.0 if inputs[i, a, 3] == fval[j, 0] else 0.0
                sp += 1
            elif op == OP_V_ISTYPE:
                stack[sp - 1, 0] = 1.0 if inputs[i, a, 3] == stack[sp - 1, 0] else 0.0
            elif op == OP_R_ISTYPE:
                sp -= 1
                k = int(stack[sp - 1, 0])
                stack[sp - 1, 0] = 1.0 if inputs[i, k, 3] == stack[sp, 0] else 0.0
            elif op == OP_R_FLOAT:
                stack[sp - 1, 0] = inputs[i, int(stack[sp - 1, 0]), 0]
            elif op == OP_R_DIST:
                stack[sp - 1, 0] = inputs[i, int(stack[sp - 1, 0]), 1]
            elif op == OP_R_BEAR:
                stack[sp - 1, 0] = _mod_two_pi(inputs[i, int(stack[sp - 1, 0]), 2])
            elif op == OP_R_PRESENT:
                stack[sp - 1, 0] = 1.0 if inputs[i, int(stack[sp - 1, 0]), 0] != 0.0 else 0.0
            elif op == OP_WD_FLOATS:
                sp -= 1
                stack[sp - 1, 0] = _clamp(stack[sp - 1, 0])
                stack[sp - 1, 1] = _clamp(stack[sp, 0])
            elif op == OP_WD_BEARING:
                b = stack[sp - 1, 0]
                f = math.cos(b)
                t = math.sin(b)
                if f < 0:
                    left = f + t
                    right = f - t
                else:
                    left = f - t
                    right = f + t
                # Python's max(abs(left), abs(right), 1e-12), NaN handling included
                scale = abs(left)
                if abs(right) > scale:
                    scale = abs(right)
                if 1e-12 > scale:
                    scale = 1e-12
                stack[sp - 1, 0] = left / scale
                stack[sp - 1, 1] = right / scale
            elif op == OP_SCALE_C:
                c = fval[j, 0]
                stack[sp - 1, 0] = c * stack[sp - 1, 0]
                stack[sp - 1, 1] = c * stack[sp - 1, 1]
            elif op == OP_SCALE:
                sp -= 1
                c = stack[sp - 1, 0]
                stack[sp - 1, 0] = c * stack[sp, 0]
                stack[sp - 1, 1] = c * stack[sp, 1]
            else:
                raise ValueError("bad opcode")
            j += 1
        out[i, 0] = stack[0, 0]
        out[i, 1] = stack[0, 1]
        u += nrand[p]
    return u


@numba.njit(cache=True, nogil=True)
def _draws(nrand, robot_program, active):
    total = 0
    for i in range(active.shape[0]):
        if active[i]:
            total += nrand[robot_program[i]]
    return total


def evaluate_programs(programs: Programs, robot_program: np.ndarray, inputs: np.ndarray,
                      active: np.ndarray, uniforms: np.ndarray, out: np.ndarray) -> int:
    """Write robot ``i``'s WheelDrive into ``out[i]`` for every active ``i``; other rows of
    ``out`` are left as they are. Returns the number of uniforms consumed.

    ``robot_program`` int (N,), ``inputs`` float64 (N, K, 4), ``active`` bool (N,),
    ``uniforms`` float64 (at least :func:`random_draws_needed`), ``out`` float64 (N, 2).
    Robot ``i``'s RandomBearing draws are ``uniforms[base_i:base_i + n_random]``, in prefix
    order, where ``base_i`` counts the draws of the active robots before it.
    """
    return _evaluate(programs.code, programs.fval, programs.starts, programs.n_random,
                     programs.n_inputs, robot_program, inputs, active, uniforms, out,
                     programs.stack)


def random_draws_needed(programs: Programs, robot_program: np.ndarray, active: np.ndarray) -> int:
    """How many uniforms :func:`evaluate_programs` consumes for this mask: draw them with
    ``rng.random(n)`` (the same doubles, in order, as ``n`` calls of ``rng.random()``)."""
    if programs.total_random == 0:
        return 0
    return int(_draws(programs.n_random, robot_program, active))


_NO_UNIFORMS = np.zeros(0)


def evaluate_step(programs: Programs, robot_program: np.ndarray, inputs: np.ndarray,
                  active: np.ndarray, rng: np.random.Generator, out: np.ndarray) -> np.ndarray:
    """Draw the step's uniforms from ``rng`` (none if no program has RandomBearing), evaluate,
    and return ``out``: the drop-in for ``TreeTeamController.act``'s loop."""
    if programs.total_random:
        uniforms = rng.random(int(_draws(programs.n_random, robot_program, active)))
    else:
        uniforms = _NO_UNIFORMS
    _evaluate(programs.code, programs.fval, programs.starts, programs.n_random,
              programs.n_inputs, robot_program, inputs, active, uniforms, out, programs.stack)
    return out


def disassemble(programs: Programs, p: int) -> list[str]:
    """Program ``p`` as readable lines (for debugging)."""
    lines = []
    for j in range(programs.starts[p], programs.starts[p + 1]):
        op, a = programs.code[j]
        f0, f1 = programs.fval[j]
        lines.append(f"{j - programs.starts[p]:4d} {OP_NAMES[int(op)]:<18} {a:4d} {f0:g} {f1:g}")
    return lines
