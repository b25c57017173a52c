"""The run's seeded generator, and evaluation seeds derived from (run, generation, index).

Every random choice of a run comes from one ``numpy.random.Generator`` created here and passed
down explicitly; nothing uses the global ``random`` module or numpy's global state. Evaluation
seeds do not consume the run's stream, so results do not depend on how evaluations are spread
over workers.
"""

from __future__ import annotations

import numpy as np


def run_generator(seed: int) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed))))


def evaluation_seed(run_seed: int, generation: int, index: int) -> int:
    """A 63-bit seed for evaluation ``index`` of ``generation``, independent of everything else."""
    seq = np.random.SeedSequence(int(run_seed), spawn_key=(int(generation), int(index)))
    hi, lo = (int(x) for x in seq.generate_state(2, np.uint32))
    return ((hi << 32) | lo) & ((1 << 63) - 1)


def generator_state(rng: np.random.Generator) -> dict:
    """JSON-serialisable state, restored by :func:`restore_generator`."""
    return rng.bit_generator.state


def restore_generator(state: dict) -> np.random.Generator:
    bitgen = np.random.PCG64()
    bitgen.state = state
    return np.random.Generator(bitgen)
