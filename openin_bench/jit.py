"""``compiled``: the one way the harness's hot loops are compiled with numba.

``numba.njit(cache=True)``: one thread, no fastmath (exact IEEE arithmetic, as numpy's), the
machine code cached on disk beside the source (``__pycache__``), else in ``$NUMBA_CACHE_DIR`` or
the user's cache directory, so a process loads it instead of compiling. Where none of those can
be written (a read-only install run by a user without a home) numba refuses ``cache=True`` at
import; the kernel is then compiled in every process instead (a few seconds), with one warning
per process naming ``NUMBA_CACHE_DIR``.
"""

from __future__ import annotations

import warnings

import numba

_warned = False


def compiled(function_or_signature=None, *, inline: bool = False):
    """Decorator, bare (``@compiled``: compiled at the first call) or with a numba signature
    (``@compiled("void(int64[:])")``: compiled, or loaded from the cache, at import, so that no
    step pays for it). ``@compiled(inline=True)``: a small helper inlined into the kernels that call
    it (numba's ``inline="always"``), so a loop calling it can still be vectorised."""
    options = {"inline": "always"} if inline else {}
    if callable(function_or_signature):
        return _compile(function_or_signature, (), options)
    args = () if function_or_signature is None else (function_or_signature,)
    return lambda function: _compile(function, args, options)


def _compile(function, args: tuple, options: dict):
    global _warned
    try:
        return numba.njit(*args, cache=True, **options)(function)
    except RuntimeError as error:  # "cannot cache function ...: no locator available"
        if "no locator available" not in str(error):
            raise
        if not _warned:
            warnings.warn(
                f"numba kernels compile in every process (no writable cache directory: {error}); "
                "set NUMBA_CACHE_DIR to a writable directory to keep them",
                RuntimeWarning,
                stacklevel=3,
            )
            _warned = True
        return numba.njit(*args, **options)(function)
