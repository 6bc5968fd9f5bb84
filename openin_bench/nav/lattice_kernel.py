"""The compiled breadth-first search behind ``lattice.plan_moves``.

One loop over positions in BFS order, parents before children and headings 0..11 within a
parent, each position's cell marked visited the moment a move first reaches it: the same
positions, in the same order, as expanding a whole layer at once and keeping the first arrival
per cell. The search ends at the first position found in the goal (no earlier layer had one,
and its layer's order puts it first). Only +, -, *, / and floor run here (the move vectors and
sample fractions come in from numpy), so every coordinate and cell is the one the vectorised
search computed.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import compiled

_NO_ROBOT = -(1 << 20)  # a robot cell far off any grid: no cell is passable for being near it


@compiled()
def _cell(x: float, y: float, resolution: float, h: int, w: int) -> tuple[int, int, bool]:
    """(iy, ix) of the cell holding (x, y), clipped into the grid, and whether it was inside."""
    ix = math.floor(x / resolution)
    iy = math.floor(y / resolution)
    inside = 0 <= ix < w and 0 <= iy < h
    return min(max(iy, 0), h - 1), min(max(ix, 0), w - 1), inside


@compiled()
def _in_goal(x: float, y: float, goal: np.ndarray, resolution: float, eps: float) -> bool:
    """Whether (x, y) nudged by ``eps`` towards each of the four corners lies in the goal each time."""
    h, w = goal.shape
    for ox, oy in ((eps, eps), (eps, -eps), (-eps, eps), (-eps, -eps)):
        iy, ix, _ = _cell(x + ox, y + oy, resolution, h, w)
        if not goal[iy, ix]:
            return False
    return True


@compiled()
def _passable(iy: int, ix: int, navigable: np.ndarray, obstacle: np.ndarray, robot_iy: int, robot_ix: int) -> bool:
    """A cell of the grid a plan may cross: navigable, or not an obstacle within 2 cells of the robot's."""
    near = (iy - robot_iy) ** 2 + (ix - robot_ix) ** 2 <= 4 and not obstacle[iy, ix]
    return navigable[iy, ix] or near


@compiled()
def _squeezes(
    ay: int, ax: int, by: int, bx: int, navigable: np.ndarray, obstacle: np.ndarray, robot_iy: int, robot_ix: int
) -> bool:
    """Whether the step from cell (ay, ax) to the diagonal cell (by, bx) passes between two cells that
    are not ``_passable`` and meet at a corner: a gap of zero width, which the 8-connected field
    forbids too. Side cells outside the grid count as blocked."""
    if abs(by - ay) != 1 or abs(bx - ax) != 1:
        return False
    h, w = navigable.shape
    side_a = 0 <= ay < h and 0 <= bx < w and _passable(ay, bx, navigable, obstacle, robot_iy, robot_ix)
    side_b = 0 <= by < h and 0 <= ax < w and _passable(by, ax, navigable, obstacle, robot_iy, robot_ix)
    return not (side_a or side_b)


@compiled()
def corner_squeeze(ay: int, ax: int, by: int, bx: int, navigable: np.ndarray) -> bool:
    """``_squeezes`` on ``navigable`` alone: the one corner rule of ``NavGrid.move`` and the planner."""
    return _squeezes(ay, ax, by, bx, navigable, navigable, _NO_ROBOT, _NO_ROBOT)


@compiled("int64(float64, float64, float64, float64, int64, boolean[:, ::1], float64)")
def free_steps(x: float, y: float, sx: float, sy: float, n: int, navigable: np.ndarray, resolution: float) -> int:
    """How many of the samples (x, y) + k (sx, sy), k = 1..n, ``NavGrid.move`` passes: each inside the
    grid on a navigable cell and the step to it from the previous one (from (x, y) for the first) not
    squeezing through a corner; cells ``floor(coordinate / resolution)``, as ``NavGrid.world_to_cell``."""
    h, w = navigable.shape
    by, bx = math.floor(y / resolution), math.floor(x / resolution)
    for k in range(1, n + 1):
        cy, cx = math.floor((y + k * sy) / resolution), math.floor((x + k * sx) / resolution)
        if not (0 <= cy < h and 0 <= cx < w and navigable[cy, cx]) or corner_squeeze(by, bx, cy, cx, navigable):
            return k - 1
        by, bx = cy, cx
    return n


@compiled()
def _move_is_free(
    x: float, y: float, mx: float, my: float, t: np.ndarray, navigable: np.ndarray, resolution: float
) -> bool:
    """Whether every sample (x, y) + (mx, my) * t lies inside the grid on a navigable cell, and no step
    between consecutive samples (from the start on) squeezes through a corner (tested from the move's
    end back: a blocked move is mostly blocked at its end, and the answer is the same in any order)."""
    h, w = navigable.shape
    ly, lx = -1, -1  # the cell of the later sample, once there is one
    for j in range(t.shape[0] - 1, -1, -1):
        iy, ix, inside = _cell(x + mx * t[j], y + my * t[j], resolution, h, w)
        if not (inside and navigable[iy, ix]):
            return False
        if ly >= 0 and corner_squeeze(iy, ix, ly, lx, navigable):
            return False
        ly, lx = iy, ix
    sy, sx, _ = _cell(x, y, resolution, h, w)
    return not corner_squeeze(sy, sx, ly, lx, navigable)


