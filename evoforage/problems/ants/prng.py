"""The ants' random stream: SplitMix64, in numba and in pure Python, drawing identical numbers.

The compiled world and the pure-Python reference must take every random choice from the same
stream in the same order, so both implement the same small generator (Steele, Lea & Flood,
"Fast splittable pseudorandom number generators", OOPSLA 2014) with the same three draws:

* ``next_u64``: the next 64-bit output;
* ``bernoulli(p)``: ``(u >> 11) * 2**-53 < p`` (a uniform double in [0, 1) against p);
* ``bounded(n)``: a uniform integer in ``[0, n)``, ``n < 2**32``, by Lemire's multiply-shift
  with rejection ("Fast random integer generation in an interval", 2019): exactly uniform.

The stream's 64-bit start state is drawn from the episode's generator
(:func:`evoforage.engine.rng.run_generator` of the episode seed), see :func:`seed_state`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from evoforage.engine.rng import run_generator

MASK64 = (1 << 64) - 1
MASK32 = (1 << 32) - 1
_GOLDEN = 0x9E3779B97F4A7C15
_MIX1 = 0xBF58476D1CE4E5B9
_MIX2 = 0x94D049BB133111EB
_UNIT = 1.0 / 9007199254740992.0  # 2**-53

# numba keeps uint64 arithmetic in uint64 only when every operand is uint64
_U_GOLDEN = np.uint64(_GOLDEN)
_U_MIX1 = np.uint64(_MIX1)
_U_MIX2 = np.uint64(_MIX2)
_U_MASK32 = np.uint64(MASK32)
_U_2_32 = np.uint64(1 << 32)
_U11, _U27, _U30, _U31, _U32 = (np.uint64(k) for k in (11, 27, 30, 31, 32))


def seed_state(seed: int) -> int:
    """The stream's start state for episode ``seed``: one 64-bit draw of its run generator."""
    return int(run_generator(seed).integers(0, 1 << 64, dtype=np.uint64, endpoint=False))


@njit(cache=True, inline="always", error_model="numpy")
def next_u64(state):
    """``(output, new_state)``; ``state`` is a ``np.uint64``."""
    state = state + _U_GOLDEN
    z = state
    z = (z ^ (z >> _U30)) * _U_MIX1
    z = (z ^ (z >> _U27)) * _U_MIX2
    return z ^ (z >> _U31), state


@njit(cache=True, inline="always", error_model="numpy")
def bernoulli(p, state):
    """``(True with probability p, new_state)``."""
    u, state = next_u64(state)
    return np.float64(np.int64(u >> _U11)) * _UNIT < p, state  # via int64: one instruction


@njit(cache=True, inline="always", error_model="numpy")
def bounded(n, state):
    """``(uniform integer in [0, n), new_state)`` for ``1 <= n < 2**32``."""
    un = np.uint64(n)
    u, state = next_u64(state)
    m = (u >> _U32) * un
    low = m & _U_MASK32
    if low < un:
        threshold = (_U_2_32 - un) % un
        while low < threshold:
            u, state = next_u64(state)
            m = (u >> _U32) * un
            low = m & _U_MASK32
    return np.int64(m >> _U32), state


class SplitMix64:
    """The same stream in pure Python (the reference world's generator)."""

    def __init__(self, state: int):
        self.state = int(state) & MASK64

    def next_u64(self) -> int:
        self.state = (self.state + _GOLDEN) & MASK64
        z = self.state
        z = ((z ^ (z >> 30)) * _MIX1) & MASK64
        z = ((z ^ (z >> 27)) * _MIX2) & MASK64
        return z ^ (z >> 31)

    def bernoulli(self, p: float) -> bool:
        return (self.next_u64() >> 11) * _UNIT < p

    def bounded(self, n: int) -> int:
        m = (self.next_u64() >> 32) * n
        low = m & MASK32
        if low < n:
            threshold = ((1 << 32) - n) % n
            while low < threshold:
                m = (self.next_u64() >> 32) * n
                low = m & MASK32
        return m >> 32


__all__ = ["SplitMix64", "bernoulli", "bounded", "next_u64", "seed_state"]
