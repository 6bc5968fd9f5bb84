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
    cells (a word is nonzero when one of its cells is set). A row's words are OR-ed without an early exit (a
    loop the compiler vectorises); only rows with a cell set are searched for their first and last one."""
    h, w = a.shape
    n, cells = wa.shape[1], w // wa.shape[1]
    r0, r1, c0, c1 = -1, -1, w, -1
    if n == 0:
        return r0, r1, c0, c1
    for y in range(h):
        row_set = wa[y, 0] ^ wa[y, 0]  # zero, in the words' type
        for j in range(n):
            row_set |= wa[y, j] | wb[y, j]
        if not row_set:
            continue
        if r0 < 0:
            r0 = y
        r1 = y
        first, last = 0, n - 1
        while not (wa[y, first] or wb[y, first]):
            first += 1
        while not (wa[y, last] or wb[y, last]):
            last -= 1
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
def _root(parent, i):
    """The root of run ``i`` in the union-find forest ``parent``, halving the path on the way."""
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@compiled
def label_runs(mask, reach):
    """The runs of set cells of each row of ``mask``, in raster order: their row, first column and end (exclusive),
    and each run's component given as the index of the component's first run. Runs of consecutive rows join
    when they overlap (``reach`` 0: 4-connectivity) or touch diagonally too (``reach`` 1: 8-connectivity)."""
    h, w = mask.shape
    cap = h * ((w + 1) // 2)
    row, start, end = np.empty(cap, np.int64), np.empty(cap, np.int64), np.empty(cap, np.int64)
    parent = np.empty(cap, np.int64)
    n, above = 0, 0
    for y in range(h):
        first = n
        x = 0
        while x < w:
            if not mask[y, x]:
                x += 1
                continue
            row[n], start[n], parent[n] = y, x, n
            while x < w and mask[y, x]:
                x += 1
            end[n] = x
            n += 1
        i, j = above, first  # the row above's runs against this row's, both in column order
        while i < first and j < n:
            if start[i] < end[j] + reach and start[j] < end[i] + reach:
                ri, rj = _root(parent, i), _root(parent, j)
                parent[max(ri, rj)] = min(ri, rj)  # the root is always the component's first run
            if end[i] < end[j]:
                i += 1
            else:
                j += 1
        above = first
    for k in range(n):
        parent[k] = _root(parent, k)
    return row[:n], start[:n], end[:n], parent[:n]


@compiled
def clusters(mask, eight):
    """Connected components of ``mask`` (8-connected if ``eight``, else 4-connected), numbered as ``ndimage.label``
    does (in the raster order of each component's first cell): their cells (iy, ix), grouped by component and
    within one in raster order, and the start of each component's run (``n + 1`` offsets, component k at
    ``starts[k]:starts[k + 1]``). From ``label_runs``: a component's first run holds its first cell."""
    row, start, end, first = label_runs(mask, 1 if eight else 0)
    number = np.full(row.shape[0], -1, np.int64)
    n = 0
    for k in range(row.shape[0]):
        if first[k] == k:
            number[k] = n
            n += 1
    starts = np.zeros(n + 1, np.int64)
    for k in range(row.shape[0]):
        starts[number[first[k]] + 1] += end[k] - start[k]
    starts = np.cumsum(starts)
    at = starts[:-1].copy()
    iy, ix = np.empty(starts[n], np.int64), np.empty(starts[n], np.int64)
    for k in range(row.shape[0]):
        c = number[first[k]]
        for x in range(start[k], end[k]):
            iy[at[c]], ix[at[c]] = row[k], x
            at[c] += 1
    return iy, ix, starts


@compiled
def component_of(mask, y, x, dy, dx):
    """The cells of ``mask`` connected to (y, x) under the neighbour offsets (``labels == labels[y, x]``
    of ``ndimage.label``); all False when (y, x) is off the mask."""
    h, w = mask.shape
    out = np.zeros((h, w), np.bool_)
    if mask[y, x]:
        _flood(mask, out, y, x, True, dy, dx, np.empty(h * w, np.int32), np.empty(h * w, np.int32))
    return out


