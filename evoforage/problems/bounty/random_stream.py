"""The run's dynamics generator: xoshiro256** on a ``uint64[4]`` state array.

The compiled engine draws every random number of a run's dynamics (turn orders, random
choices, respawn delays and locations, traps) from this generator, whose whole state is one
array owned by the run (a numpy ``Generator`` argument would cost ~18 us per call of the
compiled loop, which returns to Python for every decision of a scored policy).
:class:`PyXoshiro` is the same generator in plain Python, for the reference stepper: the two
give the same stream bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import inline


_U5 = np.uint64(5)
_U9 = np.uint64(9)
_U7 = np.uint64(7)
_U17 = np.uint64(17)
_U45 = np.uint64(45)
_U11 = np.uint64(11)
_U64 = np.uint64(64)
INV53 = 1.0 / 9007199254740992.0  # 2**-53


def rng_state(seed_sequence: np.random.SeedSequence) -> np.ndarray:
    """A xoshiro256** state seeded from a SeedSequence (never all zero)."""
    st = seed_sequence.generate_state(4, np.uint64)
    if not st.any():
        st[0] = np.uint64(0x9E3779B97F4A7C15)
    return st


@inline
def _rotl(x, k):
    return (x << k) | (x >> (_U64 - k))


@inline
def next_u64(st):
    s0 = st[0]
    s1 = st[1]
    s2 = st[2]
    s3 = st[3]
    result = _rotl(s1 * _U5, _U7) * _U9
    t = s1 << _U17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, _U45)
    st[0] = s0
    st[1] = s1
    st[2] = s2
    st[3] = s3
    return result


@inline
def uniform(st):
    """Uniform double in [0, 1): the top 53 bits of one draw."""
    return np.float64(next_u64(st) >> _U11) * INV53


@inline
def normal(st):
    """Standard normal (Box-Muller; one value per call, redrawing ``u1 = 0``)."""
    u1 = uniform(st)
    while u1 <= 0.0:
        u1 = uniform(st)
    u2 = uniform(st)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


_MASK = (1 << 64) - 1


class PyXoshiro:
    """xoshiro256** in plain Python over the same state array (mutated in place)."""

    def __init__(self, state: np.ndarray):
        self.state = state

    def next_u64(self) -> int:
        s0, s1, s2, s3 = (int(x) for x in self.state)
        result = (_rotl_py((s1 * 5) & _MASK, 7) * 9) & _MASK
        t = (s1 << 17) & _MASK
        s2 ^= s0
        s3 ^= s1
        s1 ^= s2
        s0 ^= s3
        s2 ^= t
        s3 = _rotl_py(s3, 45)
        self.state[:] = np.array([s0, s1, s2, s3], dtype=np.uint64)
        return result

    def uniform(self) -> float:
        return float(self.next_u64() >> 11) * INV53

    def normal(self) -> float:
        u1 = self.uniform()
        while u1 <= 0.0:
            u1 = self.uniform()
        u2 = self.uniform()
        return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def _rotl_py(x: int, k: int) -> int:
    return ((x << k) | (x >> (64 - k))) & _MASK
