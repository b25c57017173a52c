"""Body state in and out of a pymunk space, and its step, callable from numba.

pymunk's batch API (:mod:`pymunk.batch`) copies every body's state between a space and a
flat float array in one C loop. Here the same C iterators and ``cpSpaceStep`` are called
from compiled code through their addresses, so a run of physics steps needs no trip through
Python (see :mod:`.compiled_episode`). The float arrays are numpy arrays that the batch
buffers point at, so nothing is copied or allocated per step.

Usage::

    io = BodyIO(space)           # after the last body is added
    io.pull()                    # io.state: (bodies, 6) angle, x, y, vx, vy, omega
    io.velocities[:] = ...       # (bodies, 3) vx, vy, omega
    io.push()                    # every body's velocity
    step(io.addresses, 0.1)      # what ``space.step(0.1)`` does, minus its Python

Rows follow pymunk's body order: dynamic and kinematic bodies in the order they were added,
then static ones. Bodies must not be added or removed while a ``BodyIO`` is in use
(constraints may). ``space.step`` stays usable: it calls the same ``cpSpaceStep``.
"""

from __future__ import annotations

import numpy as np
import pymunk
import pymunk.batch as pbatch
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic
from pymunk._chipmunk import ffi, lib


def address(cdata) -> int:
    return int(ffi.cast("uintptr_t", cdata))


_STEP = address(ffi.addressof(lib, "cpSpaceStep"))
_EACH_BODY = address(ffi.addressof(lib, "cpSpaceEachBody"))
_GET = address(ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched"))
_SET = address(ffi.addressof(lib, "pmSpaceBodySetIteratorFuncBatched"))
_READ_FIELDS = (pbatch.BodyFields.ANGLE | pbatch.BodyFields.POSITION
                | pbatch.BodyFields.VELOCITY | pbatch.BodyFields.ANGULAR_VELOCITY)
_WRITE_FIELDS = pbatch.BodyFields.VELOCITY | pbatch.BodyFields.ANGULAR_VELOCITY
#: rows of ``BodyIO.addresses``
SPACE, STEP, EACH_BODY, GET, READ_DATA, SET, WRITE_DATA = range(7)


@intrinsic
def _call_step(typingctx, function, space, dt):
    """``cpSpaceStep(space, dt)`` through its address (pointers as 64-bit integers)."""
    def codegen(context, builder, signature, args):
        f, sp, dt_ = args
        fnty = ir.FunctionType(ir.VoidType(), [ir.IntType(64), ir.DoubleType()])
        builder.call(builder.inttoptr(f, fnty.as_pointer()), [sp, dt_])
        return context.get_dummy_value()
    return types.void(types.uint64, types.uint64, types.float64), codegen


@intrinsic
def _call_each_body(typingctx, function, space, iterator, data):
    """``cpSpaceEachBody(space, iterator, data)`` through its address."""
    def codegen(context, builder, signature, args):
        f, sp, it, data_ = args
        fnty = ir.FunctionType(ir.VoidType(), [ir.IntType(64)] * 3)
        builder.call(builder.inttoptr(f, fnty.as_pointer()), [sp, it, data_])
        return context.get_dummy_value()
    return types.void(types.uint64, types.uint64, types.uint64, types.uint64), codegen


class _Batch:
    """A pymunk batch buffer over a numpy array, and the iterator's argument struct."""

    def __init__(self, fields, array: np.ndarray):
        self.buffer = pbatch.Buffer()
        self.buffer.set_float_buf(array)
        self.data = ffi.new("pmBatchedData *")
        self.data.fields = fields.value
        self.data.floatArray = self.buffer._float_arr
        self.data.intArray = self.buffer._int_arr
        # (num, max) of the float array: the iterators append at num, so it is reset to 0
        self.count = np.frombuffer(ffi.buffer(self.buffer._float_arr, 8), dtype=np.int32)


class BodyIO:
    """Every body's state of ``space`` as numpy arrays, read and written in one C call each.

    :meth:`bind` moves it to another space with as many bodies (a world's next episode), so
    its buffers are made once per world: pymunk never frees a batch buffer's C array.
    """

    def __init__(self, space: pymunk.Space):
        # room for every body and the static one, plus one spare row: pymunk grows
        # (reallocates) an array as soon as it is full
        capacity = len(space.bodies) + 2
        self._raw = np.zeros(capacity * 6)
        self._velocities = np.zeros(capacity * 3)
        self._read = _Batch(_READ_FIELDS, self._raw)
        self._write = _Batch(_WRITE_FIELDS, self._velocities)
        self.counts = (self._read.count, self._write.count)
        self.rows = -1
        if not self.bind(space):
            raise RuntimeError("BodyIO could not read the space's bodies")

    def bind(self, space: pymunk.Space) -> bool:
        """Use ``space`` from now on; False when it has more bodies than the buffers hold."""
        self.space = space
        self.space_address = address(space._space)
        self.addresses = np.array([self.space_address, _STEP, _EACH_BODY, _GET,
                                   address(self._read.data), _SET, address(self._write.data)],
                                  dtype=np.uint64)
        if len(space.bodies) + 2 > self._raw.shape[0] // 6:
            return False
        self.rows = int(_read_bodies(self.addresses, self._read.count)) // 6
        self.state = self._raw[:self.rows * 6].reshape(self.rows, 6)
        self.velocities = self._velocities[:self.rows * 3].reshape(self.rows, 3)
        return True

    def pull(self) -> None:
        pull(self.addresses, self._read.count, self.rows)

    def push(self) -> None:
        push(self.addresses, self._write.count)


@njit(cache=True)
def _read_bodies(addresses, read_count):
    """Read every body into the read buffer; returns the number of floats read."""
    read_count[0] = 0
    _call_each_body(addresses[EACH_BODY], addresses[SPACE], addresses[GET], addresses[READ_DATA])
    return read_count[0]


@njit(cache=True)
def step(addresses, dt):
    """Step the space by ``dt``."""
    _call_step(addresses[STEP], addresses[SPACE], dt)


@njit(cache=True)
def pull(addresses, read_count, rows):
    """Read every body's (angle, x, y, vx, vy, omega) into the read buffer."""
    if _read_bodies(addresses, read_count) != 6 * rows:
        raise RuntimeError("the space's bodies changed after BodyIO was made")


@njit(cache=True)
def push(addresses, write_count):
    """Write every body's (vx, vy, omega) from the write buffer."""
    write_count[0] = 0
    _call_each_body(addresses[EACH_BODY], addresses[SPACE], addresses[SET], addresses[WRITE_DATA])
