"""The numba decorators of the compiled kernels (:mod:`rom._kernels`, :mod:`rom._rig_kernel`
and the pieces they share: :mod:`rom._dynamics`, :mod:`rom._dopri`, :mod:`rom._gas`).

``kernel`` and ``kernel_inline`` compile with the on-disk cache and without numba's
reference-counting runtime (NRT). The right-hand sides, event functions and step loops pass a
dozen arrays, views and tuples of arrays through every call; with the runtime on, each costs
an atomic increment and decrement of its reference count (a ``lock``-prefixed instruction),
and those took a quarter of the time of a revolution (measured with perf, docs/pipeline.md
"Speed of the compiled core"). Without it the shared helpers cost what hand-written code costs.

A function compiled this way must not allocate, copy or return arrays (nothing would own
them). The few that do (``integrate_revolution`` and ``integrate``, which allocate the work
arrays and the outputs before their step loop, and ``rom._dopri.workspace``) keep
``njit(cache=True)``. The arithmetic is the same either way: results are bit for bit those
of the reference-counted build (tests/rom pins).

``_nrt`` is numba's own flag (numba compiles its allocation-free helpers with it). Should a
numba release drop it, importing the kernels fails at once (numba rejects unknown options);
it cannot quietly change results.

Importing this module first waits for a compile process a run may have started
(:mod:`rom._compile`), so that the kernels are loaded from the cache it wrote.
"""

from __future__ import annotations

from rom import _compile

_compile.wait()   # a run compiling the kernels in a second process: load what it wrote

from numba import njit, types  # noqa: E402

F8, I8 = types.float64, types.int64
A1, A2, A3 = (types.Array(types.float64, ndim, "C") for ndim in (1, 2, 3))

kernel = njit(cache=True, _nrt=False, no_cfunc_wrapper=True)
kernel_inline = njit(cache=True, inline="always", _nrt=False)


def kernel_typed(*arg_types):
    """``kernel`` compiled for the one signature ``arg_types`` (at import, or loaded from the
    cache then)."""
    return njit(arg_types, cache=True, _nrt=False, no_cfunc_wrapper=True)
