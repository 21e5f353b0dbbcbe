"""How the model kernels are compiled (private): the three numba decorators they share.

No fastmath, and ``error_model="numpy"`` (a division by zero gives inf/nan as in numpy, with no
exception checks), so that a kernel does numpy's arithmetic operation for operation. Kernels
compile lazily on first use and are cached on disk (numba's ``__pycache__`` next to each module,
or ``NUMBA_CACHE_DIR``).
"""

from __future__ import annotations

import numba

jit = numba.njit(cache=True, fastmath=False, error_model="numpy")
"""A kernel called from Python (and from other compiled code)."""

jit_inner = numba.njit(cache=True, fastmath=False, error_model="numpy", no_cpython_wrapper=True,
                       no_cfunc_wrapper=True)
"""A helper called only from compiled code: no CPython or cfunc wrapper to build."""

jit_inline = numba.njit(inline="always", fastmath=False, error_model="numpy")
"""A kernel inlined into its compiled caller (numba IR inlining, the same operations).

A call between compiled functions links the callee's module into the caller's, and LLVM then
optimizes the callee a second time there; inlined, it is compiled once, with the caller. The
caller must use ``error_model="numpy"`` (the callee's) so that a division keeps its meaning.
"""
