"""Per-instance pixel statistics of an instance map, compiled (``openin_bench.jit``): the detector's hot loops.

An instance map holds per pixel an index (0 .. n-1) or -1 for background. ``row_runs`` reads
it once, into its runs of equal values (a rendered view has a few hundred); the statistics are
computed from the runs, where the numpy forms they replace (``np.bincount``, one boolean mask
per instance, ``np.take``) read the map once per instance or make temporary copies. Results are
exact: counts and boxes are integers, and a median depth is two order statistics of the
instance's float32 depths, the same values ``np.partition`` picks (selected here by quickselect).
"""

from __future__ import annotations

import numpy as np

from ..jit import compiled


@compiled
def row_runs(image: np.ndarray) -> np.ndarray:
    """The runs of equal values of a 2-D map, row by row: (m, 4) int32 rows (y, x0, x1, value), x1
    exclusive. A row's run ends come from a byte mask of value changes (a loop the compiler
    vectorises) read eight bytes at a time: most words of a rendered map's row hold no change."""
    height, width = image.shape
    if width == 0:
        return np.empty((0, 4), np.int32)
    words = (width + 7) // 8
    change = np.zeros(8 * words, np.uint8)  # change[x]: a run ends at column x; bytes past the row stay 0
    change_words = change.view(np.uint64)
    runs = np.empty((height * width, 4), np.int32)
    m = 0
    for y in range(height):
        row = image[y]
        for x in range(width - 1):
            change[x] = row[x] != row[x + 1]
        change[width - 1] = 1
        start = 0
        for j in range(words):
            if change_words[j] != 0:
                for x in range(8 * j, 8 * j + 8):
                    if change[x]:
                        runs[m, 0], runs[m, 1], runs[m, 2], runs[m, 3] = y, start, x + 1, row[x]
                        m += 1
                        start = x + 1
    return runs[:m].copy()


@compiled
def pixel_counts(runs: np.ndarray, n: int) -> np.ndarray:
    """Pixels per index + 1 (int64, length n + 1; [0] the background) of an instance map's
    ``row_runs``, as ``np.bincount(instance.ravel() + 1, minlength=n + 1)``; a value outside
    -1 .. n-1 raises."""
    counts = np.zeros(n + 1, np.int64)
    for r in range(runs.shape[0]):
        k = runs[r, 3]
        if k < -1 or k >= n:
            raise ValueError("instance value outside -1 .. n-1")
        counts[k + 1] += runs[r, 2] - runs[r, 1]
    return counts


@compiled
def boxes_and_middle_depths(runs: np.ndarray, depth: np.ndarray, counts: np.ndarray, index: np.ndarray):
    """Per index in ``index`` (each with ``counts[k + 1]`` > 0 pixels): its box (x0, y0, x1, y1),
    x1 / y1 exclusive, and the two middle order statistics of its pixels' depths (low, high:
    positions (c - 1) // 2 and c // 2 of c sorted depths), from the instance map's ``row_runs``.
    ``counts`` must be the map's pixel counts per index + 1 (``pixel_counts``); a mismatch raises."""
    n = len(counts) - 1
    height, width = depth.shape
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
    for r in range(runs.shape[0]):
        y, x, end, k = runs[r, 0], runs[r, 1], runs[r, 2], runs[r, 3]
        if k >= 0 and k < n and slot[k] >= 0:
            s = slot[k]
            if fill[s] + end - x > start[s + 1]:
                raise ValueError("counts do not match the instance map")
            values[fill[s] : fill[s] + end - x] = depth[y, x:end]
            fill[s] += end - x
            box[s, 0], box[s, 1] = min(box[s, 0], x), min(box[s, 1], y)
            box[s, 2], box[s, 3] = max(box[s, 2], end), max(box[s, 3], y + 1)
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
def relabel(runs: np.ndarray, lut: np.ndarray, height: int, width: int) -> np.ndarray:
    """``np.take(lut, instance)`` of the (height, width) instance map with these ``row_runs``: -1
    reads the last entry; a value outside -1 .. len(lut) - 2 raises. Written a run at a time."""
    out = np.empty((height, width), lut.dtype)
    top = len(lut) - 1
    for r in range(runs.shape[0]):
        k = runs[r, 3]
        if k < -1 or k >= top:
            raise ValueError("instance value outside the lookup")
        out[runs[r, 0], runs[r, 1] : runs[r, 2]] = lut[k]
    return out
