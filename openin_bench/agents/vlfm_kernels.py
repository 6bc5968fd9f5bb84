"""Compiled loops of the VLFM-like agent's value map (numba, one thread, no fastmath).

They do what ``vlfm.py``'s numpy expressions did, operation for operation and in the same float
types (``tests/test_vlfm_kernels.py`` pins them): the cells of the view cone in float32, the
confidence-weighted fusion in float64. Transcendental functions stay in numpy, outside.
"""

from __future__ import annotations


import numpy as np

from ..jit import compiled
from ..perception.pixel_stats import row_runs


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
            if not explored[y, x]:
                continue
            t = remainder32(np.float32(phi[y - cy + r, x - cx + r] - yaw_shift), period) - pi
            if abs(t) <= half:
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
def fuse_into(value, confidence, iy, ix, new_value, new_confidence, threshold) -> None:
    """VLFM's fusion (``ValueMap._fuse_new_data``) of ``new_value`` at confidence ``new_confidence[j]`` into the
    float32 ``value`` / ``confidence`` maps at the distinct cells ``(iy[j], ix[j])``, in place: ``fuse_one`` in
    float64, the results rounded to float32."""
    for j in range(iy.shape[0]):
        y, x = iy[j], ix[j]
        v, c = fuse_one(np.float64(value[y, x]), np.float64(confidence[y, x]), new_value, new_confidence[j], threshold)
        value[y, x], confidence[y, x] = np.float32(v), np.float32(c)


@compiled
def remapped_confidences(theta, cos_angle, half, min_confidence):
    """VLFM's remapped cone confidence of cells at bearings ``|theta|`` (float64) given ``cos_angle``, the cosines of
    their ``vlfm.cone_angle``: ``min_confidence + (1 - min_confidence) cos^2`` within ``half`` (the half FOV),
    0 beyond, as numpy's ``where`` / ``** 2`` / remap had it (a square is ``c * c`` there too)."""
    out = np.zeros(theta.shape[0], np.float64)
    for i in range(theta.shape[0]):
        if theta[i] <= half:
            out[i] = min_confidence + (1.0 - min_confidence) * (cos_angle[i] * cos_angle[i])
    return out


@compiled
def visible_cells(tan, dist, col_range, focal, centre, width, resolution):
    """Indices of the cone cells (``cone_cells``' float32 ``np.tan(theta)`` and distance) that lie within their
    image column's depth ray: column ``clip(int(-tan * focal + centre), 0, width - 1)`` in float32 (``focal``,
    ``centre`` float32), kept when ``float64(dist) <= col_range[column] + resolution``."""
    kept = np.empty(tan.shape[0], np.int64)
    k = 0
    for i in range(tan.shape[0]):
        col = min(max(np.int64(-tan[i] * focal + centre), 0), width - 1)
        if np.float64(dist[i]) <= col_range[col] + resolution:
            kept[k] = i
            k += 1
    return kept[:k]


@compiled
def label_areas(label_image, n):
    """Pixels of each label 0 .. n - 1 in ``label_image`` (other values, -1 for none, are not counted):
    ``np.bincount(label_image.ravel() + 1, minlength=n + 1)[1 : n + 1]`` without the int64 copy, from the
    image's runs of equal labels (``pixel_stats.row_runs``)."""
    areas = np.zeros(n, np.int64)
    runs = row_runs(label_image)
    for r in range(runs.shape[0]):
        k = runs[r, 3]
        if 0 <= k < n:
            areas[k] += runs[r, 2] - runs[r, 1]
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
