"""Compiled loops of the OpenFMNav-like agent's semantic map (numba, one thread, no fastmath).

Integer work only; each does what the dict or numpy code it replaced did (``tests/test_ofm_kernels.py``
pins them against it).
"""

from __future__ import annotations

import numpy as np

from ..jit import compiled


@compiled
def add_cells(ascending, position, cells, counts, n, new_cells, new_hits):
    """Add one detection hitting the distinct ascending flat cells ``new_cells`` (``new_hits`` times each) to a
    channel of ``n`` mapped cells: ``cells[:n]`` and ``counts[:n]`` in first-hit order, ``ascending[:n]`` the same
    cells ascending with their positions in that order (``position[:n]``); every buffer has room for ``n +
    len(new_cells)``. A mapped cell gains the hits, a new one is appended (in the given order) and merged
    into the ascending index. Returns the new n and each new cell's position."""
    k = new_cells.shape[0]
    at = np.empty(k, np.int64)
    fresh, i = 0, 0
    for j in range(k):
        if j > 0 and new_cells[j] <= new_cells[j - 1]:
            raise ValueError("a detection's cells must be distinct and ascending")
        while i < n and ascending[i] < new_cells[j]:
            i += 1
        if i < n and ascending[i] == new_cells[j]:
            at[j] = position[i]
            counts[position[i]] += new_hits[j]
        else:
            at[j] = n + fresh
            cells[n + fresh], counts[n + fresh] = new_cells[j], new_hits[j]
            fresh += 1
    i, j, out = n - 1, k - 1, n + fresh - 1  # merge the new cells in from the back
    while out > i:
        if at[j] < n:  # mapped before: already in the index
            j -= 1
        elif i >= 0 and ascending[i] > new_cells[j]:
            ascending[out], position[out] = ascending[i], position[i]
            i -= 1
            out -= 1
        else:
            ascending[out], position[out] = new_cells[j], at[j]
            j -= 1
            out -= 1
    return n + fresh, at


@compiled
def close_square(grid, r):
    """``ndimage.binary_closing(grid, structure=np.ones((3, 3)), iterations=r)``: ``r`` 3 x 3 dilations are one
    dilation by the (2r + 1)-cell square (every cell it reaches inside the grid is reached by steps inside
    it), ``r`` erosions with the border off one erosion by that square with the outside off; each square is a
    pass along rows, then one along columns."""
    h, w = grid.shape
    rows, grown = np.zeros((h, w), np.bool_), np.zeros((h, w), np.bool_)
    for y in range(h):  # dilation: any within r along the row, then along the column
        for x in range(w):
            if grid[y, x]:
                for c in range(max(x - r, 0), min(x + r + 1, w)):
                    rows[y, c] = True
    for x in range(w):
        for y in range(h):
            if rows[y, x]:
                for k in range(max(y - r, 0), min(y + r + 1, h)):
                    grown[k, x] = True
    for y in range(h):  # erosion: all within r along the row, then along the column (outside: off)
        run = 0
        for x in range(w):
            run = run + 1 if grown[y, x] else 0
            rows[y, x] = False
            if x >= 2 * r and run > 2 * r:
                rows[y, x - r] = True
    out = np.zeros((h, w), np.bool_)
    for x in range(w):
        run = 0
        for y in range(h):
            run = run + 1 if rows[y, x] else 0
            if y >= 2 * r and run > 2 * r:
                out[y - r, x] = True
    return out
