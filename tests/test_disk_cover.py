"""``disk_cover`` with ``squared_reach`` gives the cells ``distance_transform_edt`` puts within a distance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from openin_bench.nav import frontiers
from openin_bench.nav.disk_cover import disk_cover, disk_half_widths, squared_reach
from openin_bench.nav.mapping import OccupancyMap
from openin_bench.vocab import MOVE_FORWARD, TURN_LEFT


def edt_within(cells: np.ndarray, shape, max_distance: float, resolution: float) -> np.ndarray:
    """approach_point's test as it was."""
    target = np.ones(shape, dtype=bool)
    target[cells[:, 0], cells[:, 1]] = False
    return ndimage.distance_transform_edt(target) * resolution <= max_distance


def covered(cells: np.ndarray, shape, max_distance: float, resolution: float) -> np.ndarray:
    k = squared_reach(max_distance, resolution)
    if k < 0:
        return np.zeros(shape, bool)
    return disk_cover(shape[0], shape[1], cells[:, 0].copy(), cells[:, 1].copy(), disk_half_widths(k))


def test_squared_reach_is_the_last_integer_within():
    for max_distance, res in ((1.0, 0.05), (0.3, 0.1), (0.5, 0.05), (0.999, 0.05), (1.0, 0.07), (0.0, 0.05)):
        k = squared_reach(max_distance, res)
        assert np.sqrt(float(k)) * res <= max_distance < np.sqrt(float(k + 1)) * res
    assert squared_reach(-0.1, 0.05) == -1
    assert squared_reach(1.0, 0.05) == 400  # 20 cells exactly: sqrt(400) * 0.05 == 1.0 in float64


@pytest.mark.parametrize("seed", range(40))
def test_disk_cover_matches_the_distance_transform(seed):
    rng = np.random.default_rng(seed)
    shape = tuple(int(v) for v in rng.integers(1, 70, 2))
    n = int(rng.integers(1, 60))
    if rng.random() < 0.5:  # a frontier-like 8-connected walk
        steps = rng.integers(-1, 2, (n, 2))
        cells = np.clip(np.cumsum(steps, 0) + [shape[0] // 2, shape[1] // 2], 0, np.array(shape) - 1)
    else:
        cells = np.stack([rng.integers(0, shape[0], n), rng.integers(0, shape[1], n)], 1)
    resolution = float(rng.choice([0.05, 0.1, 0.025, 0.07]))
    max_distance = float(rng.choice([1.0, 0.5, 0.3, 0.05, 0.0, rng.random() * 2]))
    assert np.array_equal(
        covered(cells, shape, max_distance, resolution), edt_within(cells, shape, max_distance, resolution)
    )


def test_disk_cover_matches_on_a_real_frontier_box():
    """approach_point's box (frontier bbox + 21 cells, clipped at the map edge) at 5 cm, 1 m."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        cells = np.stack([np.arange(15) + rng.integers(0, 5), np.full(15, rng.integers(0, 30))], 1)
        shape = (int(cells[:, 0].max()) + 22, int(cells[:, 1].max()) + 22)
        assert np.array_equal(covered(cells, shape, 1.0, 0.05), edt_within(cells, shape, 1.0, 0.05))


def rendered_maps(env, moves: int):
    """Every third map of one rendered episode start (the robot turning, driving ``moves`` steps, turning),
    with the observation it was updated with."""
    obs, _ = env.reset(seed=0, options={"episode": "scene_1/00"})
    occ = OccupancyMap(env.unwrapped.camera, obs["pose"])
    for k, action in enumerate([TURN_LEFT] * 12 + [MOVE_FORWARD] * moves + [TURN_LEFT] * 3):
        occ.update(obs["depth"], obs["pose"])
        if k % 3 == 2:
            yield occ, obs
        obs, *_ = env.step(action)


def test_cells_near_frontiers_on_rendered_maps_match_the_distance_transform(env):
    """Every frontier's cells within 1 m and a few other distances (``near_frontier``, which ``approach_point``
    picks from) on maps from rendered frames: those of the distance transform in the same window."""
    compared = 0
    for occ, obs in rendered_maps(env, 4):
        reachable = frontiers.reachable_area(occ, tuple(obs["pose"][:2]))
        for f in frontiers.find_frontiers(occ, min_size=1):
            for d in (1.0, 0.4, 2.5):
                (y0, x0), near = frontiers.near_frontier(occ, f, d)
                assert y0 == max(f.cells[:, 0].min() - math.ceil(d / occ.resolution) - 1, 0)
                assert np.array_equal(near, edt_within(f.cells - [y0, x0], near.shape, d, occ.resolution))
                point = frontiers.approach_point(occ, f, reachable, d)
                assert (point is None) == (
                    not (reachable[y0 : y0 + near.shape[0], x0 : x0 + near.shape[1]] & near).any()
                )
                compared += point is not None
    assert compared > 20
