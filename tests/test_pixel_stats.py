"""The compiled per-instance pixel statistics against the numpy forms they replace, on random and
rendered instance maps (exact equality), and their checks of bad input."""

from __future__ import annotations

import numpy as np
import pytest

from openin_bench.perception.pixel_stats import _select, boxes_and_middle_depths, pixel_counts, relabel, row_runs
from openin_bench.vocab import TURN_LEFT


def _reference(instance: np.ndarray, depth: np.ndarray, index: np.ndarray):
    """Per-instance boolean masks: boxes and the two middle sorted depths."""
    box, low, high = [], [], []
    for k in index:
        ys, xs = np.nonzero(instance == k)
        d = np.sort(depth[instance == k])
        box.append([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1])
        low.append(d[(len(d) - 1) // 2])
        high.append(d[len(d) // 2])
    return np.array(box, np.int64).reshape(-1, 4), np.array(low, depth.dtype), np.array(high, depth.dtype)


def _reference_runs(image: np.ndarray) -> np.ndarray:
    """(y, x0, x1, value) of every run of equal values, row by row, from numpy's value changes."""
    runs = []
    for y, row in enumerate(image):
        ends = np.flatnonzero(np.append(row[1:] != row[:-1], True)) + 1
        starts = np.concatenate([[0], ends[:-1]])
        runs += [(y, x0, x1, row[x0]) for x0, x1 in zip(starts, ends)]
    return np.array(runs, np.int32).reshape(-1, 4)


def _check(instance: np.ndarray, depth: np.ndarray, n: int, min_area: int) -> None:
    runs = row_runs(instance)
    assert runs.dtype == np.int32 and np.array_equal(runs, _reference_runs(instance))
    counts = pixel_counts(runs, n)
    assert counts.dtype == np.int64
    assert np.array_equal(counts, np.bincount(instance.ravel() + 1, minlength=n + 1))
    index = np.flatnonzero(counts[1:] >= max(min_area, 1))
    box, low, high = boxes_and_middle_depths(runs, depth, counts, index)
    ref_box, ref_low, ref_high = _reference(instance, depth, index)
    assert np.array_equal(box, ref_box)
    assert low.dtype == high.dtype == depth.dtype
    assert np.array_equal(low, ref_low) and np.array_equal(high, ref_high)
    lut = np.random.default_rng(n).integers(-1, 50, n + 1).astype(np.int16)
    labels = relabel(runs, lut, *instance.shape)
    assert labels.dtype == np.int16 and np.array_equal(labels, np.take(lut, instance))


@pytest.mark.parametrize("seed", range(12))
def test_kernels_equal_numpy_on_random_maps(seed):
    """Maps of blobs and speckle, with ties in depth, one-pixel instances, even and odd counts."""
    rng = np.random.default_rng(seed)
    h, w = rng.integers(1, 60, 2)
    n = int(rng.integers(1, 12))
    instance = rng.integers(-1, n, (h, w)).astype(np.int32)
    for _ in range(3):
        y, x = rng.integers(0, h), rng.integers(0, w)
        instance[y : y + rng.integers(1, 20), x : x + rng.integers(1, 20)] = rng.integers(-1, n)
    depth = rng.uniform(0.2, 8.0, (h, w)).astype(np.float32)
    if seed % 2:
        depth = np.round(depth, 1)  # many equal depths
    _check(instance, depth, n, int(rng.integers(0, 6)))


@pytest.mark.parametrize("pattern", ["random", "ties", "sorted", "reversed", "equal", "organ"])
def test_select_is_the_sorted_value_and_splits_around_it(pattern):
    """Quickselect on the value patterns that break naive pivots; every k of several sizes."""
    rng = np.random.default_rng(len(pattern))
    for size in (1, 2, 3, 8, 31, 200):
        base = {
            "random": rng.uniform(0, 5, size),
            "ties": rng.integers(0, 3, size).astype(float),
            "sorted": np.arange(size, dtype=float),
            "reversed": np.arange(size, dtype=float)[::-1].copy(),
            "equal": np.full(size, 2.5),
            "organ": np.concatenate([np.arange(size // 2), np.arange(size - size // 2)[::-1]]).astype(float),
        }[pattern].astype(np.float32)
        expected = np.sort(base)
        for k in range(size):
            values = base.copy()
            assert _select(values, k) == expected[k]
            assert np.array_equal(np.sort(values), expected)  # a permutation
            assert (values[:k] <= expected[k]).all() and (values[k:] >= expected[k]).all()


def test_kernels_on_an_empty_and_a_single_instance_map():
    _check(np.full((5, 7), -1, np.int32), np.zeros((5, 7), np.float32), 3, 1)
    _check(np.zeros((4, 4), np.int32), np.arange(16, dtype=np.float32).reshape(4, 4), 1, 1)


def test_kernels_equal_numpy_on_rendered_frames(env):
    """Real instance maps and depths of smoke-v0 views."""
    env.reset(seed=0)
    base = env.unwrapped
    for _ in range(4):
        frame = base._frame
        _check(frame.instance, frame.depth, len(frame.ids), 20)
        env.step(TURN_LEFT)


def test_bad_input_raises():
    instance = np.array([[0, 1], [2, -1]], np.int32)
    depth = np.ones((2, 2), np.float32)
    runs = row_runs(instance)
    with pytest.raises(ValueError):
        pixel_counts(runs, 2)  # value 2 outside 0 .. n-1
    with pytest.raises(ValueError):
        relabel(runs, np.zeros(3, np.int16), 2, 2)  # value 2 has no entry before the background's
    counts = pixel_counts(runs, 3)
    with pytest.raises(ValueError):  # one pixel too few counted
        boxes_and_middle_depths(runs, depth, counts - np.array([0, 1, 0, 0]), np.array([0]))
    with pytest.raises(ValueError):  # one pixel too many counted
        boxes_and_middle_depths(runs, depth, counts + np.array([0, 1, 0, 0]), np.array([0]))


NO_WRITABLE_CACHE = """
import tempfile, warnings
def refuse(*args, **kwargs):
    raise PermissionError("read-only")
tempfile.TemporaryFile = refuse  # numba's write probe of every cache directory fails
import numpy as np
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    from openin_bench.perception.pixel_stats import pixel_counts, row_runs
runs = row_runs(np.array([[0, -1], [1, 1]], np.int32))
print(pixel_counts(runs, 2).tolist(), sum("NUMBA_CACHE_DIR" in str(w.message) for w in caught))
"""


def test_kernels_compile_uncached_where_no_cache_directory_is_writable():
    """A read-only checkout and home: the import works (one warning per process), the kernels run."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", NO_WRITABLE_CACHE], capture_output=True, text=True, check=True)
    assert out.stdout.split("\n")[0] == "[1, 1, 2] 1"  # the module's kernels, one warning
