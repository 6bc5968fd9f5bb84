"""``compiled``: the one way the agent-side kernels are compiled with numba.

``numba.njit(cache=True)``: one thread, no fastmath (exact IEEE arithmetic, as numpy's), the machine
code cached on disk next to the source (``__pycache__``), else in ``NUMBA_CACHE_DIR`` or the user's
cache directory, so a process loads it instead of compiling. Numba refuses ``cache=True`` when none
of those is writable (a read-only install); the kernel is then compiled in every process instead.
"""

from __future__ import annotations

import numba


def compiled(func):
    """``func`` compiled by ``numba.njit``, cached on disk when a cache directory is writable."""
    try:
        return numba.njit(cache=True)(func)
    except RuntimeError:  # "cannot cache function ...: no locator available": nowhere writable
        return numba.njit(func)
