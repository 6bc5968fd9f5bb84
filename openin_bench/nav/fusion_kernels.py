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

from ..jit import compiled
from .pointcloud import pixel_offsets


@compiled
def floor_index(v):
    """``math.floor`` of a finite float32 or float64 as an int64, by the floor intrinsic in the value's own
    type (exact either way; numba's ``math.floor`` on a float32 costs several times more)."""
    return np.int64(np.floor(v))


@compiled
def column_rays(depth, max_range, up_of_row, ray_scale, mount_height, floor_height, resolution):
    """The 2D ray of each image column with a valid (> 0) depth, ``OccupancyMap._cast_columns``' numpy
    arithmetic: its farthest valid pixel (the first row of the largest depth), that depth capped at
    ``max_range`` (float32); the ray's length is that depth times ``ray_scale`` in float64, less one cell
    unless the column saw beyond ``max_range`` or the pixel lies below ``floor_height``
    (``up_of_row * depth + mount_height``). Returns the columns and their lengths."""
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
    cols, length = np.empty(w, np.int64), np.empty(w, np.float64)
    n = 0
    for u in range(w):
        if not valid[u]:
            continue
        d = depth[row[u], u]
        d = max_range if d > max_range else d
        floor = far[u] or up_of_row[row[u]] * np.float64(d) + mount_height < floor_height
        cols[n], length[n] = u, np.float64(d) * ray_scale[u] - (0.0 if floor else resolution)
        n += 1
    return cols[:n], length[:n]


@compiled
def cast_rays(explored, obstacle, x, y, cos_b, sin_b, length, s, origin_x, origin_y, resolution):
    """March each 2D ray from (x, y) along (cos_b, sin_b) at the sample distances ``s`` (increasing)
    up to its ``length``: every sample's cell inside the map is explored, until the first obstacle
    cell; samples outside the map are skipped. Returns the box (row0, row1, col0, col1, inclusive) of
    the cells it marked (row0 > row1 when none). Along a straight ray the cells' rows and columns are
    monotone, so a ray's marked cells span the box of its first and last one."""
    h, w = explored.shape
    y0, y1, x0, x1 = h, -1, w, -1
    for i in range(length.shape[0]):
        first_y = first_x = last_y = last_x = -1
        for k in range(s.shape[0]):
            if s[k] > length[i]:
                break
            cx = floor_index((x + cos_b[i] * s[k] - origin_x) / resolution)
            cy = floor_index((y + sin_b[i] * s[k] - origin_y) / resolution)
            if cy < 0 or cy >= h or cx < 0 or cx >= w:
                continue
            if obstacle[cy, cx]:
                break
            explored[cy, cx] = True
            if first_y < 0:
                first_y, first_x = cy, cx
            last_y, last_x = cy, cx
        if first_y >= 0:
            y0, y1 = min(y0, first_y, last_y), max(y1, first_y, last_y)
            x0, x1 = min(x0, first_x, last_x), max(x1, first_x, last_x)
    return y0, y1, x0, x1


def pixel_geometry(camera, pose, origin: tuple[float, float], resolution: float, offsets=None) -> tuple:
    """The pixel kernels' ``geometry`` argument for a level (pitch 0) camera at ``pose`` over a map with
    ``origin`` and ``resolution``: the pixel offsets (``pointcloud.pixel_offsets``, or ``offsets``), mount
    height, x, y, yaw cos and sin in float64, the map's origin and cell size in float32."""
    right, up = pixel_offsets(camera) if offsets is None else offsets
    f32 = np.float32
    return (
        right, up, float(camera.mount_height), float(pose.x), float(pose.y), math.cos(pose.yaw), math.sin(pose.yaw),
        f32(origin[0]), f32(origin[1]), f32(resolution),
    )  # fmt: skip


@compiled(inline=True)
def _point_cell(d32, right_of_col, x, y, yaw_cos, yaw_sin, ox, oy, res):
    """The map cell (iy, ix) of a pixel at depth ``d32`` whose column's right offset is ``right_of_col``:
    ``pointcloud.backproject``'s arithmetic at pitch 0 (its forward distance ``cos(0) d - sin(0) up`` is ``d``
    exactly), the point rounded to float32, the cell taken in float32 arithmetic (``OccupancyMap.world_to_cell``
    on float32 points). A pixel's cell thus depends on its column and depth only: the kernels below keep each
    column's last depth and cell, so a pixel at the depth of the one above it (a wall: most pixels of a frame)
    is not computed again."""
    d = np.float64(d32)
    right = right_of_col * d
    px = np.float32(x + yaw_cos * d + yaw_sin * right)
    py = np.float32(y + yaw_sin * d - yaw_cos * right)
    return floor_index((py - oy) / res), floor_index((px - ox) / res)


