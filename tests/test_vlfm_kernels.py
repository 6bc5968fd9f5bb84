"""The VLFM agent's compiled value-map loops (``agents.vlfm_kernels``) against the numpy code they replaced."""

from __future__ import annotations

import math

import numpy as np
import pytest

from openin_bench.agents.vlfm import DECISION_THRESHOLD, MIN_CONFIDENCE, map_confidence
from openin_bench.agents.vlfm_kernels import (
    cone_cells,
    fuse_into,
    label_areas,
    remainder32,
    segment_argmin,
    visible_cells,
)


def reference_fuse(value, confidence, new_value, new_confidence):
    """VLFM's fusion as it was written in numpy (float64 results)."""
    c1 = np.asarray(confidence, dtype=np.float64)
    c2 = np.array(new_confidence, dtype=np.float64)
    c2[(c2 < DECISION_THRESHOLD) & (c2 < c1)] = 0.0
    total = c1 + c2
    safe = np.where(total > 0, total, 1.0)
    return np.where(total > 0, (c1 * value + c2 * new_value) / safe, value), np.where(
        total > 0, (c1 * c1 + c2 * c2) / safe, c1
    )


def test_remainder32_is_numpys_float32_remainder():
    rng = np.random.default_rng(0)
    a = np.concatenate(
        [
            rng.uniform(-20, 20, 20000),
            [0.0, -0.0, 2 * math.pi, -2 * math.pi, math.pi, 1e-45, -1e-45, 6.2831850, 6.2831855, 6.2831860],
        ]
    ).astype(np.float32)
    b = np.float32(2 * math.pi)
    got = np.array([remainder32(v, b) for v in a], np.float32)
    assert np.array_equal(got, np.remainder(a, b)) and np.array_equal(np.signbit(got), np.signbit(np.remainder(a, b)))


@pytest.mark.parametrize("seed", range(3))
def test_fuse_into_matches_the_numpy_fusion(seed):
    """At cells in any order (not the raster's), the float32 maps get the numpy fusion's results rounded to float32;
    the other cells keep their values."""
    rng = np.random.default_rng(seed)
    shape, n = (50, 100), 3000
    iy, ix = np.divmod(rng.permutation(shape[0] * shape[1])[:n], shape[1])
    new_conf = np.where(rng.random(n) < 0.3, 0.0, rng.uniform(0.25, 1.0, n))
    for new_value in (0.0, float(rng.random()), 1.0):
        value = rng.random(shape).astype(np.float32)
        conf = np.where(rng.random(shape) < 0.3, 0.0, rng.random(shape)).astype(np.float32)
        want_v, want_c = value.copy(), conf.copy()
        rv, rc = reference_fuse(value[iy, ix], conf[iy, ix], new_value, new_conf)
        want_v[iy, ix], want_c[iy, ix] = rv, rc
        fuse_into(value, conf, iy, ix, new_value, new_conf, DECISION_THRESHOLD)
        assert np.array_equal(value, want_v) and np.array_equal(conf, want_c)


@pytest.mark.parametrize("seed", range(3))
def test_cone_cells_match_the_numpy_cone(seed):
    """Robot anywhere, any heading (boxes clipped by the map's edge): the same cells, order and floats."""
    rng = np.random.default_rng(seed)
    r, shape = 40, (90, 110)
    dy, dx = np.mgrid[-r : r + 1, -r : r + 1]
    phi, dist = np.arctan2(dy, dx).astype(np.float32), (np.hypot(dy, dx) * 0.05).astype(np.float32)
    explored = rng.random(shape) < 0.7
    for _ in range(20):
        cy, cx = int(rng.integers(0, shape[0])), int(rng.integers(0, shape[1]))
        yaw, half = float(rng.uniform(-7, 7)), float(rng.uniform(0.3, 1.2))
        y0, y1 = max(cy - int(rng.integers(0, r)), 0), min(cy + int(rng.integers(1, r)), shape[0])
        x0, x1 = max(cx - int(rng.integers(0, r)), 0), min(cx + int(rng.integers(1, r)), shape[1])
        sl = (slice(y0 - cy + r, y1 - cy + r), slice(x0 - cx + r, x1 - cx + r))
        theta = np.remainder(phi[sl] - np.float32(yaw - math.pi), np.float32(2 * math.pi)) - np.float32(math.pi)
        iy, ix = np.nonzero((np.abs(theta) <= half) & explored[y0:y1, x0:x1])
        f32 = np.float32
        got = cone_cells(
            phi,
            dist,
            r,
            cy,
            cx,
            y0,
            y1,
            x0,
            x1,
            explored,
            f32(yaw - math.pi),
            f32(2 * math.pi),
            f32(math.pi),
            f32(half),
        )
        assert np.array_equal(got[0], iy + y0) and np.array_equal(got[1], ix + x0)
        assert np.array_equal(got[2], theta[iy, ix]) and np.array_equal(got[3], dist[sl][iy, ix])


