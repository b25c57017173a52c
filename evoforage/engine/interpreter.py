"""A numba stack interpreter for GP trees: every agent's tree in one kernel call.

The Python path (:func:`evoforage.engine.trees.compile_tree`, one closure call per agent)
costs microseconds per agent and step. Here the trees of a team are encoded once into one
flat array, and one ``@njit`` kernel runs all active agents' programs, with results identical
(bit for bit) to the closures, provided each primitive's kernel operation computes what its
Python function computes (the primitive set writes each formula once and compiles it for
both).

This module is the problem-neutral machinery: the row layout, the encoding of a tree in
evaluation order with ``IF`` as jumps, literals, input references and uniform random leaves,
linking several trees into one program table, the stream of uniforms, and the kernel
factory. A primitive set supplies the rest as a :class:`TreeInterpreter`: a
:class:`TreeEncoder` subclass (its opcodes, how each primitive is emitted, the width of a
value) and the numba function that applies its opcodes (:func:`make_kernel`).

Usage (one team, one episode)::

    interp = pset.interpreter                              # the primitive set's
    programs = interp.compile_programs(trees, pset)        # may raise UnsupportedPrimitive
    agent_program = np.arange(n_agents)                    # heterogeneous; zeros if not
    out = np.zeros((n_agents, programs.value_width))
    # per step, drawing exactly what the Python path draws:
    u = rng.random(random_draws_needed(programs, agent_program, active))
    interp.evaluate_programs(programs, agent_program, inputs, active, u, out)
    # or, in one kernel call, with the draws buffered ahead (same values, same order):
    stream = UniformStream(rng)                            # once per episode
    interp.evaluate_step(programs, agent_program, inputs, active, stream, out)

Encoding. A tree becomes rows ``(opcode, operand a, f0, f1)`` in evaluation order: children
left to right, then the node. ``IF_<T>(c, a, b)`` compiles to ``c JUMP_IF_FALSE a JUMP b``,
so only the taken branch runs; that is safe because every primitive the interpreter accepts
is pure and cannot raise. A uniform leaf (a dynamic terminal the encoder lists in
``uniform_terminals``, whose Python function is ``scale * draw()``) is the only impure node:
each one carries its rank among the tree's uniform leaves in prefix order (the order in which
the Python closure, which evaluates both IF branches, draws) and reads
``uniforms[base + rank] * scale``, so a skipped branch still "consumes" its draws and the
stream stays aligned with the Python path.

Values on the stack are ``value_width`` floats (1 or 2, the primitive set's choice): the
tree's root value is written to the agent's row of ``out``. An input the stack cannot hold
(a record of several columns, e.g. a sensor reading) is pushed by reference, as its input
index, by :data:`OP_INPUT`; the primitive set's operations read its columns from ``inputs``.

Opcodes below :data:`FIRST_PRIMITIVE_OP` belong to this module; a primitive set numbers its
own from there. Its operations may also jump: they return whether to take the jump whose
target (relative to the program's first row) the row keeps in column 3 as int64 bits.

A primitive set's interpreter, in short (``primitives/foraging.py`` is the full example)::

    class MyEncoder(TreeEncoder):          # value_width, root_type, if_function, ...
        def primitive(self, node, children):
            for child in children:
                self.visit(child)
            self.emit(OP_MINE, push=1 - len(children))

    @numba.njit
    def apply_my_op(op, a, j, prog, code, sp, inputs, i):   # -> (sp, jump)
        ...

    MY_INTERPRETER = TreeInterpreter(MyEncoder, make_kernel("mine", apply_my_op, 1, 1))
    pset.interpreter = MY_INTERPRETER
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Callable, ClassVar, Mapping

import numba
import numpy as np
from deap import gp

from evoforage.engine.jit import specialise


class UnsupportedPrimitive(NotImplementedError):
    """A tree uses a node the interpreter does not know: use the Python closures instead."""


# ----------------------------------------------------------------------------- opcodes
# Row layout: column 0 opcode (int64 bits), column 1 operand ``a`` (int64 bits), columns 2-3
# the literal operands f0, f1 (float64), except that jumps taken by a primitive set's
# operations keep their target in column 3 (int64 bits). Targets are relative to the
# program's first row.
OP_JUMP = 0             # go to a
OP_JUMP_IF_FALSE = 1    # pop c; if c == 0 go to a
OP_CONST = 2            # push the literal (f0, f1)
OP_INPUT = 3            # push a reference to input a (its index)
OP_UNIFORM = 4          # push uniforms[base + a] * f0
FIRST_PRIMITIVE_OP = 8  # a primitive set's opcodes start here

GENERIC_OP_NAMES = {OP_JUMP: "JUMP", OP_JUMP_IF_FALSE: "JUMP_IF_FALSE", OP_CONST: "CONST",
                    OP_INPUT: "INPUT", OP_UNIFORM: "UNIFORM"}


# ----------------------------------------------------------------------------- encoding
@dataclass(frozen=True)
class EncodedTree:
    """One tree's program (rows as in :class:`Programs`, jump targets relative to its first
    row). Independent of the other trees, so it can be cached per tree text."""

    rows: np.ndarray      # float64 (L, 4), int fields as int64 bits
    n_random: int         # uniform leaves (draws per evaluation)
    max_stack: int
    max_input: int        # highest input index used, -1 if none
    value_width: int      # floats per value (the root's value is written out)

    def __len__(self) -> int:
        return self.rows.shape[0]


@dataclass(frozen=True)
class Programs:
    """Several trees' programs in one array ``packed`` (R, 4), so that the kernel takes one
    array for all of them (numba's dispatch costs ~0.25 µs per array argument):

    * row 0: ``n_programs, n_inputs, stack_row, value_width`` (int64 bits);
    * rows ``1 + p``, p = 0..P: ``first_row, n_random`` (int64 bits; row 1 + P: end of code);
    * the code rows (see the opcodes);
    * ``max_stack`` float rows at the end: the kernel's stack, so one Programs object must not
      be evaluated from two threads at once.
    """

    packed: np.ndarray
    n_random: np.ndarray  # int64 (P,): uniform leaves of each program
    n_inputs: int         # inputs.shape[1] must be at least this
    total_random: int     # sum of n_random: 0 means no program ever draws
    max_random: int       # max of n_random
    lengths: np.ndarray   # int64 (P,): code rows of each program
    value_width: int      # columns of out the programs write

    @property
    def n_programs(self) -> int:
        return self.n_random.shape[0]


def plain_number(value, name) -> float:
    """``value`` as a float if it is a plain number (so the kernel computes with what the
    Python path computes with), else :class:`UnsupportedPrimitive`."""
    if isinstance(value, (bool, int, float, np.integer, np.floating)):
        f = float(value)
        if f == value or f != f:
            return f
    raise UnsupportedPrimitive(f"literal {name!r} = {value!r} is not a plain number")


def nest(tree) -> tuple:
    """The prefix node list as nested ``(node, [children])``."""
    nodes = list(tree)
    if not nodes:
        raise UnsupportedPrimitive("empty tree")
    pos = 0

    def nested():
        nonlocal pos
        if pos >= len(nodes):
            raise UnsupportedPrimitive("incomplete tree")
        node = nodes[pos]
        pos += 1
        return node, [nested() for _ in range(node.arity)]

    root = nested()
    if pos != len(nodes):
        raise UnsupportedPrimitive("nodes left after the end of the tree")
    return root


class TreeEncoder:
    """Encodes one tree of a primitive set; subclass it per primitive set.

    The base class emits what is common to every set: literals (:meth:`literal`), input
    references (:data:`OP_INPUT`, for inputs of ``reference_types``), uniform leaves,
    ``IF_<T>`` as jumps (the set's ``if_function`` bound to names starting ``IF_``), and the
    condition of an IF as a value tested by :data:`OP_JUMP_IF_FALSE`. A subclass emits its
    primitives in :meth:`primitive` and other inputs in :meth:`scalar_input`, and may fuse a
    condition into one jumping row in :meth:`condition_jump`. ``sp`` tracks the stack depth:
    ``emit(..., push=k)`` for a row that grows the stack by ``k`` values.
    """

    #: floats per value on the stack (1 or 2): the root value is written to ``out[i, :width]``
    value_width: ClassVar[int] = 1
    #: the type a tree must return (a subclass of it), or None for any
    root_type: ClassVar[type | None] = None
    #: the function the set binds to its ``IF_<T>(cond, a, b)`` primitives (a staticmethod)
    if_function: ClassVar[Callable | None] = None
    #: input types pushed by reference (a record of columns the operations read)
    reference_types: ClassVar[tuple[type, ...]] = ()
    #: dynamic terminals that are ``scale * uniform``: name -> (return type, scale)
    uniform_terminals: ClassVar[Mapping[str, tuple[type, float]]] = {}
    #: names of the set's own opcodes (for :meth:`TreeInterpreter.disassemble`)
    op_names: ClassVar[Mapping[int, str]] = {}
    #: the set's opcodes that may jump (their target is in column 3)
    jump_ops: ClassVar[frozenset[int]] = frozenset()

    def __init__(self, pset):
        self.pset = pset
        self.context = pset.deap.context
        self.inputs = {name: k for k, name in enumerate(pset.input_names)}
        self.rows: list[list] = []  # [op, a, f0, f1, int target or None]
        self.sp = 0
        self.max_sp = 0
        self.n_random = 0
        self.max_input = -1

    # -- hooks for a primitive set
    def primitive(self, node: gp.Primitive, children: list) -> None:
        """Emit a (non-IF) primitive with its children."""
        raise UnsupportedPrimitive(f"primitive {node.name!r} is not known to the interpreter")

    def scalar_input(self, node: gp.Terminal, k: int) -> None:
        """Emit input ``k`` of a type not in ``reference_types``."""
        raise UnsupportedPrimitive(
            f"input {node.value!r} of type {node.ret.__name__} is not supported")

    def condition_jump(self, cond) -> int:
        """Emit the test of ``cond`` and a jump taken when it is false; return its row."""
        self.visit(cond)
        return self.emit(OP_JUMP_IF_FALSE, -1, push=-1)

    def literal(self, value, ret: type, name: str) -> tuple[float, float]:
        """``(f0, f1)`` of a literal terminal: a number, or a tuple of ``value_width`` numbers."""
        if isinstance(value, tuple):
            if self.value_width == 2 and len(value) == 2:
                return plain_number(value[0], name), plain_number(value[1], name)
            raise UnsupportedPrimitive(f"literal {name!r} = {value!r} is not a plain number")
        return plain_number(value, name), 0.0

    # -- rows
    def emit(self, op: int, a: int = 0, f=(0.0, 0.0), push: int = 0, target: int | None = None):
        """Append a row; ``target`` marks a row whose jump target goes in column 3."""
        self.rows.append([op, a, f[0], f[1], target])
        self.sp += push
        self.max_sp = max(self.max_sp, self.sp)
        return len(self.rows) - 1

    def patch(self, row: int, target: int) -> None:
        """Set the jump target of ``row``."""
        if self.rows[row][4] is not None:
            self.rows[row][4] = target
        else:
            self.rows[row][1] = target

    # -- classification of subtrees
    def input_index(self, sub, of_type: type | tuple[type, ...]) -> int | None:
        """Input index if ``sub`` is an input terminal of (a subclass of) ``of_type``."""
        node, _ = sub
        if (isinstance(node, gp.Terminal) and isinstance(node.value, str)
                and node.value in self.inputs and issubclass(node.ret, of_type)):
            k = self.inputs[node.value]
            self.max_input = max(self.max_input, k)
            return k
        return None

    def literal_of(self, sub) -> tuple[float, float] | None:
        """(f0, f1) if ``sub`` is a literal terminal, else None."""
        node, _ = sub
        if not isinstance(node, gp.Terminal):
            return None
        name = node.value
        if not isinstance(name, str):  # a non-symbolic terminal (e.g. an ephemeral)
            return self.literal(name, node.ret, repr(name))
        if name in self.inputs or name in self.pset.dynamic_terminals:
            return None
        if name not in self.context:
            raise UnsupportedPrimitive(f"terminal {name!r} is not in the primitive set")
        return self.literal(self.context[name], node.ret, name)

    def is_if(self, node) -> bool:
        """Whether ``node`` is one of the set's ``IF_<T>`` (an ``IF_`` name bound to another
        function is refused)."""
        if not (isinstance(node, gp.Primitive) and node.name.startswith("IF_")):
            return False
        if (self.if_function is None or self.context.get(node.name) is not self.if_function
                or node.arity != 3):
            raise UnsupportedPrimitive(f"primitive {node.name!r} is not the set's IF")
        return True

    # -- emission
    def visit(self, sub) -> None:
        node, children = sub
        if isinstance(node, gp.Primitive):
            if self.is_if(node):
                self.if_then_else(children)
            else:
                self.primitive(node, children)
        else:
            self.terminal(node)

    def terminal(self, node) -> None:
        name = node.value
        if isinstance(name, str) and name in self.inputs:
            k = self.input_index((node, []), self.reference_types)
            if k is not None:
                self.emit(OP_INPUT, k, push=1)
            else:
                k = self.inputs[name]
                self.max_input = max(self.max_input, k)
                self.scalar_input(node, k)
            return
        if isinstance(name, str) and name in self.pset.dynamic_terminals:
            uniform = self.uniform_terminals.get(name)
            if uniform is None or node.ret is not uniform[0]:
                raise UnsupportedPrimitive(f"dynamic terminal {name!r} is not supported")
            self.emit(OP_UNIFORM, self.n_random, (float(uniform[1]), 0.0), push=1)
            self.n_random += 1
            return
        self.emit(OP_CONST, 0, self.literal_of((node, [])), push=1)

    def if_then_else(self, children) -> None:
        cond, a, b = children
        jf = self.condition_jump(cond)
        self.visit(a)
        j = self.emit(OP_JUMP, -1)
        self.sp -= 1  # branch b starts where branch a did
        self.patch(jf, len(self.rows))
        self.visit(b)
        self.patch(j, len(self.rows))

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

    def encode(self, tree) -> EncodedTree:
        root = nest(tree)
        root_type = self.root_type
        if root_type is not None and not issubclass(root[0].ret, root_type):
            raise UnsupportedPrimitive(
                f"tree returns {root[0].ret.__name__}, not {root_type.__name__}")
        self.visit(root)
        assert self.sp == 1, self.sp
        return EncodedTree(self.array(), self.n_random, self.max_sp, self.max_input,
                           self.value_width)


class RecordEncoder(TreeEncoder):
    """An encoder for a primitive set whose trees read a per-individual **record** of
    columns (the ant's or the agent's senses, built before the tree runs): each primitive is
    one opcode that pops its children and pushes one value (:attr:`primitive_ops`), and each
    terminal named in :attr:`column_terminals` pushes a record column with
    :attr:`column_op`. The set's kernel implements the opcodes."""

    #: the primitive set's name, checked so an encoder never takes another set's trees
    set_name: ClassVar[str] = ""
    #: primitive name -> opcode
    primitive_ops: ClassVar[Mapping[str, int]] = {}
    #: terminal name -> the record column it reads
    column_terminals: ClassVar[Mapping[str, int]] = {}
    #: the opcode that pushes a record column (its column in ``a``)
    column_op: ClassVar[int] = -1

    def __init__(self, pset):
        if pset.name != self.set_name:
            raise UnsupportedPrimitive(f"primitive set {pset.name!r} is not the "
                                       f"{self.set_name} set")
        super().__init__(pset)

    def terminal(self, node) -> None:
        name = node.value
        if name in self.column_terminals:
            self.emit(self.column_op, self.column_terminals[name], push=1)
        else:
            super().terminal(node)

    def primitive(self, node, children) -> None:
        op = self.primitive_ops.get(node.name)
        if op is None:
            raise UnsupportedPrimitive(f"primitive {node.name!r} is not known to the interpreter")
        for child in children:
            self.visit(child)
        self.emit(op, push=1 - len(children))


def link_programs(encoded: list[EncodedTree], n_inputs: int | None = None) -> Programs:
    """Pack encoded trees (e.g. from a per-tree-text cache) into one Programs; program ``p``
    is ``encoded[p]``. ``n_inputs``: require inputs this wide even if no tree reads them all."""
    if not encoded:
        raise ValueError("no programs")
    widths = {e.value_width for e in encoded}
    if len(widths) != 1:
        raise ValueError(f"programs of different value widths {sorted(widths)}")
    n_prog = len(encoded)
    lengths = np.array([len(e) for e in encoded], dtype=np.int64)
    n_random = np.array([e.n_random for e in encoded], dtype=np.int64)
    needed = max(e.max_input for e in encoded) + 1
    needed = needed if n_inputs is None else max(needed, n_inputs)
    starts = 2 + n_prog + np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    stack_row = int(starts[-1])
    width = widths.pop()
    packed = np.zeros((stack_row + max(e.max_stack for e in encoded), 4))
    ints = packed.view(np.int64)
    ints[0, :4] = n_prog, needed, stack_row, width
    ints[1:2 + n_prog, 0] = starts
    ints[1:1 + n_prog, 1] = n_random
    for e, start in zip(encoded, starts):
        packed[start:start + len(e)] = e.rows
    return Programs(packed, n_random, needed, int(n_random.sum()), int(n_random.max()),
                    lengths, width)


# ----------------------------------------------------------------------------- kernel
def _kernel_template(prog, agent_program, inputs, active, uniforms, u0, out):
    """Write agent ``i``'s root value into ``out[i, :VALUE_WIDTH]`` for every active ``i``;
    return the position in ``uniforms`` after the draws consumed. ``apply_op``,
    ``VALUE_WIDTH`` and ``INPUT_COLUMNS`` are bound by :func:`make_kernel`."""
    code = prog.view(np.int64)
    n = active.shape[0]
    if (agent_program.shape[0] < n or inputs.shape[0] < n or out.shape[0] < n
            or out.shape[1] < VALUE_WIDTH):
        raise ValueError("agent_program, inputs and out need a row per agent of active")
    if code[0, 3] != VALUE_WIDTH:
        raise ValueError("these programs were encoded for another primitive set")
    n_prog = code[0, 0]
    if inputs.shape[1] < code[0, 1] or inputs.shape[2] < INPUT_COLUMNS:
        raise ValueError("inputs has too few inputs or columns for these programs")
    st = code[0, 2]
    n_uni = uniforms.shape[0]
    u = u0
    for i in range(n):
        if not active[i]:
            continue
        p = agent_program[i]
        if p < 0 or p >= n_prog:
            raise IndexError("agent_program refers to a program that does not exist")
        s = code[1 + p, 0]
        e = code[2 + p, 0]
        nr = code[1 + p, 1]
        if u + nr > n_uni:
            raise ValueError("too few uniforms: draw random_draws_needed(...) of them")
        j = s
        sp = st  # the next free stack row
        while j < e:
            op = code[j, 0]
            if op >= FIRST_PRIMITIVE_OP:
                sp, jump = apply_op(op, code[j, 1], j, prog, code, sp, inputs, i)
                if jump:
                    j = s + code[j, 3]
                    continue
            elif op == OP_JUMP:
                j = s + code[j, 1]
                continue
            elif op == OP_JUMP_IF_FALSE:
                sp -= 1
                if prog[sp, 0] == 0.0:
                    j = s + code[j, 1]
                    continue
            elif op == OP_CONST:
                prog[sp, 0] = prog[j, 2]
                if VALUE_WIDTH > 1:
                    prog[sp, 1] = prog[j, 3]
                sp += 1
            elif op == OP_INPUT:
                prog[sp, 0] = code[j, 1]
                sp += 1
            elif op == OP_UNIFORM:
                prog[sp, 0] = uniforms[u + code[j, 1]] * prog[j, 2]
                sp += 1
            else:
                raise ValueError("bad opcode")
            j += 1
        for c in range(VALUE_WIDTH):
            out[i, c] = prog[st, c]
        u += nr
    return u


def make_kernel(name: str, apply_op, value_width: int, input_columns: int):
    """The interpreter kernel of a primitive set, compiled with its operations inlined.

    ``apply_op(op, a, j, prog, code, sp, inputs, i) -> (sp, jump)`` is an
    ``@njit(inline="always")`` function applying opcode ``op >= FIRST_PRIMITIVE_OP`` (row
    ``j``, operand ``a``) for agent ``i``: the stack is ``prog[st:sp]`` (value ``k`` in
    ``prog[k, :value_width]``; ``code`` is ``prog`` as int64), the literals are
    ``prog[j, 2:4]``, input ``k`` of agent ``i`` is ``inputs[i, k, :input_columns]``. It
    returns the new stack top and whether to jump to the row's column-3 target; it raises
    ``ValueError`` for an opcode it does not know. The kernel is compiled without reference
    counting (see :func:`~evoforage.engine.jit.specialise`), so ``apply_op`` must not
    allocate arrays.

    The kernel is ``kernel(prog, agent_program, inputs, active, uniforms, u0, out) -> u``
    (``prog`` = :attr:`Programs.packed`; see :meth:`TreeInterpreter.evaluate_programs`).
    """
    if value_width not in (1, 2):
        raise ValueError("value_width must be 1 or 2 (a literal holds two floats)")
    return specialise(_kernel_template, name, refcounts=False, apply_op=apply_op,
                      VALUE_WIDTH=int(value_width), INPUT_COLUMNS=int(input_columns))


def _step_template(state, inputs, active, uniforms, u0, out):
    """The kernel with its programs as one ``state`` tuple ``(packed, agent_program)``; the
    interpreter's ``kernel`` is bound by :attr:`TreeInterpreter.step_kernel`."""
    packed, agent_program = state
    return kernel(packed, agent_program, inputs, active, uniforms, u0, out)


@numba.njit(cache=True, nogil=True)
def _draws(n_random, agent_program, active):
    if agent_program.shape[0] < active.shape[0]:
        raise ValueError("agent_program needs a row per agent of active")
    total = 0
    for i in range(active.shape[0]):
        if active[i]:
            p = agent_program[i]
            if p < 0 or p >= n_random.shape[0]:
                raise IndexError("agent_program refers to a program that does not exist")
            total += n_random[p]
    return total


#: an empty uniform buffer, for programs that never draw
NO_UNIFORMS = np.zeros(0)


def random_draws_needed(programs: Programs, agent_program: np.ndarray, active: np.ndarray) -> int:
    """How many uniforms an evaluation consumes for this mask: draw them with
    ``rng.random(n)`` (the same doubles, in order, as ``n`` calls of ``rng.random()``)."""
    if programs.total_random == 0:
        return 0
    return int(_draws(programs.n_random, agent_program, active))


class UniformStream:
    """``rng``'s uniforms drawn ahead in blocks and handed out in order.

    The values consumed are exactly those the Python path's ``rng.random()`` calls would
    give, in the same order; only the generator's own state runs ahead (by up to a block),
    so draw nothing else from ``rng`` while the stream is in use, or call :meth:`sync` first.
    ``buffer[pos:]`` are the uniforms not consumed yet.
    """

    def __init__(self, rng: np.random.Generator, block: int = 4096):
        self.rng = rng
        self.block = block
        self.buffer = NO_UNIFORMS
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
        self.buffer = NO_UNIFORMS
        self.pos = 0


@dataclass(frozen=True)
class TreeInterpreter:
    """A primitive set's interpreter: its encoder class and its compiled kernel."""

    encoder: type[TreeEncoder]
    kernel: Callable  # from make_kernel

    @property
    def value_width(self) -> int:
        return self.encoder.value_width

    @cached_property
    def step_kernel(self) -> Callable:
        """``step(state, inputs, active, uniforms, u0, out) -> u`` with ``state = (packed,
        agent_program)``: the kernel in the form of a controller's step function for a
        compiled episode loop."""
        name = getattr(self.kernel, "specialised_name", self.kernel.__name__)
        return specialise(_step_template, name, refcounts=False, kernel=self.kernel)

    def encode_tree(self, tree: gp.PrimitiveTree, pset) -> EncodedTree:
        """Encode one tree, or raise :class:`UnsupportedPrimitive`."""
        return self.encoder(pset).encode(tree)

    def compile_programs(self, trees: list[gp.PrimitiveTree], pset,
                         n_inputs: int | None = None) -> Programs:
        """Encode ``trees`` (program p is ``trees[p]``) and link them.

        Raises :class:`UnsupportedPrimitive` if some tree uses a node the interpreter does
        not know (a third-party primitive, a dynamic terminal that is not a uniform leaf, a
        primitive name bound to another function than the set's, an input of a type the
        encoder cannot pass); the caller should then fall back to
        :func:`evoforage.engine.trees.compile_tree`.
        """
        return link_programs([self.encode_tree(t, pset) for t in trees], n_inputs)

    def evaluate_programs(self, programs: Programs, agent_program: np.ndarray,
                          inputs: np.ndarray, active: np.ndarray, uniforms: np.ndarray,
                          out: np.ndarray) -> int:
        """Write agent ``i``'s root value into ``out[i]`` for every active ``i``; the other
        rows of ``out`` are left as they are. Returns the number of uniforms consumed.

        ``agent_program`` int64 (N,), ``inputs`` float64 (N, K, C), ``active`` bool (N,),
        ``uniforms`` float64 (at least :func:`random_draws_needed` of them), ``out`` float64
        (N, value_width). Agent ``i``'s draws are ``uniforms[base_i:base_i + n_random]`` in
        prefix order, ``base_i`` counting the draws of the active agents before it. (Other
        dtypes and layouts work but each compiles a kernel of its own.)
        """
        return self.kernel(programs.packed, agent_program, inputs, active, uniforms, 0, out)

    def evaluate_step(self, programs: Programs, agent_program: np.ndarray, inputs: np.ndarray,
                      active: np.ndarray, stream: UniformStream, out: np.ndarray) -> np.ndarray:
        """:meth:`evaluate_programs` with the draws taken from ``stream``, in one kernel call
        (no :func:`random_draws_needed` call, no per-step ``rng.random``); returns ``out``."""
        if programs.total_random:
            need = active.shape[0] * programs.max_random
            if stream.buffer.shape[0] - stream.pos < need:
                stream.reserve(need)
            stream.pos = self.kernel(programs.packed, agent_program, inputs, active,
                                     stream.buffer, stream.pos, out)
        else:
            self.kernel(programs.packed, agent_program, inputs, active, NO_UNIFORMS, 0, out)
        return out

    def disassemble(self, programs: Programs, p: int) -> list[str]:
        """Program ``p`` as readable lines (for debugging)."""
        ints = programs.packed.view(np.int64)
        start, end = int(ints[1 + p, 0]), int(ints[2 + p, 0])
        names = {**GENERIC_OP_NAMES, **self.encoder.op_names}
        lines = []
        for j in range(start, end):
            op, a = int(ints[j, 0]), int(ints[j, 1])
            f0 = programs.packed[j, 2]
            last = int(ints[j, 3]) if op in self.encoder.jump_ops else programs.packed[j, 3]
            lines.append(f"{j - start:4d} {names.get(op, str(op)):<14} {a:4d} {f0:g} {last:g}")
        return lines
