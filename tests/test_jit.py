"""``jit.compiled``: cached where numba can cache, compiled in memory (with a warning) where not."""

from __future__ import annotations

import warnings

import numba
import pytest

from openin_bench import jit


def test_a_function_numba_cannot_cache_still_compiles(monkeypatch):
    namespace: dict = {}
    exec("def twice(x):\n    return 2.0 * x\n", namespace)  # no source file: no cache locator
    with pytest.raises(RuntimeError, match="no locator"):
        numba.njit(cache=True)(namespace["twice"])
    monkeypatch.setattr(jit, "_warned", False)
    with pytest.warns(RuntimeWarning, match="compile in every process"):
        kernel = jit.compiled()(namespace["twice"])
    assert kernel(1.5) == 3.0 and kernel.signatures  # it ran compiled
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        jit.compiled("float64(float64)")(namespace["twice"])  # one warning per process
