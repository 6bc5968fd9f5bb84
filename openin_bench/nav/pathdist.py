"""Path distances on an agent's ``OccupancyMap``: one Dijkstra from the robot, read anywhere.

The OpenIN policy weighs candidates by their path distance d (Eq. candidate_priority) and
picks view points by path length. One solve per decision serves both: an 8-connected Dijkstra
(``scipy.sparse.csgraph``) over the map's optimistic navigable cells (unknown counts as
free, as the ``PathFollower`` plans), pooled into ``coarse`` x ``coarse`` blocks (a block is
navigable when any of its cells is) and cropped to the box around what was seen and the robot.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from scipy import ndimage

from ..jit import compiled
from .mapping import OccupancyMap

_MOVES = tuple((dy, dx, math.hypot(dy, dx)) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) > (0, 0))
_MOVE_DY, _MOVE_DX = (np.array([m[k] for m in _MOVES], np.int64) for k in (0, 1))


def grid_distances(
    passable: np.ndarray, start: tuple[int, int], cell: float = 1.0, limit: float = np.inf
) -> np.ndarray:
    """Dijkstra distances from ``start`` over the 8-connected ``passable`` cells (a move joins two
    passable cells; a diagonal costs sqrt(2) cells), in units of ``cell``; inf where unreachable
    or beyond ``limit``. Each distance is the least ``d(neighbour) + move cost`` in float64, the one
    value any label-setting order gives, so this equals scipy's ``csgraph.dijkstra`` on the same grid
    (``tests/test_grid_kernels.py`` pins it)."""
    costs = np.array([m[2] * cell for m in _MOVES])
    start, none = (int(start[0]), int(start[1])), np.zeros((0, 2), np.int64)
    return _grid_dijkstra(np.ascontiguousarray(passable), *start, costs, float(limit), none, 1.0, np.inf)[0]


def distances_at(
    passable: np.ndarray, start: tuple[int, int], cells: np.ndarray, scale: float, bound: float, limit: float = np.inf
) -> np.ndarray:
    """``grid_distances(passable, start, 1.0, limit)`` at the (k, 2) ``cells`` (iy, ix), inf where that
    distance d has ``d * scale >= bound``: the search stops once every listed cell is settled or the next
    distance reaches the bound (a label-setting search settles cells in order of distance, each at its
    final value)."""
    costs = np.array([m[2] for m in _MOVES])
    cells = np.ascontiguousarray(cells, np.int64).reshape(-1, 2)
    start = (int(start[0]), int(start[1]))
    return _grid_dijkstra(np.ascontiguousarray(passable), *start, costs, float(limit), cells, scale, bound)[1]


@compiled
def _grid_dijkstra(passable, sy, sx, move_costs, limit, cells, scale, bound):
    """``grid_distances`` with a binary heap (stale entries skipped); ``move_costs`` per ``_MOVES`` entry, each
    move taken both ways. Returns the distances and their values at ``cells`` (``distances_at``); with cells
    listed, the search ends once all are settled or the next distance d has ``d * scale >= bound`` (the
    distances of cells not settled then are not final)."""
    h, w = passable.shape
    dist = np.full((h, w), np.inf)
    done = np.zeros((h, w), np.bool_)
    listed = cells.shape[0] > 0
    wanted = np.zeros((h, w) if listed else (1, 1), np.int64)  # listed cells not settled yet, with multiplicity
    left = 0
    for k in range(cells.shape[0]):
        if 0 <= cells[k, 0] < h and 0 <= cells[k, 1] < w:
            wanted[cells[k, 0], cells[k, 1]] += 1
            left += 1
    at = np.full(cells.shape[0], np.inf)
    dist[sy, sx] = 0.0
    heap = [(0.0, sy * w + sx)]
    while heap and (not listed or left > 0):
        d, node = heapq.heappop(heap)
        y, x = node // w, node % w
        if done[y, x]:
            continue
        if listed and d * scale >= bound:
            break
        done[y, x] = True
        if listed:
            left -= wanted[y, x]
        if not passable[y, x]:
            continue
        for m in range(4):
            for sign in (1, -1):
                ny, nx = y + sign * _MOVE_DY[m], x + sign * _MOVE_DX[m]
                if 0 <= ny < h and 0 <= nx < w and passable[ny, nx] and not done[ny, nx]:
                    nd = d + move_costs[m]
                    if nd < dist[ny, nx] and nd <= limit:
                        dist[ny, nx] = nd
                        heapq.heappush(heap, (nd, ny * w + nx))
    for k in range(cells.shape[0]):
        y, x = cells[k, 0], cells[k, 1]
        if 0 <= y < h and 0 <= x < w and done[y, x]:
            at[k] = dist[y, x]
    return dist, at


class DistanceField:
    """Path metres from the robot to every navigable block; ``inf`` where it cannot go."""

    def __init__(self, occupancy: OccupancyMap, robot_xy: tuple[float, float], coarse: int = 2, margin_m: float = 1.0):
        self.map = occupancy
        self.coarse = int(coarse)
        self.cell = occupancy.resolution * self.coarse
        seen = occupancy.explored | occupancy.obstacle
        rows, cols = np.flatnonzero(seen.any(axis=1)), np.flatnonzero(seen.any(axis=0))
        ry, rx = occupancy.world_to_cell(*robot_xy)
        pad = math.ceil(margin_m / occupancy.resolution)
        h, w = occupancy.shape
        y0 = max(min(rows[0], ry) - pad, 0) // self.coarse * self.coarse
        x0 = max(min(cols[0], rx) - pad, 0) // self.coarse * self.coarse
        y1, x1 = min(max(rows[-1], ry) + pad + 1, h), min(max(cols[-1], rx) + pad + 1, w)
        self.offset = (y0, x0)
        nav = occupancy.navigable(optimistic=True)[y0:y1, x0:x1]
        bh, bw = -(-nav.shape[0] // self.coarse), -(-nav.shape[1] // self.coarse)
        padded = np.zeros((bh * self.coarse, bw * self.coarse), bool)
        padded[: nav.shape[0], : nav.shape[1]] = nav
        self.navigable = padded.reshape(bh, self.coarse, bw, self.coarse).any(axis=(1, 3))
        start = self._block(*robot_xy)
        if not (0 <= start[0] < bh and 0 <= start[1] < bw and self.navigable[start]):
            start = self._nearest_navigable(start)
        self.distance = self._solve(start)

    def _block(self, x: float, y: float) -> tuple[int, int]:
        iy, ix = self.map.world_to_cell(x, y)
        return (int(iy) - self.offset[0]) // self.coarse, (int(ix) - self.offset[1]) // self.coarse

    def _nearest_navigable(self, block: tuple[int, int]) -> tuple[int, int] | None:
        if not self.navigable.any():
            return None
        by = min(max(block[0], 0), self.navigable.shape[0] - 1)
        bx = min(max(block[1], 0), self.navigable.shape[1] - 1)
        iy, ix = ndimage.distance_transform_edt(~self.navigable, return_distances=False, return_indices=True)[:, by, bx]
        return int(iy), int(ix)

    def _solve(self, start: tuple[int, int] | None) -> np.ndarray:
        if start is None:
            return np.full(self.navigable.shape, np.inf)
        return grid_distances(self.navigable, start, self.cell)

    def world_of_blocks(self, by: np.ndarray, bx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World (x, y) of block centres."""
        iy = self.offset[0] + by * self.coarse + (self.coarse - 1) / 2
        ix = self.offset[1] + bx * self.coarse + (self.coarse - 1) / 2
        return self.map.cell_to_world(iy, ix)

    def at(self, x: float, y: float, snap_m: float = 0.6) -> float:
        """Path metres to the navigable block nearest (x, y) within ``snap_m``, plus that gap; inf if none."""
        k = math.ceil(snap_m / self.cell)
        by, bx = self._block(x, y)
        y0, y1 = max(by - k, 0), min(by + k + 1, self.navigable.shape[0])
        x0, x1 = max(bx - k, 0), min(bx + k + 1, self.navigable.shape[1])
        if y0 >= y1 or x0 >= x1:
            return math.inf
        gy, gx = np.mgrid[y0:y1, x0:x1]
        wx, wy = self.world_of_blocks(gy, gx)
        gap = np.hypot(wx - x, wy - y)
        total = np.where(gap <= snap_m, self.distance[y0:y1, x0:x1] + gap, np.inf)
        return float(total.min())

    def best_within(
        self, distance_to_target: np.ndarray, lo: float, hi: float, extra_cost: np.ndarray | float = 0.0
    ) -> tuple[float, float] | None:
        """The reachable block with the least path length plus ``extra_cost`` (an array over the
        blocks, or 0) among those whose ``distance_to_target`` lies in [lo, hi]; its world centre, or None."""
        ok = np.isfinite(self.distance) & (distance_to_target >= lo) & (distance_to_target <= hi)
        if not ok.any():
            return None
        flat = np.where(ok, self.distance + extra_cost, np.inf)
        by, bx = np.unravel_index(int(np.argmin(flat)), flat.shape)
        x, y = self.world_of_blocks(np.array(by), np.array(bx))
        return float(x), float(y)

    def block_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """World (x, y) of every block's centre (arrays shaped like ``navigable``)."""
        by, bx = np.mgrid[0 : self.navigable.shape[0], 0 : self.navigable.shape[1]]
        return self.world_of_blocks(by, bx)

    def view_point(
        self, box_min: tuple[float, ...], box_max: tuple[float, ...], lo: float, hi: float, centre_weight: float = 0.0
    ) -> tuple[float, float] | None:
        """The reachable point whose x-y distance to the box (min, max corners) is in [lo, hi],
        nearest by path length plus ``centre_weight`` times its distance to the box centre."""
        x, y = self.block_centres()
        dx = np.maximum.reduce([box_min[0] - x, np.zeros_like(x), x - box_max[0]])
        dy = np.maximum.reduce([box_min[1] - y, np.zeros_like(y), y - box_max[1]])
        centre = np.hypot(x - 0.5 * (box_min[0] + box_max[0]), y - 0.5 * (box_min[1] + box_max[1]))
        return self.best_within(np.hypot(dx, dy), lo, hi, centre_weight * centre if centre_weight else 0.0)
