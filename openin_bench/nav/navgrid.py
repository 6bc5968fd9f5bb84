"""Ground-truth navigation grid: occupancy, robot-radius inflation, geodesics, collision.

Owned here: the one geodesic used by the harness for goal regions, distance-to-goal, SPL's
shortest path and the oracle. It is **8-connected Dijkstra on the navigable 5 cm cells**
(edge cost ``res`` for axis moves, ``res * sqrt(2)`` for diagonals; a diagonal move needs both
adjacent axis cells navigable, so paths never cut a wall corner). It is not fast marching:
it overestimates the Euclidean length by up to ~8 % on off-axis straight lines at grid scale
and by 2-4 % against fast marching on room-scale paths. This choice is fixed (a change moves
every SPL and must bump the env version).

Layout: arrays are indexed ``[iy, ix]`` (row = y); cell ``(iy, ix)`` has its centre at
``((ix + 0.5) * res, (iy + 0.5) * res)`` in world metres. Everything outside the grid is blocked.
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from openin_bench.types import Pose2D, Rect, Scene

# (dy, dx, cost in cells) of the 8 moves
_STEPS = tuple(
    (dy, dx, math.hypot(dy, dx)) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx
)


def _rect_cells(rect: Rect, res: float, shape: tuple[int, int]) -> tuple[slice, slice]:
    """Row/column slices of every cell that overlaps the open rectangle."""
    x0, y0, x1, y1 = rect
    eps = 1e-9
    ix0, ix1 = math.floor(x0 / res + eps), math.ceil(x1 / res - eps)
    iy0, iy1 = math.floor(y0 / res + eps), math.ceil(y1 / res - eps)
    clip = lambda v, n: min(max(v, 0), n)  # noqa: E731
    return slice(clip(iy0, shape[0]), clip(iy1, shape[0])), slice(clip(ix0, shape[1]), clip(ix1, shape[1]))


class NavGrid:
    """Occupancy raster of one scene plus the navigable mask after robot-radius inflation."""

    def __init__(self, free: np.ndarray, resolution: float, robot_radius: float, walls: np.ndarray | None = None):
        self.free = np.asarray(free, dtype=bool)
        # cells a goal region cannot see through (walls); furniture does not hide a target on it
        self.walls = np.zeros_like(self.free) if walls is None else np.asarray(walls, dtype=bool)
        self.resolution = float(resolution)
        self.robot_radius = float(robot_radius)
        # distance (cell centres) from each free cell to the nearest blocked cell; the grid border counts as blocked
        clearance = ndimage.distance_transform_edt(np.pad(self.free, 1))[1:-1, 1:-1]
        self.navigable = self.free & (clearance * self.resolution > self.robot_radius)
        self._graph = self._build_graph()

    @classmethod
    def from_masks(cls, free_mask: np.ndarray, resolution: float = 0.05, robot_radius: float = 0.18) -> NavGrid:
        return cls(free_mask, resolution, robot_radius)

    @classmethod
    def from_scene(cls, scene: Scene, resolution: float = 0.05, robot_radius: float = 0.18) -> NavGrid:
        """Rooms are free floor; walls and furniture footprints block (small objects stand on furniture)."""
        width = math.ceil(scene.extent[0] / resolution - 1e-6)
        height = math.ceil(scene.extent[1] / resolution - 1e-6)
        xs = (np.arange(width) + 0.5) * resolution
        ys = (np.arange(height) + 0.5) * resolution
        free = np.zeros((height, width), dtype=bool)
        for room in scene.rooms:
            x0, y0, x1, y1 = room.bounds
            free |= ((ys >= y0) & (ys <= y1))[:, None] & ((xs >= x0) & (xs <= x1))[None, :]
        walls = np.zeros_like(free)
        for wall in scene.walls:
            walls[_rect_cells(wall.bounds, resolution, free.shape)] = True
        free &= ~walls
        for f in scene.furniture:
            free[_rect_cells(f.footprint, resolution, free.shape)] = False
        return cls(free, resolution, robot_radius, walls)

    @property
    def shape(self) -> tuple[int, int]:
        return self.navigable.shape

    # ---- coordinates -------------------------------------------------------------------------

    def world_to_cell(self, x: float, y: float) -> tuple[int, int]:
        """(iy, ix) of the cell containing (x, y); may lie outside the grid."""
        return math.floor(y / self.resolution), math.floor(x / self.resolution)

    def cell_to_world(self, iy: int, ix: int) -> tuple[float, float]:
        return (ix + 0.5) * self.resolution, (iy + 0.5) * self.resolution

    def is_navigable(self, x: float, y: float) -> bool:
        iy, ix = self.world_to_cell(x, y)
        h, w = self.shape
        return 0 <= iy < h and 0 <= ix < w and bool(self.navigable[iy, ix])

    @cached_property
    def _nearest_index(self) -> np.ndarray:
        if not self.navigable.any():
            raise ValueError("grid has no navigable cell")
        return ndimage.distance_transform_edt(~self.navigable, return_distances=False, return_indices=True)

    def _nearest_cell(self, x: float, y: float) -> tuple[int, int]:
        """The cell of (x, y) if navigable, else the nearest navigable cell."""
        h, w = self.shape
        iy, ix = self.world_to_cell(x, y)
        iy, ix = min(max(iy, 0), h - 1), min(max(ix, 0), w - 1)
        if self.navigable[iy, ix]:
            return iy, ix
        near = self._nearest_index[:, iy, ix]
        return int(near[0]), int(near[1])

    def nearest_navigable(self, x: float, y: float) -> tuple[float, float]:
        """(x, y) itself if navigable, else the centre of the nearest navigable cell."""
        if self.is_navigable(x, y):
            return x, y
        return self.cell_to_world(*self._nearest_cell(x, y))

    # ---- geodesics ---------------------------------------------------------------------------

    def _build_graph(self) -> csr_matrix:
        """Undirected 8-connected graph over all cells (blocked cells are isolated nodes)."""
        nav = self.navigable
        h, w = nav.shape
        idx = np.arange(h * w).reshape(h, w)
        block = nav[:-1, :-1] & nav[1:, 1:] & nav[1:, :-1] & nav[:-1, 1:]  # 2x2 all navigable: both diagonals ok
        edges = [
            (nav[:, :-1] & nav[:, 1:], idx[:, :-1], idx[:, 1:], 1.0),
            (nav[:-1, :] & nav[1:, :], idx[:-1, :], idx[1:, :], 1.0),
            (block, idx[:-1, :-1], idx[1:, 1:], math.sqrt(2)),
            (block, idx[:-1, 1:], idx[1:, :-1], math.sqrt(2)),
        ]
        src = np.concatenate([a[m] for m, a, _, _ in edges])
        dst = np.concatenate([b[m] for m, _, b, _ in edges])
        cost = np.concatenate([np.full(int(m.sum()), c * self.resolution) for m, _, _, c in edges])
        return csr_matrix((cost, (src, dst)), shape=(h * w, h * w))

    def distance_field(self, target_mask: np.ndarray) -> np.ndarray:
        """Geodesic metres from every cell to the nearest navigable target cell (inf if unreachable)."""
        targets = np.flatnonzero(np.asarray(target_mask, dtype=bool) & self.navigable)
        if targets.size == 0:
            return np.full(self.shape, np.inf, dtype=np.float32)
        dist = dijkstra(self._graph, directed=False, indices=targets, min_only=True)
        return dist.reshape(self.shape).astype(np.float32)

    def geodesic_distance(self, x: float, y: float, field: np.ndarray) -> float:
        """Field value at (x, y)'s cell, or at the nearest navigable cell if (x, y) is blocked."""
        return float(field[self._nearest_cell(x, y)])

    def shortest_path(self, x: float, y: float, field: np.ndarray) -> list[tuple[float, float]]:
        """Cell-centre waypoints from (x, y)'s (nearest navigable) cell down ``field`` to a target.

        Each step takes the neighbour minimising field + edge cost, i.e. a Dijkstra predecessor,
        so the polyline length equals the field value at the start cell.
        """
        iy, ix = self._nearest_cell(x, y)
        if not np.isfinite(field[iy, ix]):
            raise ValueError(f"no path from ({x:.2f}, {y:.2f}): target unreachable")
        nav, (h, w) = self.navigable, self.shape
        path = [self.cell_to_world(iy, ix)]
        while field[iy, ix] > 0:
            best = (math.inf, iy, ix)
            for dy, dx, cost in _STEPS:
                ny, nx = iy + dy, ix + dx
                if not (0 <= ny < h and 0 <= nx < w and nav[ny, nx]):
                    continue
                if dy and dx and not (nav[iy, nx] and nav[ny, ix]):
                    continue
                best = min(best, (float(field[ny, nx]) + cost * self.resolution, ny, nx))
            _, iy, ix = best
            path.append(self.cell_to_world(iy, ix))
        return path

    def goal_region(self, footprints: list[Rect], success_distance: float = 1.0) -> np.ndarray:
        """Navigable cells within ``success_distance`` of a footprint rectangle, seeing it past walls.

        A cell counts when its centre is within the distance of the rectangle and the straight
        segment to the rectangle's nearest point crosses no wall cell: a target behind a thin
        wall is not "reached" from the next room.
        """
        h, w = self.shape
        xs = (np.arange(w) + 0.5) * self.resolution
        ys = (np.arange(h) + 0.5) * self.resolution
        region = np.zeros(self.shape, dtype=bool)
        for x0, y0, x1, y1 in footprints:
            dx = np.maximum(np.maximum(x0 - xs, xs - x1), 0.0)
            dy = np.maximum(np.maximum(y0 - ys, ys - y1), 0.0)
            near = (dy[:, None] ** 2 + dx[None, :] ** 2 <= success_distance**2) & self.navigable
            iy, ix = np.nonzero(near)
            visible = self._sees(xs[ix], ys[iy], np.clip(xs[ix], x0, x1), np.clip(ys[iy], y0, y1))
            region[iy[visible], ix[visible]] = True
        return region

    def _sees(self, ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
        """Per segment (a -> b): True if no sample every half cell falls on a wall cell."""
        if ax.size == 0 or not self.walls.any():
            return np.ones(ax.shape, dtype=bool)
        length = np.hypot(bx - ax, by - ay).max()
        t = np.linspace(0.0, 1.0, max(2, int(math.ceil(2 * length / self.resolution)) + 1))
        px = ax[:, None] + (bx - ax)[:, None] * t[None, :]
        py = ay[:, None] + (by - ay)[:, None] * t[None, :]
        h, w = self.shape
        cx = np.clip(np.floor(px / self.resolution).astype(int), 0, w - 1)
        cy = np.clip(np.floor(py / self.resolution).astype(int), 0, h - 1)
        return ~self.walls[cy, cx].any(axis=1)

    # ---- connectivity ------------------------------------------------------------------------

    @cached_property
    def component_labels(self) -> np.ndarray:
        """Component id per cell under the same 8-connectivity as the geodesics; -1 where blocked."""
        _, labels = connected_components(self._graph, directed=False)
        labels = labels.reshape(self.shape)
        return np.where(self.navigable, labels, -1)

    def largest_component(self) -> np.ndarray:
        labels = self.component_labels[self.navigable]
        if labels.size == 0:
            return np.zeros(self.shape, dtype=bool)
        return self.component_labels == np.bincount(labels).argmax()

    def reachable_from(self, mask: np.ndarray) -> np.ndarray:
        """Cells connected to any navigable cell of ``mask``."""
        seeds = np.unique(self.component_labels[np.asarray(mask, dtype=bool) & self.navigable])
        return np.isin(self.component_labels, seeds) & self.navigable

    def unreachable_footprints(
        self, footprints: list[Rect], within: np.ndarray | None = None, success_distance: float = 1.0
    ) -> list[int]:
        """Indices of footprints with no cell of ``within`` (default: the largest component) in reach.

        A scene generator rejects or repairs a home when this is non-empty for its carriers.
        """
        within = self.largest_component() if within is None else within
        return [i for i, fp in enumerate(footprints) if not (self.goal_region([fp], success_distance) & within).any()]

    # ---- motion ------------------------------------------------------------------------------

    def move(self, pose: Pose2D, distance: float) -> tuple[Pose2D, bool]:
        """Move along ``pose.yaw`` in steps <= res/2, stopping at the last navigable sample.

        Returns the new pose and whether the robot stopped short (collided).
        """
        n = math.ceil(abs(distance) / (self.resolution / 2))
        if n == 0:
            return pose, False
        sx, sy = distance / n * math.cos(pose.yaw), distance / n * math.sin(pose.yaw)
        for k in range(1, n + 1):
            if not self.is_navigable(pose.x + k * sx, pose.y + k * sy):
                return Pose2D(pose.x + (k - 1) * sx, pose.y + (k - 1) * sy, pose.yaw), True
        return Pose2D(pose.x + n * sx, pose.y + n * sy, pose.yaw), False