@compiled()
def _backtrack(parent: np.ndarray, heading: np.ndarray, index: int, length: int) -> np.ndarray:
    plan = np.empty(length, np.int64)
    for n in range(length - 1, -1, -1):
        plan[n] = heading[index]
        index = parent[index]
    return plan


@compiled(
    "Tuple((boolean, int64[::1]))(boolean[:, ::1], boolean[:, ::1], float64, float64, float64,"
    " float64[:, ::1], float64[::1], float64, int64)"
)
def fewest_moves(
    navigable: np.ndarray,
    goal: np.ndarray,
    resolution: float,
    start_x: float,
    start_y: float,
    moves: np.ndarray,
    t: np.ndarray,
    eps: float,
    max_moves: int,
) -> tuple[bool, np.ndarray]:
    """(found, heading indices) of the fewest-move path from the start into ``goal``.

    ``moves`` (k, 2) are the move vectors, ``t`` the fractions of a move at which it is
    collision-checked, ``eps`` the nudge of the goal test (see ``_in_goal``).
    """
    h, w = navigable.shape
    size = h * w + 1  # one position per cell at most, and the start
    xs, ys = np.empty(size), np.empty(size)
    parent, heading = np.empty(size, np.int64), np.empty(size, np.int64)
    visited = np.zeros((h, w), np.bool_)
    xs[0], ys[0], parent[0], heading[0] = start_x, start_y, -1, -1
    iy, ix, _ = _cell(start_x, start_y, resolution, h, w)
    visited[iy, ix] = True
    if _in_goal(start_x, start_y, goal, resolution, eps):
        return True, np.empty(0, np.int64)
    lo, hi = 0, 1  # the current layer: positions lo..hi-1
    for layer in range(max_moves):
        end = hi
        for i in range(lo, hi):
            for k in range(moves.shape[0]):
                ex, ey = xs[i] + moves[k, 0], ys[i] + moves[k, 1]
                cy, cx, _ = _cell(ex, ey, resolution, h, w)
                if visited[cy, cx] or not _move_is_free(
                    xs[i], ys[i], moves[k, 0], moves[k, 1], t, navigable, resolution
                ):
                    continue
                visited[cy, cx] = True
                xs[end], ys[end], parent[end], heading[end] = ex, ey, i, k
                if _in_goal(ex, ey, goal, resolution, eps):  # the first of its layer in the goal: done
                    return True, _backtrack(parent, heading, end, layer + 1)
                end += 1
        if end == hi:
            break
        lo, hi = hi, end
    return False, np.empty(0, np.int64)


@compiled(
    "boolean(float64, float64, int64[::1], float64[:, ::1], float64[::1], float64, float64, float64,"
    " boolean[:, ::1], boolean[:, ::1], int64, int64)"
)
def plan_is_clear(
    at_x: float,
    at_y: float,
    plan: np.ndarray,
    moves: np.ndarray,
    t: np.ndarray,
    origin_x: float,
    origin_y: float,
    resolution: float,
    navigable: np.ndarray,
    obstacle: np.ndarray,
    robot_iy: int,
    robot_ix: int,
) -> bool:
    """Whether every sample of the moves ``plan`` (heading indices into ``moves``) from (at_x, at_y)
    lies in the map on a ``_passable`` cell (navigable, or a non-obstacle cell within 2 cells of the
    robot's) and no step between samples, the first from (at_x, at_y), squeezes through a corner.

    The arithmetic of the vectorised check: move ends are ``at`` plus the running sum of the
    moves, samples ``start + (end - start) * t``, cells ``floor((x - origin) / resolution)``.
    """
    h, w = navigable.shape
    sum_x, sum_y = 0.0, 0.0
    start_x, start_y = at_x, at_y
    py = math.floor((at_y - origin_y) / resolution)
    px = math.floor((at_x - origin_x) / resolution)
    for k in plan:
        sum_x, sum_y = sum_x + moves[k, 0], sum_y + moves[k, 1]
        end_x, end_y = at_x + sum_x, at_y + sum_y
        for j in range(t.shape[0]):
            ix = math.floor((start_x + (end_x - start_x) * t[j] - origin_x) / resolution)
            iy = math.floor((start_y + (end_y - start_y) * t[j] - origin_y) / resolution)
            if not (0 <= iy < h and 0 <= ix < w) or not _passable(iy, ix, navigable, obstacle, robot_iy, robot_ix):
                return False
            if _squeezes(py, px, iy, ix, navigable, obstacle, robot_iy, robot_ix):
                return False
            py, px = iy, ix
        start_x, start_y = end_x, end_y
    return True
