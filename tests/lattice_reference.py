"""The vectorised numpy planner ``lattice.plan_moves`` ran before its compiled kernel (main at
0ec14b3, verbatim but for its name and signature, and for the corner rule ``squeezes`` added since):
the reference the kernel must match plan for plan."""

from __future__ import annotations

import math

import numpy as np

from openin_bench.nav.lattice import EDGE_EPS, HEADINGS


def plan_moves_reference(
    navigable, resolution, start, goal, step=0.25, max_moves=400, corner_rule=True
) -> list[int] | None:
    """Heading indices (k * 30 deg) of the fewest-move path from ``start`` into ``goal``, or None
    (``corner_rule=False``: as it was, squeezing through corners)."""
    h, w = navigable.shape
    angles = np.arange(HEADINGS) * (2 * math.pi / HEADINGS)
    moves = step * np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (12, 2)
    samples = max(1, math.ceil(step / (resolution / 2)))
    t = np.arange(1, samples + 1) / samples

    def cells(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ix = np.floor(xy[..., 0] / resolution).astype(np.int64)
        iy = np.floor(xy[..., 1] / resolution).astype(np.int64)
        inside = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
        return np.clip(iy, 0, h - 1), np.clip(ix, 0, w - 1), inside

    visited = np.zeros((h, w), dtype=bool)
    frontier = np.array([start], dtype=np.float64)
    iy, ix, _ = cells(frontier)
    visited[iy, ix] = True
    layers: list[tuple[np.ndarray, np.ndarray]] = []  # per layer: parent index, heading
    for _ in range(max_moves + 1):
        # robust to float rounding: the executed pose may land a hair across a cell edge
        inside = np.ones(len(frontier), dtype=bool)
        for offset in ((EDGE_EPS, EDGE_EPS), (EDGE_EPS, -EDGE_EPS), (-EDGE_EPS, EDGE_EPS), (-EDGE_EPS, -EDGE_EPS)):
            iy, ix, _ = cells(frontier + np.array(offset))
            inside &= goal[iy, ix]
        reached = np.flatnonzero(inside)
        if reached.size:
            return _backtrack(layers, int(reached[0]))
        if frontier.size == 0:
            return None
        # moves into cells not yet visited, then of those the collision-free ones: the same
        # (parent, heading) pairs, in the same order, as checking every move first
        ey, ex, _ = cells(frontier[:, None, :] + moves[None, :, :])
        parent, heading = np.nonzero(~visited[ey, ex])
        path_pts = frontier[parent][:, None, :] + moves[heading][:, None, :] * t[None, :, None]
        py, px, inside = cells(path_pts)
        free = (inside & navigable[py, px]).all(axis=1)
        if corner_rule:
            sy, sx, _ = cells(frontier[parent])
            free &= ~squeezes(np.column_stack([sy, py]), np.column_stack([sx, px]), navigable).any(axis=1)
        parent, heading = parent[free], heading[free]
        ends = frontier[parent] + moves[heading]
        ey, ex, _ = cells(ends)
        _, first = np.unique(ey * w + ex, return_index=True)
        first.sort()  # keep the first arrival in (parent, heading) order: deterministic
        parent, heading, ends = parent[first], heading[first], ends[first]
        visited[ey[first], ex[first]] = True
        layers.append((parent, heading))
        frontier = ends
    return None


def squeezes(iy: np.ndarray, ix: np.ndarray, passable: np.ndarray) -> np.ndarray:
    """Per step between consecutive cells of each row of (iy, ix): whether it is diagonal and both
    of its side cells are outside the grid or not ``passable`` (a squeeze through a corner)."""
    h, w = passable.shape

    def free(y, x):
        inside = (y >= 0) & (y < h) & (x >= 0) & (x < w)
        return inside & passable[np.clip(y, 0, h - 1), np.clip(x, 0, w - 1)]

    ay, ax, by, bx = iy[:, :-1], ix[:, :-1], iy[:, 1:], ix[:, 1:]
    diagonal = (np.abs(by - ay) == 1) & (np.abs(bx - ax) == 1)
    return diagonal & ~free(ay, bx) & ~free(by, ax)


def _backtrack(layers: list[tuple[np.ndarray, np.ndarray]], index: int) -> list[int]:
    plan = []
    for parent, heading in reversed(layers):
        plan.append(int(heading[index]))
        index = int(parent[index])
    return plan[::-1]
