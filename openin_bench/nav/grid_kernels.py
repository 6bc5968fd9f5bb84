"""Compiled loops over boolean rasters for the frontier and reachability queries (numba, one thread).

Each returns what the scipy.ndimage call it replaces returns (``tests/test_grid_kernels.py`` pins
them against it): labels number components in the raster order of their first cell, as
``ndimage.label`` does; dilations treat cells outside the raster as background (``border_value=0``).
"""

from __future__ import annotations

import numpy as np

from ..jit import compiled

_EIGHT_DY = np.array([-1, -1, -1, 0, 0, 1, 1, 1])
_EIGHT_DX = np.array([-1, 0, 1, -1, 1, -1, 0, 1])
_FOUR_DY = np.array([-1, 0, 0, 1])
_FOUR_DX = np.array([0, -1, 1, 0])


def neighbour_offsets(eight: bool) -> tuple[np.ndarray, np.ndarray]:
    """(dy, dx) of the 8 or 4 neighbours of a cell."""
    return (_EIGHT_DY, _EIGHT_DX) if eight else (_FOUR_DY, _FOUR_DX)


def bounding_box(a: np.ndarray, b: np.ndarray) -> tuple[int, int, int, int]:
    """(row0, row1, col0, col1), inclusive, of the cells set in ``a`` or ``b`` (same shape); row0 = -1 when
    none. Rows are scanned eight cells to a 64-bit word when they can be (C-contiguous, width a multiple of 8)."""
    if a.flags.c_contiguous and b.flags.c_contiguous and a.shape[1] % 8 == 0:
        return _word_bounding_box(a, b, a.view(np.uint64), b.view(np.uint64))
    return _word_bounding_box(a, b, np.ascontiguousarray(a), np.ascontiguousarray(b))


@compiled
def _word_bounding_box(a, b, wa, wb):
    """``bounding_box`` with ``wa``, ``wb`` the rows of ``a``, ``b`` in words of ``a.shape[1] // wa.shape[1]``
    cells (a word is nonzero when one of its cells is set)."""
    h, w = a.shape
    n, cells = wa.shape[1], w // wa.shape[1]
    r0, r1, c0, c1 = -1, -1, w, -1
    for y in range(h):
        first = -1
        for j in range(n):
            if wa[y, j] or wb[y, j]:
                first = j
                break
        if first < 0:
            continue
        if r0 < 0:
            r0 = y
        r1 = y
        last = first
        for j in range(n - 1, first - 1, -1):
            if wa[y, j] or wb[y, j]:
                last = j
                break
        for x in range(first * cells, first * cells + cells):
            if a[y, x] or b[y, x]:
                c0 = min(c0, x)
                break
        for x in range(last * cells + cells - 1, last * cells - 1, -1):
            if a[y, x] or b[y, x]:
                c1 = max(c1, x)
                break
    return r0, r1, c0, c1


@compiled
def _flood(mask, out, y, x, value, dy, dx, queue_y, queue_x):
    """Set ``out`` to ``value`` over the cells of ``mask`` connected to (y, x) (on the mask, ``out`` still 0
    there) under the neighbour offsets, breadth first; ``queue_y``, ``queue_x``: scratch space of the raster's
    size, left holding the component's cells. Returns their number."""
    h, w = mask.shape
    out[y, x] = value
    queue_y[0], queue_x[0] = y, x
    head, tail = 0, 1
    while head < tail:
        cy, cx = queue_y[head], queue_x[head]
        head += 1
        for k in range(dy.shape[0]):
            ny, nx = cy + dy[k], cx + dx[k]
            if ny >= 0 and ny < h and nx >= 0 and nx < w and mask[ny, nx] and not out[ny, nx]:
                out[ny, nx] = value
                queue_y[tail], queue_x[tail] = ny, nx
                tail += 1
    return tail


@compiled
def clusters(mask, dy, dx):
    """Connected components of ``mask`` under the neighbour offsets, numbered as ``ndimage.label`` does (in the
    raster order of each component's first cell): their cells (iy, ix), grouped by component and within one in
    raster order, and the start of each component's run (``n + 1`` offsets, component k at
    ``starts[k]:starts[k + 1]``)."""
    h, w = mask.shape
    seen = np.zeros((h, w), np.bool_)
    iy, ix = np.empty(h * w, np.int32), np.empty(h * w, np.int32)
    starts = np.zeros(h * w + 1, np.int64)
    n, total = 0, 0
    for y in range(h):
        for x in range(w):
            if mask[y, x] and not seen[y, x]:
                size = _flood(mask, seen, y, x, True, dy, dx, iy[total:], ix[total:])
                flat = np.sort(iy[total : total + size].astype(np.int64) * w + ix[total : total + size])
                iy[total : total + size], ix[total : total + size] = flat // w, flat % w
                total += size
                n += 1
                starts[n] = total
    return iy[:total].astype(np.int64), ix[:total].astype(np.int64), starts[: n + 1].copy()


@compiled
def component_of(mask, y, x, dy, dx):
    """The cells of ``mask`` connected to (y, x) under the neighbour offsets (``labels == labels[y, x]``
    of ``ndimage.label``); all False when (y, x) is off the mask."""
    h, w = mask.shape
    out = np.zeros((h, w), np.bool_)
    if mask[y, x]:
        _flood(mask, out, y, x, True, dy, dx, np.empty(h * w, np.int32), np.empty(h * w, np.int32))
    return out


