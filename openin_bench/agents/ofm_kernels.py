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
