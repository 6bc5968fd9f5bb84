"""Compiled kernels: ``numba.njit(cache=True)``, or uncached where no cache directory is writable.

numba keeps compiled code beside the source (``__pycache__``), else in ``$NUMBA_CACHE_DIR`` or
the user's cache directory; where none of them can be written (a read-only install run by a
user without a home), ``cache=True`` raises at import. Then the kernel is compiled in every
process instead (a few seconds), with one warning naming ``NUMBA_CACHE_DIR``. No fastmath and
no parallel: exact IEEE arithmetic on one thread, for determinism.
"""

from __future__ import annotations

import warnings

import numba


def njit_cached(function):
    """``function`` compiled by numba in nopython mode, cached on disk where possible."""
    try:
        return numba.njit(cache=True)(function)
    except RuntimeError as error:
        if "no locator available" not in str(error):
            raise
        warnings.warn(
            f"numba cannot cache {function.__qualname__} (no writable cache directory): compiled in every "
            "process; set NUMBA_CACHE_DIR to a writable directory to keep it",
            RuntimeWarning,
            stacklevel=2,
        )
        return numba.njit(function)
