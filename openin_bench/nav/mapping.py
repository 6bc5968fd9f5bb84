"""Agent-side 2D occupancy map built from depth frames and poses only (never the GT NavGrid).

A fixed square window (default 30 m x 30 m of 5 cm cells) centred at the first pose, its origin
snapped to the cell size so agent cells coincide with world-aligned 5 cm cells. Per frame:

- points with height in the obstacle band mark **obstacle** cells (sticky: the scene is static);
- a 2D ray from the camera to every observed point marks the cells it crosses **explored**
  until the first obstacle cell, so space hidden behind furniture (seen over it by rays to the
  wall) stays unexplored. Obstacle cells need not be explored: "unknown" is neither.

Layout as in ``NavGrid``: arrays ``[iy, ix]``, cell ``(iy, ix)`` centred at
``origin + ((ix + 0.5) * res, (iy + 0.5) * res)``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from ..types import CameraConfig, Pose2D
from .fusion_kernels import cast_rays, column_rays, frame_obstacles, pixel_geometry, stamp
from .pointcloud import as_pose, pixel_offsets


class OccupancyMap:
    """Explored / obstacle rasters of one episode, updated frame by frame.

    ``stride`` subsamples the pixels back-projected for obstacles (free space uses every column);
    points beyond ``max_range`` (z-depth) are ignored and rays end there.
    """

    def __init__(
        self,
        camera: CameraConfig,
        start: Pose2D | np.ndarray,
        *,
        size: float = 30.0,
        resolution: float = 0.05,
        robot_radius: float = 0.18,
        obstacle_band: tuple[float, float] = (0.15, 1.7),
        max_range: float = 6.0,
        stride: int = 2,
    ):
        start = as_pose(start)
        self.camera = camera
        self.resolution = float(resolution)
        self.robot_radius = float(robot_radius)
        self.obstacle_band = obstacle_band
        self.max_range = max_range
        self.stride = stride
        n = math.ceil(size / resolution)
        self.origin = (
            math.floor(start.x / resolution - n / 2) * resolution,
            math.floor(start.y / resolution - n / 2) * resolution,
        )
        self.explored = np.zeros((n, n), dtype=bool)
        self.obstacle = np.zeros((n, n), dtype=bool)
        self._cache: dict[bool | str, np.ndarray] = {}  # "clear": obstacle clearance (optimistic); False: navigable
        r = math.ceil(self.robot_radius / self.resolution)
        dy, dx = np.mgrid[-r : r + 1, -r : r + 1]
        disk = np.hypot(dy, dx) * self.resolution <= self.robot_radius
        self._disk_offsets = dy[disk].astype(np.int64), dx[disk].astype(np.int64)  # the footprint's cells
        self._disk_radius = r
        self._right, self._up = pixel_offsets(camera)
        self._ray_scale, self._ray_turn = np.hypot(1.0, self._right), np.arctan(self._right)  # per image column
        self.mark_footprint(start)

    @property
    def shape(self) -> tuple[int, int]:
        return self.explored.shape

    # ---- coordinates -------------------------------------------------------------------------

    def world_to_cell(self, x, y):
        """(iy, ix) of the cell containing world (x, y); works on arrays; may lie outside the map. One point in
        float64 takes the same arithmetic in ``math`` (a step asks for a few dozen of them)."""
        if isinstance(x, float) and isinstance(y, float):
            return (
                np.int64(math.floor((y - self.origin[1]) / self.resolution)),
                np.int64(math.floor((x - self.origin[0]) / self.resolution)),
            )
        ix = np.floor((np.asarray(x) - self.origin[0]) / self.resolution).astype(np.int64)
        iy = np.floor((np.asarray(y) - self.origin[1]) / self.resolution).astype(np.int64)
        return iy, ix

    def cell_to_world(self, iy, ix):
        """World (x, y) of cell centres; works on arrays."""
        return (
            self.origin[0] + (np.asarray(ix) + 0.5) * self.resolution,
            self.origin[1] + (np.asarray(iy) + 0.5) * self.resolution,
        )

    def to_local(self, x: float, y: float) -> tuple[float, float]:
        """Map-frame metres (origin at the map corner), the frame ``lattice.plan_moves`` works in."""
        return x - self.origin[0], y - self.origin[1]

    def inside(self, iy, ix):
        h, w = self.shape
        return (iy >= 0) & (iy < h) & (ix >= 0) & (ix < w)

    # ---- updates -----------------------------------------------------------------------------

    def mark_footprint(self, pose: Pose2D | np.ndarray) -> None:
        """The robot stands here: its footprint disk is explored."""
        pose = as_pose(pose)
        cy, cx = self.world_to_cell(pose.x, pose.y)
        stamp(self.explored, np.array([cy]), np.array([cx]), *self._disk_offsets, True)
        r = self._disk_radius
        self._explored_changed(int(cy) - r, int(cy) + r + 1, int(cx) - r, int(cx) + r + 1)

    def update(self, depth: np.ndarray, pose: Pose2D | np.ndarray) -> None:
        """Fuse one level (pitch 0) depth frame (float32, the camera's shape) taken at ``pose``: the points
        of every ``stride``-th pixel in the obstacle band (``pointcloud.backproject``'s arithmetic) mark
        obstacles, then the columns' rays explore."""
        pose = as_pose(pose)
        if depth.dtype != np.float32 or depth.shape != (self.camera.height, self.camera.width):
            raise ValueError(f"depth must be float32 of the camera's shape, got {depth.dtype} {depth.shape}")
        depth = np.ascontiguousarray(depth)
        lo, hi = (np.float32(v) for v in self.obstacle_band)
        iy, ix = frame_obstacles(
            self.obstacle, depth, self.stride, np.float32(self.max_range), self.geometry(pose), lo, hi
        )
        self._mark_new_obstacles(iy, ix)
        self._cast_columns(depth, pose)
        self.mark_footprint(pose)

    def geometry(self, pose: Pose2D | np.ndarray) -> tuple:
        """``fusion_kernels.pixel_geometry`` of a frame taken at ``pose`` over this map."""
        return pixel_geometry(self.camera, as_pose(pose), self.origin, self.resolution, (self._right, self._up))

    def _add_obstacles(self, iy: np.ndarray, ix: np.ndarray) -> None:
        """Mark obstacle cells (any, inside the map), keeping the cache as ``_mark_new_obstacles`` does."""
        new = ~self.obstacle[iy, ix]
        iy, ix = iy[new], ix[new]
        self.obstacle[iy, ix] = True
        self._mark_new_obstacles(iy, ix)

    def _mark_new_obstacles(self, iy: np.ndarray, ix: np.ndarray) -> None:
        """Cells just marked obstacle (not obstacle before): the cached clearance and navigable mask are
        updated in place around them (a cell stops being clear when a new obstacle lies within
        ``robot_radius``: the same cells the distance transform of ``navigable`` would drop)."""
        if iy.size == 0:
            return
        for mask in self._cache.values():
            stamp(mask, iy, ix, *self._disk_offsets, False)

    def copy(self) -> OccupancyMap:
        """An independent copy (same camera and parameters, own rasters and cache)."""
        new = object.__new__(OccupancyMap)
        new.__dict__.update(self.__dict__)
        new.explored, new.obstacle = self.explored.copy(), self.obstacle.copy()
        new._cache = {k: v.copy() for k, v in self._cache.items()}
        return new

    def _cast_columns(self, depth: np.ndarray, pose: Pose2D) -> None:
        """One 2D ray per image column to its farthest point, explored until the first obstacle cell.

        At pitch 0 a column's pixels lie in one vertical plane through the camera, so this single
        ray covers the rays of all its pixels. Ending on the floor or beyond ``max_range`` the ray
        explores its end; ending on anything else it stops one cell short.
        """
        cols, length = column_rays(
            depth, np.float32(self.max_range), self._up, self._ray_scale, float(self.camera.mount_height),
            float(self.obstacle_band[0]), self.resolution,
        )  # fmt: skip
        if cols.size == 0:
            return
        bearing = pose.yaw - self._ray_turn[cols]
        s = np.arange(0.0, length.max() + self.resolution / 2, self.resolution / 2)
        y0, y1, x0, x1 = cast_rays(
            self.explored, self.obstacle, pose.x, pose.y, np.cos(bearing), np.sin(bearing), length, s,
            self.origin[0], self.origin[1], self.resolution,
        )  # fmt: skip
        self._explored_changed(y0, y1 + 1, x0, x1 + 1)

    def _explored_changed(self, y0: int, y1: int, x0: int, x1: int) -> None:
        """Explored cells changed inside rows [y0, y1) x columns [x0, x1): the cached navigable mask is
        redone there (the clearance does not depend on them)."""
        nav = self._cache.get(False)
        if nav is not None:
            box = slice(max(y0, 0), max(y1, 0)), slice(max(x0, 0), max(x1, 0))
            np.logical_and(self._cache["clear"][box], self.explored[box], out=nav[box])

    def mark_obstacle(self, x: float, y: float) -> None:
        """An obstacle known other than by sight (a bump where a forward move stopped short)."""
        iy, ix = self.world_to_cell(x, y)
        if self.inside(iy, ix):
            self._add_obstacles(np.array([iy]), np.array([ix]))

    # ---- queries -----------------------------------------------------------------------------

    @property
    def free(self) -> np.ndarray:
        """Explored cells that are not obstacles."""
        return self.explored & ~self.obstacle

    def navigable(self, optimistic: bool = False) -> np.ndarray:
        """Cells farther than ``robot_radius`` from every obstacle: explored free ones, or (optimistic)
        every such cell, unexplored included. Computed once, then kept up to date in place by every update:
        the map's own live array, which every later update changes: copy it to keep a snapshot, and never write
        into it (numba kernels with fixed signatures take it, so it is not flagged read-only)."""
        if "clear" not in self._cache:
            clear = np.ones(self.shape, dtype=bool)
            rows, cols = np.flatnonzero(self.obstacle.any(axis=1)), np.flatnonzero(self.obstacle.any(axis=0))
            if rows.size:  # the distance transform only where an obstacle can be within reach
                pad = math.ceil(self.robot_radius / self.resolution) + 1
                box = (
                    slice(max(rows[0] - pad, 0), rows[-1] + pad + 1),
                    slice(max(cols[0] - pad, 0), cols[-1] + pad + 1),
                )
                clear[box] = ndimage.distance_transform_edt(~self.obstacle[box]) * self.resolution > self.robot_radius
            self._cache["clear"] = clear
        if optimistic:
            return self._cache["clear"]
        if False not in self._cache:
            self._cache[False] = self._cache["clear"] & self.explored
        return self._cache[False]

    def is_navigable(self, x: float, y: float, optimistic: bool = False) -> bool:
        iy, ix = self.world_to_cell(x, y)
        return bool(self.inside(iy, ix)) and bool(self.navigable(optimistic)[iy, ix])
