"""The two numba decorators of the bounty engine.

``kernel`` compiles an entry point called from Python; ``inline`` a helper, inlined into its
callers at numba IR level.  Inlining is not an optimisation of taste here: a named tuple of
arrays passed to a call is flattened into all its arrays' fields (well over a hundred scalars
for the agent state), which costs more than the work of most helpers.  Neither uses NRT
reference counting: nothing in the engine allocates, and with it every array taken out of a
named tuple would be incref'd and decref'd (atomic operations) on each use.  Both are cached
on disk.
"""

from __future__ import annotations

import numba as nb

kernel = nb.njit(cache=True, nogil=True, _nrt=False)
inline = nb.njit(cache=True, nogil=True, _nrt=False, inline="always")
