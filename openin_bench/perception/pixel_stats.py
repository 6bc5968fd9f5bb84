"""Per-instance pixel statistics of an instance map, compiled (``openin_bench.jit``): the detector's hot loops.

An instance map holds per pixel an index (0 .. n-1) or -1 for background. Each function reads
the map once or twice, where the numpy forms they replace (``np.bincount``, one boolean mask
per instance, ``np.take``) read it once per instance or make temporary copies. Results are
exact: counts and boxes are integers, and a median depth is two order statistics of the
instance's float32 depths, the same values ``np.partition`` picks (selected here by quickselect).
"""

from __future__ import annotations

import numpy as np

from ..jit import compiled


@compiled(inline=True)
def run_end(instance: np.ndarray, y: int, x: int) -> int:
    """The end (exclusive) of the run of ``instance[y, x]``'s value that starts at column x of row y."""
    k, end = instance[y, x], x + 1
    while end < instance.shape[1] and instance[y, end] == k:
        end += 1
    return end


@compiled
def pixel_counts(instance: np.ndarray, n: int) -> np.ndarray:
    """Pixels per index + 1 (int64, length n + 1; [0] the background), as
    ``np.bincount(instance.ravel() + 1, minlength=n + 1)``; a value outside -1 .. n-1 raises.
    Counted a run of equal values at a time (instances cover long runs of a row)."""
    counts = np.zeros(n + 1, np.int64)
    height, width = instance.shape
    for y in range(height):
        x = 0
        while x < width:
            k, end = instance[y, x], run_end(instance, y, x)
            if k < -1 or k >= n:
                raise ValueError("instance value outside -1 .. n-1")
            counts[k + 1] += end - x
            x = end
    return counts


@compiled
def boxes_and_middle_depths(instance: np.ndarray, depth: np.ndarray, counts: np.ndarray, index: np.ndarray):
    """Per index in ``index`` (each with ``counts[k + 1]`` > 0 pixels): its box (x0, y0, x1, y1),
    x1 / y1 exclusive, and the two middle order statistics of its pixels' depths (low, high:
    positions (c - 1) // 2 and c // 2 of c sorted depths). ``counts`` must be the map's pixel
    counts per index + 1 (``pixel_counts``); a mismatch raises. The map is read a run of equal values at a time."""
    n = len(counts) - 1
    height, width = instance.shape
    slot = np.empty(n, np.int64)
    slot[:] = -1
    start = np.zeros(len(index) + 1, np.int64)
    box = np.empty((len(index), 4), np.int64)
    for s in range(len(index)):
        slot[index[s]] = s
        start[s + 1] = start[s] + counts[index[s] + 1]
        box[s, 0], box[s, 1], box[s, 2], box[s, 3] = width, height, 0, 0
    values = np.empty(start[-1], depth.dtype)  # each chosen instance's depths, grouped by slot
    fill = start[:-1].copy()
    for y in range(height):
        x = 0
        while x < width:
            k, end = instance[y, x], run_end(instance, y, x)
            if k >= 0 and k < n and slot[k] >= 0:
                s = slot[k]
                if fill[s] + end - x > start[s + 1]:
                    raise ValueError("counts do not match the instance map")
                values[fill[s] : fill[s] + end - x] = depth[y, x:end]
                fill[s] += end - x
                box[s, 0], box[s, 1] = min(box[s, 0], x), min(box[s, 1], y)
                box[s, 2], box[s, 3] = max(box[s, 2], end), max(box[s, 3], y + 1)
            x = end
    low, high = np.empty(len(index), depth.dtype), np.empty(len(index), depth.dtype)
    for s in range(len(index)):
        size = start[s + 1] - start[s]
        if fill[s] != start[s + 1] or size == 0:
            raise ValueError("counts do not match the instance map")
        group = values[start[s] : start[s + 1]]
        upper = size // 2
        high[s] = _select(group, upper)
        low[s] = high[s]
        if size % 2 == 0:  # after _select every value left of ``upper`` is <= it: the largest is the lower middle
            low[s] = group[0]
            for i in range(1, upper):
                low[s] = max(low[s], group[i])
    return box, low, high


@compiled
def _select(values: np.ndarray, k: int):
    """The k-th smallest of ``values`` (Hoare's quickselect, in place): afterwards no value left
    of position k is larger than it. Comparisons only, so the value is exact."""
    lo, hi = 0, len(values) - 1
    while lo < hi:
        pivot = values[(lo + hi) // 2]
        i, j = lo, hi
        while i <= j:
            while values[i] < pivot:
                i += 1
            while values[j] > pivot:
                j -= 1
            if i <= j:
                values[i], values[j] = values[j], values[i]
                i += 1
                j -= 1
        if k <= j:
            hi = j
        elif k >= i:
            lo = i
        else:  # between j and i every value equals the pivot
            break
    return values[k]


@compiled
def relabel(instance: np.ndarray, lut: np.ndarray) -> np.ndarray:
    """``np.take(lut, instance)``: -1 reads the last entry; a value outside -1 .. len(lut) - 2 raises.
    Written a run of equal values at a time."""
    height, width = instance.shape
    out = np.empty((height, width), lut.dtype)
    top = len(lut) - 1
    for y in range(height):
        x = 0
        while x < width:
            k, end = instance[y, x], run_end(instance, y, x)
            if k < -1 or k >= top:
                raise ValueError("instance value outside the lookup")
            out[y, x:end] = lut[k]
            x = end
    return out
