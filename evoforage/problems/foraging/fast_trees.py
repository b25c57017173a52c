"""A numba interpreter for the foraging GP trees: every robot's tree in one call per step.

The Python path (:func:`evoforage.engine.trees.compile_tree`, one closure call per robot) costs
some 6-10 µs per robot and step. Here the trees of a team are encoded once into one flat
array and one ``@njit`` kernel runs all active robots' programs, with results identical (bit
for bit) to the closures of :mod:`primitives.foraging`.

Usage (one team, one episode)::

    programs = compile_programs(trees, pset)      # once per team; may raise UnsupportedPrimitive
    robot_program = np.arange(n_robots)           # heterogeneous; np.zeros(n, np.int64) if not
    out = np.zeros((n_robots, 2))
    # per step, drawing exactly what the Python path draws:
    u = rng.random(random_draws_needed(programs, robot_program, active))
    evaluate_programs(programs, robot_program, inputs, active, u, out)
    # or, in one kernel call, with the draws buffered ahead (same values, same order):
    stream = UniformStream(rng)                   # once per episode
    evaluate_step(programs, robot_program, inputs, active, stream, out)

Encoding. A tree becomes rows ``(opcode, operand, f0, f1)`` in evaluation order: children
left to right, then the node. ``IF_<T>(c, a, b)`` compiles to ``c JUMP_IF_FALSE a JUMP b``, so
only the taken branch runs; that is safe because every primitive is pure and cannot raise.
RandomBearing is the only impure leaf: each one carries its rank among the tree's
RandomBearing leaves in prefix order (the order in which the Python closure, which evaluates
both IF branches, draws) and reads ``uniforms[base + rank]``, so a skipped branch still
"consumes" its draws and the stream stays aligned with the Python path.

Values on the stack are at most two floats: a WheelDrive, or a scalar (float, Bearing,
ScaleFactor, ObjectType code, Boolean as 0.0/1.0). A reading is always one of the inputs
(readings have no literals, and no primitive makes one except an ``IF_`` choosing between
readings), so it is held by reference, as its input index. Common patterns are fused:
``ReadingToFloat(U0)`` is one op, ``GT(x, 0.5)`` and ``ScaleWheelDrive(x0.5, w)`` take their
literal as an operand, and an IF whose condition is a Boolean input, ``ReadingPresent(U0)``,
``GT(...)`` or ``ReadingIsOfType(T0, RESOURCE)`` tests it in its jump.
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
# Row layout: column 0 opcode (int64 bits), column 1 operand ``a`` (int64 bits), columns 2-3
# the literal operands f0, f1 (float64), except that the fused conditional jumps keep their
# target in column 3 (int64 bits). Jump targets are relative to the program's first row.
OP_READING = 0          # push reference to input a
OP_BOOLVAR = 1          # push inputs[a, 0] != 0
OP_CONST = 2            # push (f0, f1)
OP_RANDOM = 3           # push uniforms[base + a] * 2 pi
OP_V_FLOAT = 4          # push inputs[a, 0]   (ReadingToFloat of input a)
OP_V_DIST = 5           # push inputs[a, 1]   (ReadingToDistance)
OP_V_BEAR = 6           # push inputs[a, 2] % 2 pi
OP_V_PRESENT = 7        # push inputs[a, 0] != 0
OP_V_ISTYPE = 8         # kind on top -> inputs[a, 3] == kind
OP_V_ISTYPE_C = 9       # push inputs[a, 3] == f0
OP_R_FLOAT = 10         # the same on a reading reference at the top of the stack
OP_R_DIST = 11
OP_R_BEAR = 12
OP_R_PRESENT = 13
OP_R_ISTYPE = 14        # pop kind; reference -> inputs[ref, 3] == kind
OP_GT = 15              # pop b; a -> a > b
OP_GT_C = 16            # a -> a > f0
OP_WD_FLOATS = 17       # pop b; a -> (clamp a, clamp b)
OP_WD_BEARING = 18
OP_SCALE = 19           # pop w; s -> s * w
OP_SCALE_C = 20         # w -> f0 * w
OP_JUMP = 21            # go to a
OP_JF = 22              # pop c; if not c go to a
OP_JF_VAR = 23          # if inputs[a, 0] == 0 go to target
OP_JF_GT = 24           # pop y, pop x; if not x > y go to target
OP_JF_GT_C = 25         # pop x; if not x > f0 go to target
OP_JF_ISTYPE_C = 26     # if not inputs[a, 3] == f0 go to target

OP_NAMES = {v: k for k, v in dict(globals()).items()
            if k.startswith("OP_") and isinstance(v, int)}
_INT_TARGET = {OP_JF_VAR, OP_JF_GT, OP_JF_GT_C, OP_JF_ISTYPE_C}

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
    """One tree's program (rows as in :class:`Programs`, jump targets relative to its first
    row). Independent of the other trees, so it can be cached per tree text."""

    rows: np.ndarray      # float64 (L, 4), int fields as int64 bits
    n_random: int         # RandomBearing leaves (draws per evaluation)
    max_stack: int
    max_input: int        # highest input index used, -1 if none

    def __len__(self) -> int:
        return self.rows.shape[0]


@dataclass(frozen=True)
class Programs:
    """Several trees' programs in one array ``packed`` (R, 4), so that the kernel takes one
    array for all of them (numba's dispatch costs ~0.25 µs per array argument):

    * row 0: ``n_programs, n_inputs, stack_row`` (int64 bits);
    * rows ``1 + p``, p = 0..P: ``first_row, n_random`` (int64 bits; row 1 + P: end of code);
    * the code rows (see the opcodes);
    * ``max_stack`` float rows at the end: the kernel's stack, so one Programs object must not
      be evaluated from two threads at once.
    """

    packed: np.ndarray
    n_random: np.ndarray  # int64 (P,): RandomBearing leaves of each program
    n_inputs: int         # inputs.shape[1] must be at least this
    total_random: int     # sum of n_random: 0 means no program ever draws
    max_random: int       # max of n_random
    lengths: np.ndarray   # int64 (P,): code rows of each program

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
    if isinstance(value, tuple):
        raise UnsupportedPrimitive(f"literal {name!r} = {value!r} is not a plain number")
    return number(value), 0.0


class _Encoder:
    def __init__(self, pset):
        self.pset = pset
        self.context = pset.deap.context
        self.inputs = {name: k for k, name in enumerate(pset.input_names)}
        self.rows: list[list] = []  # [op, a, f0, f1, int target or None]
        self.sp = 0
        self.max_sp = 0
        self.n_random = 0
        self.max_input = -1

    # -- rows
    def emit(self, op, a=0, f=(0.0, 0.0), push=0, target=None):
        self.rows.append([op, a, f[0], f[1], target])
        self.sp += push
        self.max_sp = max(self.max_sp, self.sp)
        return len(self.rows) - 1

    def use_input(self, k):
        self.max_input = max(self.max_input, k)
        return k

    # -- classification of subtrees
    def input_of(self, sub, reading=True):
        """Input index if ``sub`` is a reading (or, reading=False, Boolean) input, else None."""
        node, _ = sub
        if (isinstance(node, gp.Terminal) and isinstance(node.value, str)
                and node.value in self.inputs):
            if reading and issubclass(node.ret, F.ProximityReading):
                return self.use_input(self.inputs[node.value])
            if not reading and node.ret is F.Boolean:
                return self.use_input(self.inputs[node.value])
        return None

    def literal_of(self, sub):
        """(f0, f1) if ``sub`` is a literal terminal, else None."""
        node, _ = sub
        if not isinstance(node, gp.Terminal):
            return None
        name = node.value
        if not isinstance(name, str):  # a non-symbolic terminal (e.g. an ephemeral)
            return _literal(name, node.ret, repr(name))
        if name in self.inputs or name in self.pset.dynamic_terminals:
            return None
        if name not in self.context:
            raise UnsupportedPrimitive(f"terminal {name!r} is not in the primitive set")
        return _literal(self.context[name], node.ret, name)

    def known(self, node):
        """The opcode of a (non-IF) primitive, checking it is primitives.foraging's."""
        entry = _PRIMITIVES.get(node.name)
        if (entry is None or self.context.get(node.name) is not entry[0]
                or node.arity != self.arity_of(entry[1])):
            raise UnsupportedPrimitive(f"primitive {node.name!r} is not known to the interpreter")
        return entry[1]

    @staticmethod
    def arity_of(op):
        return 2 if op in (OP_R_ISTYPE, OP_GT, OP_WD_FLOATS, OP_SCALE) else 1

    # -- emission
    def visit(self, sub):
        node, children = sub
        if isinstance(node, gp.Primitive):
            if node.name.startswith("IF_"):
                self.if_then_else(node, children)
            else:
                self.primitive(self.known(node), children)
        else:
            self.terminal(node)

    def terminal(self, node):
        name = node.value
        if isinstance(name, str) and name in self.inputs:
            k = self.input_of((node, []), reading=True)
            if k is not None:
                self.emit(OP_READING, k, push=1)
                return
            k = self.input_of((node, []), reading=False)
            if k is not None:
                self.emit(OP_BOOLVAR, k, push=1)
                return
            raise UnsupportedPrimitive(
                f"input {name!r} of type {node.ret.__name__} is not supported")
        if isinstance(name, str) and name in self.pset.dynamic_terminals:
            if name not in _DYNAMIC or node.ret is not F.Bearing:
                raise UnsupportedPrimitive(f"dynamic terminal {name!r} is not supported")
            self.emit(OP_RANDOM, self.n_random, push=1)
            self.n_random += 1
            return
        self.emit(OP_CONST, 0, self.literal_of((node, [])), push=1)

    def condition_jump(self, cond) -> int:
        """Emit the test of ``cond`` and a jump taken when it is false; return its row."""
        node, children = cond
        k = self.input_of(cond, reading=False)
        if k is not None:
            return self.emit(OP_JF_VAR, k, target=-1)
        if isinstance(node, gp.Primitive) and not node.name.startswith("IF_"):
            op = self.known(node)
            if op == OP_R_PRESENT:
                k = self.input_of(children[0])
                if k is not None:
                    return self.emit(OP_JF_VAR, k, target=-1)
            elif op == OP_R_ISTYPE:
                k = self.input_of(children[0])
                lit = self.literal_of(children[1])
                if k is not None and lit is not None:
                    return self.emit(OP_JF_ISTYPE_C, k, lit, target=-1)
            elif op == OP_GT:
                self.visit(children[0])
                lit = self.literal_of(children[1])
                if lit is not None:
                    return self.emit(OP_JF_GT_C, 0, lit, push=-1, target=-1)
                self.visit(children[1])
                return self.emit(OP_JF_GT, push=-2, target=-1)
        self.visit(cond)
        return self.emit(OP_JF, -1, push=-1)

    def patch(self, row, target):
        if self.rows[row][0] in _INT_TARGET:
            self.rows[row][4] = target
        else:
            self.rows[row][1] = target

    def if_then_else(self, node, children):
        if self.context.get(node.name) is not F.if_then_else or node.arity != 3:
            raise UnsupportedPrimitive(f"primitive {node.name!r} is not the foraging IF")
        cond, a, b = children
        jf = self.condition_jump(cond)
        self.visit(a)
        j = self.emit(OP_JUMP, -1)
        self.sp -= 1  # branch b starts where branch a did
        self.patch(jf, len(self.rows))
        self.visit(b)
        self.patch(j, len(self.rows))

    def primitive(self, op, children):
        if op in _FUSED_VAR:
            (child,) = children
            k = self.input_of(child)
            if k is not None:
                self.emit(_FUSED_VAR[op], k, push=1)
            else:
                self.visit(child)
                self.emit(op)
        elif op == OP_R_ISTYPE:
            reading, kind = children
            k = self.input_of(reading)
            lit = self.literal_of(kind)
            if k is not None and lit is not None:
                self.emit(OP_V_ISTYPE_C, k, lit, push=1)
            elif k is not None:
                self.visit(kind)
                self.emit(OP_V_ISTYPE, k)
            else:
                self.visit(reading)
                self.visit(kind)
                self.emit(OP_R_ISTYPE, push=-1)
        elif op == OP_GT:
            x, y = children
            self.visit(x)
            lit = self.literal_of(y)
            if lit is not None:
                self.emit(OP_GT_C, 0, lit)
            else:
                self.visit(y)
                self.emit(OP_GT, push=-1)
        elif op == OP_SCALE:
            s, w = children
            lit = self.literal_of(s)
            if lit is not None:
                self.visit(w)
                self.emit(OP_SCALE_C, 0, lit)
            else:
                self.visit(s)
                self.visit(w)
                self.emit(OP_SCALE, push=-1)
        elif op == OP_WD_FLOATS:
            self.visit(children[0])
            self.visit(children[1])
            self.emit(op, push=-1)
        else:  # OP_WD_BEARING
            self.visit(children[0])
            self.emit(op)

    def array(self) -> np.ndarray:
        rows = self.rows
        out = np.array([(0.0, 0.0, f0, f1) for _, _, f0, f1, _ in rows], dtype=np.float64)
        out = out.reshape(-1, 4)
        ints = out.view(np.int64)
        ints[:, :2] = np.array([(op, a) for op, a, _, _, _ in rows], dtype=np.int64)
        jumps = [r for r, row in enumerate(rows) if row[4] is not None]
        if jumps:
            ints[jumps, 3] = [rows[r][4] for r in jumps]
        return out


def _nest(tree):
    """The prefix node list as nested ``(node, [children])``."""
    nodes = list(tree)
    if not nodes:
        raise UnsupportedPrimitive("empty tree")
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
        raise UnsupportedPrimitive("nodes left after the end of the tree")
    return root


def encode_tree(tree: gp.PrimitiveTree, pset) -> EncodedTree:
    """Encode one tree of a foraging primitive set, or raise :class:`UnsupportedPrimitive`."""
    root = _nest(tree)
    if not issubclass(root[0].ret, F.WheelDrive):
        raise UnsupportedPrimitive(f"tree returns {root[0].ret.__name__}, not WheelDrive")
    enc = _Encoder(pset)
    enc.visit(root)
    assert enc.sp == 1, enc.sp
    return EncodedTree(enc.array(), enc.n_random, enc.max_sp, enc.max_input)


def link_programs(encoded: list[EncodedTree], n_inputs: int | None = None) -> Programs:
    """Pack encoded trees (e.g. from a per-tree-text cache) into one Programs; program ``p``
    is ``encoded[p]``. ``n_inputs``: require inputs this wide even if no tree reads them all."""
    if not encoded:
        raise ValueError("no programs")
    n_prog = len(encoded)
    lengths = np.array([len(e) for e in encoded], dtype=np.int64)
    n_random = np.array([e.n_random for e in encoded], dtype=np.int64)
    needed = max(e.max_input for e in encoded) + 1
    needed = needed if n_inputs is None else max(needed, n_inputs)
    starts = 2 + n_prog + np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    stack_row = int(starts[-1])
    packed = np.zeros((stack_row + max(e.max_stack for e in encoded), 4))
    ints = packed.view(np.int64)
    ints[0, :3] = n_prog, needed, stack_row
    ints[1:2 + n_prog, 0] = starts
    ints[1:1 + n_prog, 1] = n_random
    for e, start in zip(encoded, starts):
        packed[start:start + len(e)] = e.rows
    return Programs(packed, n_random, needed, int(n_random.sum()), int(n_random.max()), lengths)


def compile_programs(trees: list[gp.PrimitiveTree], pset) -> Programs:
    """Encode ``trees`` (program p is ``trees[p]``) for :func:`evaluate_programs`.

    Raises :class:`UnsupportedPrimitive` if some tree uses a node the interpreter does not
    know (a third-party primitive, a dynamic terminal other than RandomBearing, a primitive
    name bound to another function than :mod:`primitives.foraging`'s, an input of a type the
    controller passes as a 4-tuple but that is not a reading); the caller should then fall
    back to :func:`evoforage.engine.trees.compile_tree`.
    """
    return link_programs([encode_tree(t, pset) for t in trees])


# ----------------------------------------------------------------------------- kernel
@numba.njit(inline="always")
def _clamp(x):
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


@numba.njit(inline="always")
def _mod_two_pi(x):
    """Python's ``x % (2 pi)`` (CPython's float_rem)."""
    r = np.fmod(x, TWO_PI)
    if r != 0.0:
        if r < 0.0:
            r += TWO_PI
    else:
        r = 0.0
    return r


@numba.njit(cache=True, nogil=True)
def _evaluate(prog, robot_program, inputs, active, uniforms, u0, out):
    code = prog.view(np.int64)
    n = active.shape[0]
    if (robot_program.shape[0] < n or inputs.shape[0] < n or out.shape[0] < n
            or out.shape[1] < 2):
        raise ValueError("robot_program, inputs and out need a row per robot of active")
    n_prog = code[0, 0]
    if inputs.shape[1] < code[0, 1] or inputs.shape[2] < 4:
        raise ValueError("inputs has too few inputs or columns for these programs")
    st = code[0, 2]
    n_uni = uniforms.shape[0]
    u = u0
    for i in range(n):
        if not active[i]:
            continue
        p = robot_program[i]
        if p < 0 or p >= n_prog:
            raise IndexError("robot_program refers to a program that does not exist")
        s = code[1 + p, 0]
        e = code[2 + p, 0]
        nr = code[1 + p, 1]
        if u + nr > n_uni:
            raise ValueError("too few uniforms: draw random_draws_needed(...) of them")
        j = s
        sp = st  # the next free stack row
        while j < e:
            op = code[j, 0]
            a = code[j, 1]
            if op == OP_JF_VAR:
                if inputs[i, a, 0] == 0.0:
                    j = s + code[j, 3]
                    continue
            elif op == OP_JUMP:
                j = s + a
                continue
            elif op == OP_BOOLVAR:
                prog[sp, 0] = 1.0 if inputs[i, a, 0] != 0.0 else 0.0
                sp += 1
            elif op == OP_CONST:
                prog[sp, 0] = prog[j, 2]
                prog[sp, 1] = prog[j, 3]
                sp += 1
            elif op == OP_READING:
                prog[sp, 0] = a
                sp += 1
            elif op == OP_V_FLOAT:
                prog[sp, 0] = inputs[i, a, 0]
                sp += 1
            elif op == OP_V_DIST:
                prog[sp, 0] = inputs[i, a, 1]
                sp += 1
            elif op == OP_V_BEAR:
                prog[sp, 0] = _mod_two_pi(inputs[i, a, 2])
                sp += 1
            elif op == OP_V_PRESENT:
                prog[sp, 0] = 1.0 if inputs[i, a, 0] != 0.0 else 0.0
                sp += 1
            elif op == OP_RANDOM:
                prog[sp, 0] = uniforms[u + a] * TWO_PI
                sp += 1
            elif op == OP_JF:
                sp -= 1
                if prog[sp, 0] == 0.0:
                    j = s + a
                    continue
            elif op == OP_JF_GT_C:
                sp -= 1
                if not prog[sp, 0] > prog[j, 2]:
                    j = s + code[j, 3]
                    continue
            elif op == OP_JF_GT:
                sp -= 2
                if not prog[sp, 0] > prog[sp + 1, 0]:
                    j = s + code[j, 3]
                    continue
            elif op == OP_JF_ISTYPE_C:
                if not inputs[i, a, 3] == prog[j, 2]:
                    j = s + code[j, 3]
                    continue
            elif op == OP_GT_C:
                prog[sp - 1, 0] = 1.0 if prog[sp - 1, 0] > prog[j, 2] else 0.0
            elif op == OP_GT:
                sp -= 1
                prog[sp - 1, 0] = 1.0 if prog[sp - 1, 0] > prog[sp, 0] else 0.0
            elif op == OP_V_ISTYPE_C:
                prog[sp, 0] = 1.0 if inputs[i, a, 3] == prog[j, 2] else 0.0
                sp += 1
            elif op == OP_V_ISTYPE:
                prog[sp - 1, 0] = 1.0 if inputs[i, a, 3] == prog[sp - 1, 0] else 0.0
            elif op == OP_R_ISTYPE:
                sp -= 1
                k = int(prog[sp - 1, 0])
                prog[sp - 1, 0] = 1.0 if inputs[i, k, 3] == prog[sp, 0] else 0.0
            elif op == OP_R_FLOAT:
                prog[sp - 1, 0] = inputs[i, int(prog[sp - 1, 0]), 0]
            elif op == OP_R_DIST:
                prog[sp - 1, 0] = inputs[i, int(prog[sp - 1, 0]), 1]
            elif op == OP_R_BEAR:
                prog[sp - 1, 0] = _mod_two_pi(inputs[i, int(prog[sp - 1, 0]), 2])
            elif op == OP_R_PRESENT:
                prog[sp - 1, 0] = 1.0 if inputs[i, int(prog[sp - 1, 0]), 0] != 0.0 else 0.0
            elif op == OP_WD_FLOATS:
                sp -= 1
                prog[sp - 1, 0] = _clamp(prog[sp - 1, 0])
                prog[sp - 1, 1] = _clamp(prog[sp, 0])
            elif op == OP_WD_BEARING:
                b = prog[sp - 1, 0]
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
                prog[sp - 1, 0] = left / scale
                prog[sp - 1, 1] = right / scale
            elif op == OP_SCALE_C:
                c = prog[j, 2]
                prog[sp - 1, 0] = c * prog[sp - 1, 0]
                prog[sp - 1, 1] = c * prog[sp - 1, 1]
            elif op == OP_SCALE:
                sp -= 1
                c = prog[sp - 1, 0]
                prog[sp - 1, 0] = c * prog[sp, 0]
                prog[sp - 1, 1] = c * prog[sp, 1]
            else:
                raise ValueError("bad opcode")
            j += 1
        out[i, 0] = prog[st, 0]
        out[i, 1] = prog[st, 1]
        u += nr
    return u


@numba.njit(cache=True, nogil=True)
def _draws(n_random, robot_program, active):
    if robot_program.shape[0] < active.shape[0]:
        raise ValueError("robot_program needs a row per robot of active")
    total = 0
    for i in range(active.shape[0]):
        if active[i]:
            p = robot_program[i]
            if p < 0 or p >= n_random.shape[0]:
                raise IndexError("robot_program refers to a program that does not exist")
            total += n_random[p]
    return total


_NO_UNIFORMS = np.zeros(0)


def evaluate_programs(programs: Programs, robot_program: np.ndarray, inputs: np.ndarray,
                      active: np.ndarray, uniforms: np.ndarray, out: np.ndarray) -> int:
    """Write robot ``i``'s WheelDrive into ``out[i]`` for every active ``i``; the other rows
    of ``out`` are left as they are. Returns the number of uniforms consumed.

    ``robot_program`` int64 (N,), ``inputs`` float64 (N, K, 4), ``active`` bool (N,),
    ``uniforms`` float64 (at least :func:`random_draws_needed` of them), ``out`` float64
    (N, 2). Robot ``i``'s RandomBearing draws are ``uniforms[base_i:base_i + n_random]`` in
    prefix order, ``base_i`` counting the draws of the active robots before it. (Other dtypes
    and layouts work but each compiles a kernel of its own.)
    """
    return _evaluate(programs.packed, robot_program, inputs, active, uniforms, 0, out)


def random_draws_needed(programs: Programs, robot_program: np.ndarray, active: np.ndarray) -> int:
    """How many uniforms :func:`evaluate_programs` consumes for this mask: draw them with
    ``rng.random(n)`` (the same doubles, in order, as ``n`` calls of ``rng.random()``)."""
    if programs.total_random == 0:
        return 0
    return int(_draws(programs.n_random, robot_program, active))


class UniformStream:
    """``rng``'s uniforms drawn ahead in blocks and handed out in order.

    The values consumed are exactly those the Python path's ``rng.random()`` calls would
    give, in the same order; only the generator's own state runs ahead (by up to a block),
    so draw nothing else from ``rng`` while the stream is in use, or call :meth:`sync` first.
    """

    def __init__(self, rng: np.random.Generator, block: int = 4096):
        self.rng = rng
        self.block = block
        self.buffer = _NO_UNIFORMS
        self.pos = 0

    def reserve(self, n: int) -> None:
        """Make sure at least ``n`` unconsumed uniforms are buffered."""
        left = self.buffer.shape[0] - self.pos
        if left < n:
            self.buffer = np.concatenate([self.buffer[self.pos:],
                                          self.rng.random(max(self.block, n - left))])
            self.pos = 0

    def sync(self) -> None:
        """Rewind ``rng`` to just after the uniforms consumed so far (its state is then the
        one the Python path leaves) and drop the buffer. PCG64 / PCG64DXSM generators only."""
        left = self.buffer.shape[0] - self.pos
        if left:
            bg = self.rng.bit_generator
            if not isinstance(bg, (np.random.PCG64, np.random.PCG64DXSM)):
                raise NotImplementedError(f"cannot rewind a {type(bg).__name__} generator")
            bg.advance((1 << 128) - left)  # one 64-bit step per double; wraps round
        self.buffer = _NO_UNIFORMS
        self.pos = 0


def evaluate_step(programs: Programs, robot_program: np.ndarray, inputs: np.ndarray,
                  active: np.ndarray, stream: UniformStream, out: np.ndarray) -> np.ndarray:
    """:func:`evaluate_programs` with the RandomBearing draws taken from ``stream``, in one
    kernel call (no :func:`random_draws_needed` call, no per-step ``rng.random``); returns
    ``out``."""
    if programs.total_random:
        need = active.shape[0] * programs.max_random
        if stream.buffer.shape[0] - stream.pos < need:
            stream.reserve(need)
        stream.pos = _evaluate(programs.packed, robot_program, inputs, active, stream.buffer,
                               stream.pos, out)
    else:
        _evaluate(programs.packed, robot_program, inputs, active, _NO_UNIFORMS, 0, out)
    return out


def disassemble(programs: Programs, p: int) -> list[str]:
    """Program ``p`` as readable lines (for debugging)."""
    ints = programs.packed.view(np.int64)
    start, end = int(ints[1 + p, 0]), int(ints[2 + p, 0])
    lines = []
    for j in range(start, end):
        op, a = int(ints[j, 0]), int(ints[j, 1])
        f0 = programs.packed[j, 2]
        last = int(ints[j, 3]) if op in _INT_TARGET else programs.packed[j, 3]
        lines.append(f"{j - start:4d} {OP_NAMES[op][3:]:<12} {a:4d} {f0:g} {last:g}")
    return lines