@compiled
def dilate4(grid, mask, iterations):
    """``ndimage.binary_dilation(grid, structure=4-connected cross, iterations=iterations, mask=mask)``:
    per iteration a cell on ``mask`` becomes set when it or a 4-neighbour is set; others keep their value.
    Breadth first: one scan finds the cells the first iteration sets, each later one looks only at the
    neighbours of the cells the one before set."""
    h, w = grid.shape
    out = grid.copy()
    if iterations <= 0:
        return out
    ly, lx = np.empty(h * w, np.int32), np.empty(h * w, np.int32)
    n = 0
    for y in range(h):  # ``out`` is ``grid`` until the scan ends (a contiguous copy: faster to read)
        for x in range(w):
            if out[y, x] or not mask[y, x]:
                continue
            if (
                (y > 0 and out[y - 1, x])
                or (y < h - 1 and out[y + 1, x])
                or (x > 0 and out[y, x - 1])
                or (x < w - 1 and out[y, x + 1])
            ):
                ly[n], lx[n] = y, x
                n += 1
    for i in range(n):
        out[ly[i], lx[i]] = True
    start = 0
    for _ in range(iterations - 1):
        end = n
        for i in range(start, end):
            for k in range(4):
                ny, nx = ly[i] + _FOUR_DY[k], lx[i] + _FOUR_DX[k]
                if ny >= 0 and ny < h and nx >= 0 and nx < w and mask[ny, nx] and not out[ny, nx]:
                    out[ny, nx] = True
                    ly[n], lx[n] = ny, nx
                    n += 1
        start = end
    return out


@compiled
def fill_small_unknown(explored, obstacle, cell_area, min_area, rim_is_open):
    """``explored`` with every 4-connected unknown region (neither explored nor obstacle) of area
    ``count * cell_area < min_area`` filled in; with ``rim_is_open`` the regions touching the raster's
    rim are kept (they continue outside it). One raster scan: each unknown cell not yet seen starts a
    flood of its region, whose cells (kept in visiting order) are filled when the region is small."""
    h, w = explored.shape
    out = explored.copy()
    todo = ~explored & ~obstacle  # unknown cells not yet flooded
    queue_y, queue_x = np.empty(h * w, np.int32), np.empty(h * w, np.int32)
    for y in range(h):
        for x in range(w):
            if not todo[y, x]:
                continue
            todo[y, x] = False
            queue_y[0], queue_x[0] = y, x
            head, tail, on_rim = 0, 1, False
            while head < tail:
                cy, cx = queue_y[head], queue_x[head]
                head += 1
                if cy == 0 or cy == h - 1 or cx == 0 or cx == w - 1:
                    on_rim = True
                if cy > 0 and todo[cy - 1, cx]:
                    todo[cy - 1, cx] = False
                    queue_y[tail], queue_x[tail] = cy - 1, cx
                    tail += 1
                if cx > 0 and todo[cy, cx - 1]:
                    todo[cy, cx - 1] = False
                    queue_y[tail], queue_x[tail] = cy, cx - 1
                    tail += 1
                if cx < w - 1 and todo[cy, cx + 1]:
                    todo[cy, cx + 1] = False
                    queue_y[tail], queue_x[tail] = cy, cx + 1
                    tail += 1
                if cy < h - 1 and todo[cy + 1, cx]:
                    todo[cy + 1, cx] = False
                    queue_y[tail], queue_x[tail] = cy + 1, cx
                    tail += 1
            if tail * cell_area < min_area and not (rim_is_open and on_rim):
                for i in range(tail):
                    out[queue_y[i], queue_x[i]] = True
    return out


@compiled
def frontier_cells(explored, obstacle):
    """Explored non-obstacle cells with a 4-neighbour (inside the raster) that is unknown."""
    h, w = explored.shape
    out = np.zeros((h, w), np.bool_)
    for y in range(h):
        for x in range(w):
            if not explored[y, x] or obstacle[y, x]:
                continue
            if (
                (y > 0 and not explored[y - 1, x] and not obstacle[y - 1, x])
                or (y < h - 1 and not explored[y + 1, x] and not obstacle[y + 1, x])
                or (x > 0 and not explored[y, x - 1] and not obstacle[y, x - 1])
                or (x < w - 1 and not explored[y, x + 1] and not obstacle[y, x + 1])
            ):
                out[y, x] = True
    return out


@compiled
def disk_max(grid, y, x, disk):
    """Max of ``grid`` over the cells of ``disk`` (a (2k+1, 2k+1) mask) centred at (y, x), inside the grid,
    and 0 (``max(initial=0.0)``); NaN if one of them is NaN."""
    h, w = grid.shape
    k = disk.shape[0] // 2
    best = np.zeros(1, grid.dtype)[0]
    for cy in range(max(y - k, 0), min(y + k + 1, h)):
        for cx in range(max(x - k, 0), min(x + k + 1, w)):
            if disk[cy - y + k, cx - x + k]:
                v = grid[cy, cx]
                if v != v:
                    return v
                if v > best:
                    best = v
    return best
