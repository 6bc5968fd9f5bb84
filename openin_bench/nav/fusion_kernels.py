"""Compiled loops that fuse a depth frame into ``OccupancyMap``'s rasters (numba, one thread, no fastmath).

Each kernel does exactly what the numpy expressions it replaces did, operation for operation, so
the rasters are bit-identical (``tests/test_fusion_kernels.py`` pins them against those
expressions): float32 depth compared with float32 thresholds (numpy casts a Python float to the
array's float32), world points rounded to float32 before their cells are taken in float32, ray
samples in float64. Transcendental functions stay in numpy, outside.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import compiled


@compiled
def column_extremes(depth: np.ndarray, max_range: np.float32):
    """Per column: the row of its largest valid (> 0) depth (the first such row; 0 when none), whether
    any pixel is valid, and whether any lies beyond ``max_range`` (float32, as numpy compares)."""
    h, w = depth.shape
    row = np.zeros(w, np.int64)
    best = np.full(w, np.float32(-1.0))
    valid = np.zeros(w, np.bool_)
    far = np.zeros(w, np.bool_)
    for v in range(h):
        for u in range(w):
            d = depth[v, u]
            if d > 0:
                valid[u] = True
                if d > best[u]:
                    best[u] = d
                    row[u] = v
            if d > max_range:
                far[u] = True
    return row, valid, far


@compiled
def cast_rays(explored, obstacle, x, y, cos_b, sin_b, length, s, origin_x, origin_y, resolution) -> None:
    """March each 2D ray from (x, y) along (cos_b, sin_b) at the sample distances ``s`` (increasing)
    up to its ``length``: every sample's cell inside the map is explored, until the first obstacle
    cell; samples outside the map are skipped."""
    h, w = explored.shape
    for i in range(length.shape[0]):
        for k in range(s.shape[0]):
            if s[k] > length[i]:
                break
            cx = math.floor((x + cos_b[i] * s[k] - origin_x) / resolution)
            cy = math.floor((y + sin_b[i] * s[k] - origin_y) / resolution)
            if cy < 0 or cy >= h or cx < 0 or cx >= w:
                continue
            if obstacle[cy, cx]:
                break
            explored[cy, cx] = True


@compiled
def _cell_of_pixel(
    d32, right_u, up_v, pitch_cos, pitch_sin, mount_height, x, y, yaw_cos, yaw_sin, origin_x, origin_y, resolution
):
    """One pixel's world point by ``pointcloud.backproject``'s arithmetic, rounded to float32, and its cell in
    float32 arithmetic (``OccupancyMap.world_to_cell`` on float32 points): (iy, ix, height)."""
    d = np.float64(d32)
    right = right_u * d
    up = up_v * d
    forward_h = pitch_cos * d - pitch_sin * up
    height = np.float32(pitch_sin * d + pitch_cos * up + mount_height)
    px = np.float32(x + yaw_cos * forward_h + yaw_sin * right)
    py = np.float32(y + yaw_sin * forward_h - yaw_cos * right)
    return math.floor((py - origin_y) / resolution), math.floor((px - origin_x) / resolution), height


@compiled
def obstacle_cells(
    depth, obstacle, stride, max_range, right_of_col, up_of_row, pitch_cos, pitch_sin, mount_height,
    x, y, yaw_cos, yaw_sin, band_lo, band_hi, origin_x, origin_y, resolution,
):  # fmt: skip
    """Back-project every ``stride``-th pixel (``pointcloud.backproject``'s arithmetic, rounded to float32),
    keep the points in the height band [band_lo, band_hi] (float32), and mark their cells obstacle.
    Returns the (iy, ix) of the cells that were not obstacle before (a cell hit twice appears twice)."""
    h, w = obstacle.shape
    out_y = np.empty(depth.size, np.int64)
    out_x = np.empty(depth.size, np.int64)
    n = 0
    for v in range(0, depth.shape[0], stride):
        for u in range(0, depth.shape[1], stride):
            d32 = depth[v, u]
            if not (d32 > 0 and d32 <= max_range):
                continue
            cy, cx, height = _cell_of_pixel(
                d32, right_of_col[u], up_of_row[v], pitch_cos, pitch_sin, mount_height, x, y, yaw_cos, yaw_sin,
                origin_x, origin_y, resolution,
            )  # fmt: skip
            if not (height >= band_lo and height <= band_hi):
                continue
            if cy < 0 or cy >= h or cx < 0 or cx >= w:
                continue
            if obstacle[cy, cx]:
                continue
            out_y[n], out_x[n] = cy, cx
            n += 1
    for i in range(n):
        obstacle[out_y[i], out_x[i]] = True
    return out_y[:n], out_x[:n]


@compiled
def labelled_cells(
    depth, labels, slot_of_label, shape, stride, max_range, right_of_col, up_of_row, pitch_cos, pitch_sin,
    mount_height, x, y, yaw_cos, yaw_sin, origin_x, origin_y, resolution,
):  # fmt: skip
    """Back-project every ``stride``-th pixel whose label l (``labels``, -1: none) has a slot
    ``slot_of_label[l] >= 0``, as ``obstacle_cells`` does (no height band); returns, per point whose cell
    lies inside a map of ``shape``, its slot and its flat cell index ``iy * shape[1] + ix``."""
    h, w = shape
    slots = np.empty(depth.size, np.int64)
    cells = np.empty(depth.size, np.int64)
    n = 0
    for v in range(0, depth.shape[0], stride):
        for u in range(0, depth.shape[1], stride):
            lab = labels[v, u]
            if lab < 0 or lab >= slot_of_label.shape[0] or slot_of_label[lab] < 0:
                continue
            d32 = depth[v, u]
            if not (d32 > 0 and d32 <= max_range):
                continue
            cy, cx, _ = _cell_of_pixel(
                d32, right_of_col[u], up_of_row[v], pitch_cos, pitch_sin, mount_height, x, y, yaw_cos, yaw_sin,
                origin_x, origin_y, resolution,
            )  # fmt: skip
            if cy < 0 or cy >= h or cx < 0 or cx >= w:
                continue
            slots[n], cells[n] = slot_of_label[lab], cy * w + cx
            n += 1
    return slots[:n], cells[:n]


@compiled
def stamp(grid, iy, ix, dy, dx, value) -> None:
    """Set ``grid`` to ``value`` at every cell (iy + dy, ix + dx) inside it: a footprint (offsets) around each
    listed cell, i.e. the binary dilation of the listed cells by a symmetric structuring element."""
    h, w = grid.shape
    for i in range(iy.shape[0]):
        for k in range(dy.shape[0]):
            cy, cx = iy[i] + dy[k], ix[i] + dx[k]
            if cy >= 0 and cy < h and cx >= 0 and cx < w:
                grid[cy, cx] = value