@compiled
def frame_obstacles(obstacle, depth, stride, max_range, geometry, band_lo, band_hi):
    """Mark obstacle the cells (``_point_cell``) of a frame's every ``stride``-th pixel with a depth in
    (0, ``max_range``] (float32 compares) and a float32 height (backproject's ``sin(0) d + cos(0) up + mount``,
    which is ``up + mount`` exactly) in the band [band_lo, band_hi] that lie inside the map; the cell of a point
    out of the band is not computed. Returns the (iy, ix)
    of the cells newly marked, each once, in the raster order of the first pixel marking it."""
    right_of_col, up_of_row, mount_height, x, y, yaw_cos, yaw_sin, ox, oy, res = geometry
    h, w = obstacle.shape
    memo_depth = np.zeros(depth.shape[1], np.float32)
    memo_y, memo_x = np.zeros(depth.shape[1], np.int64), np.zeros(depth.shape[1], np.int64)
    size = ((depth.shape[0] + stride - 1) // stride) * ((depth.shape[1] + stride - 1) // stride)  # pixels read
    new_y, new_x = np.empty(size, np.int64), np.empty(size, np.int64)
    n = 0
    for v in range(0, depth.shape[0], stride):
        for u in range(0, depth.shape[1], stride):
            d32 = depth[v, u]
            if not (d32 > 0 and d32 <= max_range):
                continue
            height = np.float32(up_of_row[v] * np.float64(d32) + mount_height)
            if not (height >= band_lo and height <= band_hi):
                continue
            if d32 != memo_depth[u]:
                memo_depth[u] = d32
                memo_y[u], memo_x[u] = _point_cell(d32, right_of_col[u], x, y, yaw_cos, yaw_sin, ox, oy, res)
            cy, cx = memo_y[u], memo_x[u]
            if 0 <= cy < h and 0 <= cx < w and not obstacle[cy, cx]:
                obstacle[cy, cx] = True
                new_y[n], new_x[n] = cy, cx
                n += 1
    return new_y[:n].copy(), new_x[:n].copy()


def labelled_cells(labels, slot_of_label, n_slots, shape, depth, stride, max_range, geometry):
    """The cells of a frame's labelled points (``labelled_points``) counted per slot (``slot_cell_counts``)."""
    return slot_cell_counts(*labelled_points(labels, slot_of_label, n_slots, shape, depth, stride, max_range,
                                             geometry), n_slots, shape)  # fmt: skip


@compiled
def labelled_points(labels, slot_of_label, n_slots, shape, depth, stride, max_range, geometry):
    """Every ``stride``-th pixel with a depth in (0, ``max_range``] (float32 compares) whose label l (``labels``,
    -1: none) has a slot ``0 <= slot_of_label[l] < n_slots`` and whose cell (``_point_cell``) lies inside a map
    of ``shape``: their slots, cell rows and cell columns, in raster order. Only a labelled pixel's cell is
    computed (a detection covers a small part of a frame)."""
    right_of_col, _, _, x, y, yaw_cos, yaw_sin, ox, oy, res = geometry
    h, w = shape
    n = ((depth.shape[0] + stride - 1) // stride) * ((depth.shape[1] + stride - 1) // stride)
    slots, ys, xs = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
    m = 0
    for v in range(0, depth.shape[0], stride):
        for u in range(0, depth.shape[1], stride):
            lab = labels[v, u]
            if not (0 <= lab < slot_of_label.shape[0]) or not (0 <= slot_of_label[lab] < n_slots):
                continue
            d32 = depth[v, u]
            if not (d32 > 0 and d32 <= max_range):
                continue
            cy, cx = _point_cell(d32, right_of_col[u], x, y, yaw_cos, yaw_sin, ox, oy, res)
            if 0 <= cy < h and 0 <= cx < w:
                slots[m], ys[m], xs[m] = slot_of_label[lab], cy, cx
                m += 1
    return slots[:m], ys[:m], xs[:m]


@compiled
def slot_cell_counts(slots, ys, xs, n_slots, shape):
    """Points (slot, cell row, cell column; slots in 0 .. n_slots - 1, cells inside a map of ``shape``) counted
    per slot and flat cell index ``iy * shape[1] + ix``: (bounds, cells, hits), slot s's distinct cells ascending
    in ``cells[bounds[s]:bounds[s + 1]]`` and their point counts in ``hits``, i.e. ``np.unique(slot * h * w +
    cell, return_counts=True)`` split by slot. Counted in a grid over each slot's bounding box of cells, read in
    raster order (ascending flat index): no sort."""
    h, w = shape
    m = slots.shape[0]
    y0, y1 = np.full(n_slots, h, np.int64), np.full(n_slots, -1, np.int64)
    x0, x1 = np.full(n_slots, w, np.int64), np.full(n_slots, -1, np.int64)
    for i in range(m):
        s = slots[i]
        y0[s], y1[s] = min(y0[s], ys[i]), max(y1[s], ys[i])
        x0[s], x1[s] = min(x0[s], xs[i]), max(x1[s], xs[i])
    box_w = np.maximum(x1 - x0 + 1, 0)
    start = np.zeros(n_slots + 1, np.int64)  # each slot's box in one count buffer
    for s in range(n_slots):
        start[s + 1] = start[s] + max(y1[s] - y0[s] + 1, 0) * box_w[s]
    count = np.zeros(start[n_slots], np.int64)
    for i in range(m):
        s = slots[i]
        count[start[s] + (ys[i] - y0[s]) * box_w[s] + xs[i] - x0[s]] += 1
    bounds = np.zeros(n_slots + 1, np.int64)
    cells, hits = np.empty(m, np.int64), np.empty(m, np.int64)
    k = 0
    for s in range(n_slots):
        for j in range(start[s], start[s + 1]):
            if count[j] > 0:
                r, c = divmod(j - start[s], box_w[s])
                cells[k], hits[k] = (y0[s] + r) * w + x0[s] + c, count[j]
                k += 1
        bounds[s + 1] = k
    return bounds, cells[:k], hits[:k]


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
