"""``pathdist.distances_at`` and ``ofm.geodesic_at`` (a search that stops early) against the full distance fields."""

from __future__ import annotations

import math

import numpy as np
import pytest

from openin_bench.agents.ofm import geodesic_at
from openin_bench.nav import frontiers
from openin_bench.nav.pathdist import distances_at, grid_distances
from test_disk_cover import rendered_maps


def masked(full: np.ndarray, cells: np.ndarray, scale: float, bound: float) -> np.ndarray:
    """The full field at ``cells`` (inf off the grid), inf where ``d * scale >= bound``."""
    h, w = full.shape
    out = np.full(len(cells), np.inf)
    for k, (y, x) in enumerate(cells.tolist()):
        if 0 <= y < h and 0 <= x < w and full[y, x] * scale < bound:
            out[k] = full[y, x]
    return out


def geodesic_from(passable, start, max_cells):
    """ofm's geodesic field as it was: the whole window searched, inf outside it."""
    h, w = passable.shape
    r = int(math.ceil(max_cells)) + 1
    y0, x0 = max(start[0] - r, 0), max(start[1] - r, 0)
    y1, x1 = min(start[0] + r + 1, h), min(start[1] + r + 1, w)
    win = passable[y0:y1, x0:x1].copy()
    win[start[0] - y0, start[1] - x0] = True
    out = np.full(passable.shape, np.inf)
    out[y0:y1, x0:x1] = grid_distances(win, (start[0] - y0, start[1] - x0), 1.0, limit=float(max_cells))
    return out


@pytest.mark.parametrize("seed", range(30))
def test_distances_at_match_the_full_field(seed):
    """Random grids; listed cells on and off the grid, repeated, the start, unreachable ones; bounds in
    and beyond the grid's distances; limits."""
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(1, 60, 2))
    passable = rng.random((h, w)) < rng.choice([0.3, 0.6, 0.9, 1.0])
    start = (int(rng.integers(0, h)), int(rng.integers(0, w)))
    n = int(rng.integers(1, 30))
    cells = np.stack([rng.integers(-2, h + 2, n), rng.integers(-2, w + 2, n)], 1)
    cells[0] = start
    if n > 2:
        cells[1] = cells[2]
    limit = float(rng.choice([np.inf, 10.0, 3.0 + math.sqrt(2)]))
    full = grid_distances(passable, start, 1.0, limit=limit)
    for scale, bound in ((1.0, np.inf), (0.05, 0.5), (0.05, 1.0), (1.0, 7.0), (0.1, 0.0)):
        got = distances_at(passable, start, cells, scale, bound, limit=limit)
        assert np.array_equal(got, masked(full, cells, scale, bound)), (scale, bound)


@pytest.mark.parametrize("seed", range(10))
def test_geodesic_at_matches_the_old_window_field(seed):
    rng = np.random.default_rng(seed + 100)
    passable = rng.random((150, 170)) < 0.8
    start = (int(rng.integers(0, 150)), int(rng.integers(0, 170)))
    cells = np.stack([rng.integers(0, 150, 25), rng.integers(0, 170, 25)], 1)
    max_cells = float(rng.choice([120.0, 40.0, 7.5]))
    full = geodesic_from(passable, start, max_cells)
    for scale, bound in ((0.05, 5.0), (0.05, 1.0), (1.0, np.inf)):
        assert np.array_equal(
            geodesic_at(passable, start, cells, max_cells, scale, bound), masked(full, cells, scale, bound)
        )


def test_geodesic_at_on_rendered_maps_matches_the_old_field(env):
    """The optimistic navigable map of rendered frames, to every frontier's approach point, at ofm's settings."""
    compared = 0
    for occ, obs in rendered_maps(env, 6):
        reachable = frontiers.reachable_area(occ, tuple(obs["pose"][:2]))
        points = [frontiers.approach_point(occ, f, reachable) for f in frontiers.find_frontiers(occ)]
        cells = np.array([occ.world_to_cell(*p) for p in points if p is not None], np.int64).reshape(-1, 2)
        start = tuple(int(v) for v in occ.world_to_cell(*obs["pose"][:2]))
        passable = occ.navigable(optimistic=True) | reachable
        full = geodesic_from(passable, start, 6.0 / occ.resolution)
        got = geodesic_at(passable, start, cells, 6.0 / occ.resolution, occ.resolution, 5.0)
        assert np.array_equal(got, masked(full, cells, occ.resolution, 5.0))
        compared += int(np.isfinite(got).sum())
    assert compared > 5
