"""The cells within a distance of a set of cells, without a distance transform.

``approach_point`` asked ``distance_transform_edt(~cells) * resolution <= max_distance``. scipy's
transform is exact: each cell's distance is ``sqrt(k)`` in float64 of the integer k, the least squared
cell distance to a set cell, and ``sqrt`` and the product are correctly rounded, so non-decreasing
in k: the test holds exactly for k <= K, the largest k it holds for (``squared_reach``). A cell
passes iff some set cell lies within squared distance K, i.e. in a row dy away, within
``isqrt(K - dy^2)`` columns: the union of those row intervals (``disk_cover``) is the same set.
``tests/test_disk_cover.py`` pins both against the transform.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..jit import compiled


@lru_cache(maxsize=64)
def squared_reach(max_distance: float, resolution: float) -> int:
    """The largest integer k with ``sqrt(k) * resolution <= max_distance`` in float64 (-1 if none)."""
    top = (math.floor(max_distance / resolution) + 2) ** 2
    ok = np.sqrt(np.arange(top + 1, dtype=np.float64)) * resolution <= max_distance
    return int(np.flatnonzero(ok)[-1]) if ok[0] else -1


@lru_cache(maxsize=64)
def disk_half_widths(k: int) -> np.ndarray:
    """``isqrt(k - dy^2)`` for dy = 0 .. isqrt(k): how far along a row dy away a cell within squared distance
    ``k`` reaches (read-only: it is shared)."""
    half = np.array([math.isqrt(k - dy * dy) for dy in range(math.isqrt(k) + 1)], np.int64)
    half.setflags(write=False)
    return half


@compiled
def disk_cover(h, w, iy, ix, half):
    """Bool (h, w) grid of the cells (y, x) with some listed cell (iy, ix) at |y - iy| = dy <= len(half) - 1
    and |x - ix| <= half[dy]: per row, interval ends counted and summed along it."""
    ends = np.zeros((h, w + 1), np.int32)
    r = half.shape[0] - 1
    for i in range(iy.shape[0]):
        for y in range(max(iy[i] - r, 0), min(iy[i] + r + 1, h)):
            reach = half[abs(y - iy[i])]
            lo, hi = max(ix[i] - reach, 0), min(ix[i] + reach + 1, w)
            if lo < hi:
                ends[y, lo] += 1
                ends[y, hi] -= 1
    out = np.zeros((h, w), np.bool_)
    for y in range(h):
        run = 0
        for x in range(w):
            run += ends[y, x]
            out[y, x] = run > 0
    return out
