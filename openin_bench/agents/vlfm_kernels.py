"""Compiled loops of the VLFM-like agent's value map (numba, one thread, no fastmath).

They do what ``vlfm.py``'s numpy expressions did, operation for operation and in the same float
types (``tests/test_vlfm_kernels.py`` pins them): the cells of the view cone in float32, the
confidence-weighted fusion in float64. Transcendental functions stay in numpy, outside.
"""

from __future__ import annotations


import numpy as np

from ..jit import compiled


@compiled
def remainder32(a, b):
    """``np.remainder`` of float32 ``a`` by float32 ``b`` > 0: fmod (exact), moved to the sign of ``b``; ``a``
    itself when 0 < a < b (what fmod gives there, without its call: most cells of the view cone)."""
    if a > 0 and a < b:
        return a
    mod = np.float32(np.fmod(a, b))
    if mod != 0:
        if (b < 0) != (mod < 0):
            mod = np.float32(mod + b)
    else:
        mod = np.float32(np.copysign(np.float32(0.0), b))
    return mod


@compiled
def cone_cells(phi, dist, r, cy, cx, y0, y1, x0, x1, explored, yaw_shift, period, pi, half):
    """The explored cells of the box [y0, y1) x [x0, x1) whose bearing off the heading lies within ``half``,
    in raster order: (iy, ix, theta, distance). ``phi`` and ``dist`` are the bearing and distance rasters of
    the (2r + 1)-cell window centred on the robot's cell (cy, cx); theta = remainder(phi - yaw_shift,
    period) - pi, all float32 (``yaw_shift`` = yaw - pi, ``period`` = 2 pi, ``half`` the half FOV)."""
    n = (y1 - y0) * (x1 - x0)
    iy, ix = np.empty(n, np.int64), np.empty(n, np.int64)
    theta, gap = np.empty(n, np.float32), np.empty(n, np.float32)
    k = 0
    for y in range(y0, y1):
        for x in range(x0, x1):
            t = remainder32(np.float32(phi[y - cy + r, x - cx + r] - yaw_shift), period) - pi
            if abs(t) <= half and explored[y, x]:
                iy[k], ix[k], theta[k], gap[k] = y, x, t, dist[y - cy + r, x - cx + r]
                k += 1
    return iy[:k], ix[:k], theta[:k], gap[:k]


@compiled
def fuse_one(v1, c1, new_value, c2, threshold):
    """VLFM's fusion of one cell in float64 (value ``v1``, confidence ``c1``, new confidence ``c2``): a new
    confidence below ``threshold`` and below the stored one counts 0; ``v = (c1 v1 + c2 v2) / (c1 + c2)``,
    ``c = (c1^2 + c2^2) / (c1 + c2)``; unchanged where both are 0."""
    if c2 < threshold and c2 < c1:
        c2 = 0.0
    total = c1 + c2
    if total > 0:
        return (c1 * v1 + c2 * new_value) / total, (c1 * c1 + c2 * c2) / total
    return v1, c1


@compiled
def fuse_cells(value, confidence, new_value, new_confidence, threshold):
    """``fuse_one`` over flat arrays (``vlfm.fuse``), float64 results."""
    n = value.shape[0]
    v_out, c_out = np.empty(n, np.float64), np.empty(n, np.float64)
    for i in range(n):
        v_out[i], c_out[i] = fuse_one(
            np.float64(value[i]), np.float64(confidence[i]), new_value, np.float64(new_confidence[i]), threshold
        )
    return v_out, c_out


@compiled
def visible_cells(theta, tan, dist, col_range, focal, centre, width, resolution, half):
    """The cone cells (``cone_cells``' theta, float32 ``np.tan(theta)`` and distance) that lie within their
    image column's depth ray: column ``clip(int(-tan * focal + centre), 0, width - 1)`` in float32 (``focal``,
    ``centre`` float32), kept when ``float64(dist) <= col_range[column] + resolution``. Returns their indices
    and ``min(|theta| / half, 1) * pi / 2`` in float64 (the argument of the confidence's cosine, ``half`` the
    float64 half FOV)."""
    n = theta.shape[0]
    kept, arg = np.empty(n, np.int64), np.empty(n, np.float64)
    k = 0
    for i in range(n):
        col = min(max(np.int64(-tan[i] * focal + centre), 0), width - 1)
        if np.float64(dist[i]) <= col_range[col] + resolution:
            kept[k] = i
            arg[k] = min(abs(np.float64(theta[i])) / half, 1.0) * (np.pi / 2)
            k += 1
    return kept[:k], arg[:k]


@compiled
def fuse_cone(value, confidence, iy, ix, theta, kept, cos, half, min_confidence, new_value, threshold) -> None:
    """Fuse ``new_value`` in place into the float32 ``value`` / ``confidence`` maps at the kept cone cells
    (``visible_cells``; ``cos`` = ``np.cos`` of their argument): confidence ``min_confidence + (1 -
    min_confidence) * cos^2`` where ``|theta| <= half`` (float64), else 0 (``vlfm.map_confidence``), then
    ``fuse_one``; results rounded to float32."""
    for j in range(kept.shape[0]):
        i = kept[j]
        y, x = iy[i], ix[i]
        c2 = 0.0
        if abs(np.float64(theta[i])) <= half:
            c2 = min_confidence + (1.0 - min_confidence) * (cos[j] * cos[j])
        v, c = fuse_one(np.float64(value[y, x]), np.float64(confidence[y, x]), new_value, c2, threshold)
        value[y, x], confidence[y, x] = np.float32(v), np.float32(c)


@compiled
def label_areas(label_image, n):
    """Pixels of each label 0 .. n - 1 in ``label_image`` (other values, -1 for none, are not counted):
    ``np.bincount(label_image.ravel() + 1, minlength=n + 1)[1 : n + 1]`` without the int64 copy."""
    areas = np.zeros(n, np.int64)
    for v in range(label_image.shape[0]):
        for u in range(label_image.shape[1]):
            k = label_image[v, u]
            if 0 <= k < n:
                areas[k] += 1
    return areas


@compiled
def segment_argmin(values, starts):
    """Per run ``values[starts[k]:starts[k + 1]]`` (non-empty), the index into ``values`` of its first minimum
    (``np.argmin`` of the run, NaN-free)."""
    out = np.empty(starts.shape[0] - 1, np.int64)
    for k in range(out.shape[0]):
        best = starts[k]
        for i in range(starts[k] + 1, starts[k + 1]):
            if values[i] < values[best]:
                best = i
        out[k] = best
    return out
