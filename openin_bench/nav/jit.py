"""``compiled``: numba's ``njit`` with its on-disk cache where one is writable, in memory where not.

numba caches next to the source (``__pycache__``), else in ``NUMBA_CACHE_DIR`` or the user's
cache directory; with none of them writable (a read-only install run without a home) it refuses
``cache=True`` at import. Then each process compiles its kernels once instead, at first call.
No ``fastmath``, no ``parallel``: IEEE arithmetic on one thread, the same numbers everywhere.
"""

from __future__ import annotations

import warnings

import numba

_warned = False


def compiled(signature: str | None = None):
    """Decorator: ``numba.njit(signature, cache=True)``, or uncached with one warning per process.

    With a ``signature`` the kernel is compiled (or loaded from the cache) at import, so that no
    ``act()`` pays for it; without one at its first call (helpers that only kernels call)."""

    def decorate(function):
        global _warned
        args = () if signature is None else (signature,)
        try:
            return numba.njit(*args, cache=True)(function)
        except RuntimeError as error:  # "cannot cache function ...: no locator available"
            if not _warned:
                warnings.warn(f"numba kernels compile in every process: {error}", RuntimeWarning, stacklevel=2)
                _warned = True
            return numba.njit(*args)(function)

    return decorate