def test_label_areas_is_the_bincount_of_the_detections_labels():
    rng = np.random.default_rng(4)
    for n in (0, 1, 3, 8):
        image = rng.integers(-1, 10, (24, 32)).astype(np.int16)
        ref = np.bincount(image.ravel().astype(np.int64) + 1, minlength=n + 1)[1:][:n]
        got = label_areas(image, n)
        assert got.dtype == np.int64 and np.array_equal(got, ref)
        assert np.array_equal(
            label_areas(image[::2, 1:], n), np.bincount(image[::2, 1:].ravel() + 1, minlength=n + 1)[1:][:n]
        )


def test_map_confidence_is_the_numpy_remap_of_the_cosine_squared():
    """``map_confidence`` (``remapped_confidences`` of numpy's cosines) against the numpy expressions it replaced,
    on bearings around and past the half FOV, float32 ones included."""
    rng = np.random.default_rng(5)
    for hfov in (math.radians(79.0), math.radians(float(rng.uniform(60, 100)))):
        half = hfov / 2
        theta = np.concatenate([rng.uniform(-1.2 * half, 1.2 * half, 2000), [half, -half, 0.0, np.nextafter(half, 9)]])
        for th in (theta, theta.astype(np.float32)):
            t = np.abs(np.asarray(th, dtype=np.float64))
            cone = np.where(t <= half, np.cos(np.minimum(t / half, 1.0) * (math.pi / 2)) ** 2, 0.0)
            want = np.where(t <= half, MIN_CONFIDENCE + (1.0 - MIN_CONFIDENCE) * cone, 0.0)
            assert np.array_equal(map_confidence(th, hfov), want)
    scalar = MIN_CONFIDENCE + (1.0 - MIN_CONFIDENCE) * math.cos(0.1 / (hfov / 2) * math.pi / 2) ** 2
    assert map_confidence(0.1, hfov).shape == () and float(map_confidence(0.1, hfov)) == pytest.approx(scalar)


def reference_cone_fusion(value, confidence, iy, ix, th, dist, col_range, new_value, hfov, focal, width, res):
    """``VLFMAgent._update_value_map`` after ``cone_cells`` as it was written in numpy (in place)."""
    col = np.clip((-np.tan(th) * focal + width / 2).astype(np.int64), 0, width - 1)
    keep = dist <= col_range[col] + res
    iy, ix, th = iy[keep], ix[keep], th[keep]
    v, c = reference_fuse(value[iy, ix], confidence[iy, ix], new_value, map_confidence(th, hfov))
    value[iy, ix] = v
    confidence[iy, ix] = c


@pytest.mark.parametrize("seed", range(4))
def test_visible_cells_and_fuse_into_match_the_numpy_cone_fusion(seed):
    """Random cones (thetas up to the float32 half FOV, which may lie past the float64 one), depths and maps."""
    rng = np.random.default_rng(seed)
    shape, n, width = (60, 70), 3000, 320
    hfov = math.radians(float(rng.uniform(60, 100)))
    half, focal = hfov / 2, (width / 2) / math.tan(hfov / 2)
    flat = rng.permutation(shape[0] * shape[1])[:n]
    iy, ix = np.divmod(flat, shape[1])
    th = rng.uniform(-half, half, n).astype(np.float32)
    th[:4] = [np.float32(half), -np.float32(half), np.nextafter(np.float32(half), np.float32(0)), 0.0]
    dist = rng.uniform(0, 7, n).astype(np.float32)
    col_range = rng.uniform(0, 7, width) * np.hypot(1.0, rng.uniform(-1, 1, width))
    value = np.where(rng.random(shape) < 0.4, 0.0, rng.random(shape)).astype(np.float32)
    confidence = np.where(rng.random(shape) < 0.4, 0.0, rng.random(shape)).astype(np.float32)
    for new_value in (0.0, float(rng.random()), 1.0):
        want_v, want_c = value.copy(), confidence.copy()
        reference_cone_fusion(want_v, want_c, iy, ix, th, dist, col_range, new_value, hfov, focal, width, 0.05)
        kept = visible_cells(np.tan(th), dist, col_range, np.float32(focal), np.float32(width / 2), width, 0.05)
        conf = map_confidence(th[kept], hfov)
        fuse_into(value, confidence, iy[kept], ix[kept], new_value, conf, DECISION_THRESHOLD)
        assert 0 < kept.size < n
        assert np.array_equal(value, want_v) and np.array_equal(confidence, want_c)


def test_segment_argmin_is_numpys_argmin_per_run():
    """Runs of random lengths (one cell included) with ties: the first minimum of each, as ``np.argmin``."""
    rng = np.random.default_rng(7)
    for _ in range(50):
        sizes = rng.integers(1, 12, rng.integers(1, 20))
        starts = np.concatenate([[0], np.cumsum(sizes)])
        values = rng.integers(0, 4, starts[-1]).astype(np.float64) * 0.05
        want = [a + int(np.argmin(values[a:b])) for a, b in zip(starts[:-1], starts[1:])]
        assert segment_argmin(values, starts).tolist() == want
