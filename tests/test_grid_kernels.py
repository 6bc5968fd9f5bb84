"""The compiled raster kernels (``nav.grid_kernels``) against the scipy.ndimage calls they replace, on random
rasters (borders, tiny and empty ones included) and on maps built from rendered frames."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from openin_bench.nav import frontiers, pathdist
from openin_bench.nav.grid_kernels import (
    bounding_box,
    clusters,
    component_of,
    dilate4,
    disk_max,
    fill_small_unknown,
    frontier_cells,
    neighbour_offsets,
)
from openin_bench.nav.mapping import OccupancyMap
from openin_bench.vocab import MOVE_FORWARD, TURN_LEFT

FOUR = ndimage.generate_binary_structure(2, 1)
EIGHT = np.ones((3, 3), bool)


def random_rasters(seed: int, count: int = 60):
    """Pairs (a, b) of random boolean rasters of random shapes and densities, contiguous or strided views."""
    rng = np.random.default_rng(seed)
    for k in range(count):
        h, w = (int(v) for v in rng.integers(1, 50, 2))
        a = rng.random((h, w)) < rng.choice([0.0, 0.05, 0.4, 0.6, 1.0])
        b = rng.random((h, w)) < rng.choice([0.0, 0.1, 0.3])
        if k % 3 == 0 and h > 2 and w > 2:
            a, b = a[1:-1, 1:], b[1:-1, 1:]  # views: not C-contiguous
        yield a, b & ~a


@pytest.mark.parametrize("seed", range(3))
def test_kernels_match_ndimage_on_random_rasters(seed):
    for a, b in random_rasters(seed):
        seen = a | b
        rows, cols = np.flatnonzero(seen.any(axis=1)), np.flatnonzero(seen.any(axis=0))
        box = (-1, -1, a.shape[1], -1) if rows.size == 0 else (rows[0], rows[-1], cols[0], cols[-1])
        assert bounding_box(a, b) == tuple(int(v) for v in box)
        for eight, structure in ((True, EIGHT), (False, FOUR)):
            ref, n = ndimage.label(a, structure=structure)
            iy, ix, starts = clusters(a, eight)
            ry, rx = np.nonzero(ref)  # raster order; grouped by label number, stably
            order = np.argsort(ref[ry, rx], kind="stable")
            assert len(starts) == n + 1 and np.array_equal(iy, ry[order]) and np.array_equal(ix, rx[order])
            assert np.array_equal(np.diff(starts), np.bincount(ref.ravel(), minlength=n + 1)[1:])
            if a.any():
                y, x = np.argwhere(a)[len(np.argwhere(a)) // 2]
                assert np.array_equal(component_of(a, y, x, *neighbour_offsets(eight)), ref == ref[y, x])
        assert not component_of(a, 0, 0, *neighbour_offsets(True)).any() or a[0, 0]
        for r in (1, 2, 3, 5):
            assert np.array_equal(dilate4(a, ~b, r), ndimage.binary_dilation(a, structure=FOUR, iterations=r, mask=~b))
        unknown = ~a & ~b
        assert np.array_equal(frontier_cells(a, b), a & ~b & ndimage.binary_dilation(unknown, structure=FOUR))


def reference_fill(explored, obstacle, cell_area, min_area, rim_is_open):
    """The numpy code ``fill_small_unknown`` replaced (frontiers._filtered_explored)."""
    labels, n = ndimage.label(~explored & ~obstacle, structure=FOUR)
    if not n:
        return explored
    small = np.bincount(labels.ravel(), minlength=n + 1) * cell_area < min_area
    small[0] = False
    if rim_is_open:
        small[labels[0]] = small[labels[-1]] = small[labels[:, 0]] = small[labels[:, -1]] = False
    return explored | small[labels]


@pytest.mark.parametrize("seed", range(3))
def test_fill_small_unknown_matches_numpy(seed):
    rng = np.random.default_rng(seed + 10)
    for a, b in random_rasters(seed + 10):
        for rim_is_open in (False, True):
            area = float(rng.choice([0.0025, 0.01, 0.05]))
            ref = reference_fill(a, b, 0.05**2, area, rim_is_open)
            assert np.array_equal(fill_small_unknown(a, b, 0.05**2, area, rim_is_open), ref)


def test_frontiers_on_rendered_maps_match_the_ndimage_pipeline(env):
    """Frontier masks, clusters and reachable areas of maps from rendered frames, against the scipy pipeline."""
    obs, _ = env.reset(seed=0, options={"episode": "scene_1/00"})
    occ = OccupancyMap(env.unwrapped.camera, obs["pose"])
    for k, action in enumerate([TURN_LEFT] * 12 + [MOVE_FORWARD] * 4 + [TURN_LEFT] * 3):
        occ.update(obs["depth"], obs["pose"])
        if k % 4 == 3:
            for area, dilation in ((0.0, 0.0), (1.5, 0.1)):
                explored = occ.explored
                if dilation:
                    explored = ndimage.binary_dilation(explored, structure=FOUR, iterations=2, mask=~occ.obstacle)
                explored = reference_fill(explored, occ.obstacle, occ.resolution**2, area, False) if area else explored
                assert np.array_equal(
                    frontiers.filtered_explored(occ, min_unknown_area=area, explored_dilation_m=dilation), explored
                )
                unknown = ~explored & ~occ.obstacle
                mask = explored & ~occ.obstacle & ndimage.binary_dilation(unknown, structure=FOUR)
                assert np.array_equal(
                    frontiers.frontier_mask(occ, min_unknown_area=area, explored_dilation_m=dilation), mask
                )
                labels, n = ndimage.label(mask, structure=EIGHT)
                found = frontiers.find_frontiers(occ, min_size=1, min_unknown_area=area, explored_dilation_m=dilation)
                assert sorted(f.size for f in found) == sorted(np.bincount(labels.ravel())[1:].tolist())
                for f in found:
                    assert labels[f.cells[0, 0], f.cells[0, 1]] and np.all(
                        labels[f.cells[:, 0], f.cells[:, 1]] == labels[f.cells[0, 0], f.cells[0, 1]]
                    )
                    assert f.centroid == tuple(
                        float(v) for v in occ.cell_to_world(f.cells[:, 0].mean(), f.cells[:, 1].mean())
                    )
            nav = occ.navigable()
            ref, _ = ndimage.label(nav, structure=EIGHT)
            ry, rx = occ.world_to_cell(obs["pose"][0], obs["pose"][1])
            if nav[ry, rx]:
                assert np.array_equal(frontiers.reachable_area(occ, tuple(obs["pose"][:2])), ref == ref[ry, rx])
        obs, *_ = env.step(action)
    assert len(frontiers.find_frontiers(occ)) > 0


def test_disk_max_matches_the_masked_window_max():
    rng = np.random.default_rng(5)
    grid = rng.random((30, 40)).astype(np.float32)
    k = 4
    ky, kx = np.mgrid[-k : k + 1, -k : k + 1]
    disk = np.hypot(ky, kx) <= k
    for y, x in [(0, 0), (29, 39), (15, 20), (-3, 5), (33, 45), (2, 38)] + [
        tuple(rng.integers(-5, 45, 2)) for _ in range(30)
    ]:
        h, w = grid.shape
        y0, y1, x0, x1 = max(y - k, 0), min(y + k + 1, h), max(x - k, 0), min(x + k + 1, w)
        ref = (
            0.0
            if y0 >= y1 or x0 >= x1
            else grid[y0:y1, x0:x1][disk[y0 - y + k : y1 - y + k, x0 - x + k : x1 - x + k]].max(initial=0.0)
        )
        assert float(disk_max(grid, int(y), int(x), disk)) == float(ref)


def reference_distances(passable, start, cell, limit):
    """``pathdist.grid_distances`` as it was: scipy's Dijkstra over the edge lists of the 8-connected grid."""
    index = np.arange(passable.size).reshape(passable.shape)
    rows, cols, costs = [], [], []
    for dy, dx, cost in pathdist._MOVES:
        src = (slice(0, passable.shape[0] - dy), slice(max(-dx, 0), passable.shape[1] - max(dx, 0)))
        dst = (slice(dy, passable.shape[0]), slice(max(dx, 0), passable.shape[1] - max(-dx, 0)))
        ok = passable[src] & passable[dst]
        rows.append(index[src][ok])
        cols.append(index[dst][ok])
        costs.append(np.full(int(ok.sum()), cost * cell))
    graph = coo_matrix(
        (np.concatenate(costs), (np.concatenate(rows), np.concatenate(cols))), shape=(passable.size, passable.size)
    ).tocsr()
    return dijkstra(graph, directed=False, indices=int(index[start]), limit=limit).reshape(passable.shape)


@pytest.mark.parametrize("seed", range(2))
def test_grid_distances_match_scipys_dijkstra(seed):
    """Random grids (starts on and off the passable cells, limits on exact path lengths) and a rendered-size open one."""
    rng = np.random.default_rng(seed + 20)
    grids = [a for a, _ in random_rasters(seed + 20, count=40)] + [rng.random((120, 150)) < 0.85]
    for a in grids:
        start = tuple(int(v) for v in rng.integers(0, a.shape))
        for cell, limit in ((1.0, np.inf), (0.1, np.inf), (1.0, 5.0), (1.0, 3.0 + math.sqrt(2)), (0.05, 1.2)):
            got = pathdist.grid_distances(a, start, cell, limit=limit)
            assert np.array_equal(got, reference_distances(a, start, cell, limit))