def dilate4(grid, mask, iterations):
    """``ndimage.binary_dilation(grid, structure=4-connected cross, iterations=iterations, mask=mask)``:
    per iteration a cell on ``mask`` becomes set when it or a 4-neighbour is set; others keep their value
    (``_grow4`` once per iteration)."""
    out = np.array(grid, dtype=bool, order="C")
    if iterations <= 0:
        return out
    on = np.ascontiguousarray(mask).view(np.uint8)
    spare = np.empty_like(out)
    for _ in range(iterations):
        _grow4(out.view(np.uint8), on, spare.view(np.uint8))
        out, spare = spare, out
    return out


@compiled
def _grow4(src, mask, out):
    """One step of ``dilate4`` on 0 / 1 bytes: ``out = src | (mask & (a 4-neighbour of src set))``, neighbours
    outside the raster unset. Branch-free over a row's inner columns; a missing row above or below is stood in
    for by the row itself (``src | src = src``)."""
    h, w = src.shape
    for y in range(h):
        up, down = max(y - 1, 0), min(y + 1, h - 1)
        if w == 1:
            out[y, 0] = src[y, 0] | (mask[y, 0] & (src[up, 0] | src[down, 0]))
            continue
        out[y, 0] = src[y, 0] | (mask[y, 0] & (src[up, 0] | src[down, 0] | src[y, 1]))
        for x in range(1, w - 1):
            out[y, x] = src[y, x] | (mask[y, x] & (src[up, x] | src[down, x] | src[y, x - 1] | src[y, x + 1]))
        last = w - 1
        out[y, last] = src[y, last] | (mask[y, last] & (src[up, last] | src[down, last] | src[y, last - 1]))


@compiled
def fill_small_unknown(explored, obstacle, cell_area, min_area, rim_is_open):
    """``explored`` with every 4-connected unknown region (neither explored nor obstacle) of area
    ``count * cell_area < min_area`` filled in; with ``rim_is_open`` the regions touching the raster's
    rim are kept (they continue outside it). The regions are ``label_runs`` of the unknown cells."""
    h, w = explored.shape
    row, start, end, first = label_runs(~explored & ~obstacle, 0)
    count = np.zeros(row.shape[0], np.int64)
    on_rim = np.zeros(row.shape[0], np.bool_)
    for k in range(row.shape[0]):
        count[first[k]] += end[k] - start[k]
        if row[k] == 0 or row[k] == h - 1 or start[k] == 0 or end[k] == w:
            on_rim[first[k]] = True
    out = explored.copy()
    for k in range(row.shape[0]):
        region = first[k]
        if count[region] * cell_area < min_area and not (rim_is_open and on_rim[region]):
            out[row[k], start[k] : end[k]] = True
    return out


def frontier_cells(explored, obstacle):
    """Explored non-obstacle cells with a 4-neighbour (inside the raster) that is unknown."""
    out = np.empty(explored.shape, dtype=bool)
    _frontier_bytes(np.ascontiguousarray(explored).view(np.uint8), np.ascontiguousarray(obstacle).view(np.uint8),
                    out.view(np.uint8))  # fmt: skip
    return out


@compiled
def _frontier_bytes(explored, obstacle, out):
    """``frontier_cells`` on 0 / 1 bytes, branch-free over a row's inner columns. A neighbour outside the raster
    is stood in for by the cell itself: where it matters the cell is explored, so not unknown."""
    h, w = explored.shape
    for y in range(h):
        up, down = max(y - 1, 0), min(y + 1, h - 1)
        for x in range(1, w - 1):
            out[y, x] = _frontier_byte(explored, obstacle, y, x, up, down, x - 1, x + 1)
        for x in range(0, w, max(w - 1, 1)):  # the first and last column
            out[y, x] = _frontier_byte(explored, obstacle, y, x, up, down, max(x - 1, 0), min(x + 1, w - 1))


@compiled(inline=True)
def _frontier_byte(explored, obstacle, y, x, up, down, left, right):
    """1 if cell (y, x) is explored, no obstacle, and one of the cells at (up | down, x), (y, left | right) is
    neither, else 0 (0 / 1 bytes)."""
    known = (
        (explored[up, x] | obstacle[up, x])
        & (explored[down, x] | obstacle[down, x])
        & (explored[y, left] | obstacle[y, left])
        & (explored[y, right] | obstacle[y, right])
    )
    return explored[y, x] & (obstacle[y, x] ^ 1) & (known ^ 1)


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
