"""SPL's any-angle geodesic (NavGrid.any_angle_distance) on hand-made cases and under the oracle.

Cell units: cell (iy, ix) is the closed square [ix, ix + 1] x [iy, iy + 1] * RES in metres.
"""

import math

import numpy as np
import pytest

from openin_bench.agents.reference import OracleAgent
from openin_bench.env.episodes import load_episodes
from openin_bench.env.rollout import make_env, run_episode
from openin_bench.env.suite import load_suite
from openin_bench.nav.navgrid import NavGrid

RES = 0.05
THIN = 0.01  # every free cell navigable: the geometry without inflation
# The oracle stops as soon as it is inside the region, and its moves are collision-checked every
# half cell, so it may clip a blocked corner by a hair: allow one grid cell (measured closest:
# path - l = +0.076 m on smoke-v0, +0.062 m on paper-v0 (104 goals): none below l).
ORACLE_TOL = RES


def region_cells(shape, cells) -> np.ndarray:
    mask = np.zeros(shape, dtype=bool)
    for iy, ix in cells:
        mask[iy, ix] = True
    return mask


def nearest_region_distance(x: float, y: float, region: np.ndarray) -> float:
    """Straight-line metres from (x, y) to the nearest point of the region's squares."""
    iy, ix = np.nonzero(region)
    u, v = x / RES, y / RES
    return float(np.hypot(np.clip(u, ix, ix + 1) - u, np.clip(v, iy, iy + 1) - v).min() * RES)


def polyline_length(points) -> float:
    return float(np.hypot(*np.diff(np.asarray(points), axis=0).T).sum())


def assert_path_navigable(grid: NavGrid, path) -> None:
    """Dense samples (1/1000 cell) never lie deeper than 1e-9 cells inside a blocked square."""
    pts = np.asarray(path) / RES
    h, w = grid.shape
    for a, b in zip(pts[:-1], pts[1:]):
        t = np.linspace(0.0, 1.0, max(2, int(np.hypot(*(b - a)) * 1000) + 1))[:, None]
        q = a + t * (b - a)
        ix, iy = np.floor(q[:, 0]).astype(int), np.floor(q[:, 1]).astype(int)
        inside = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
        bad = ~inside
        bad[inside] = ~grid.navigable[iy[inside], ix[inside]]
        frac = np.concatenate([q[bad] - np.floor(q[bad]), np.ceil(q[bad]) - q[bad]], axis=1)
        assert frac.size == 0 or frac.min(axis=1).max() < 1e-9


def test_open_room_diagonal_is_the_straight_line():
    grid = NavGrid.from_masks(np.ones((120, 200), dtype=bool), RES, 0.18)
    region = region_cells(grid.shape, [(iy, ix) for iy in range(80, 83) for ix in range(170, 173)])
    start = grid.cell_to_world(10, 10)  # (0.525, 0.525): the 2 x 1 direction Dijkstra is worst at
    straight = nearest_region_distance(*start, region)
    field = grid.distance_field(region)
    d = grid.any_angle_distance(*start, region, field)
    dijkstra = grid.geodesic_distance(*start, field)
    assert d == pytest.approx(straight, abs=0.01)
    assert d == pytest.approx(straight, abs=1e-6)  # measured: exact up to rounding
    assert dijkstra > 1.05 * straight  # 8-connected: 5-8 % long off-axis
    path = grid.any_angle_path(*start, region, field)
    assert len(path) == 2 and polyline_length(path) == pytest.approx(d)
    assert region[grid.world_to_cell(*np.add(path[-1], 1e-9))]  # ends on the region's rim


def l_corridor(radius: float) -> NavGrid:
    free = np.zeros((100, 100), dtype=bool)
    free[:10, :] = True  # horizontal leg y in [0, 0.5]
    free[:, 90:] = True  # vertical leg x in [4.5, 5.0]; the wall's corner is (4.5, 0.5)
    return NavGrid.from_masks(free, RES, radius)


def test_l_corridor_bends_at_the_wall_corner():
    grid = l_corridor(THIN)
    region = region_cells(grid.shape, [(96, 95)])
    start, end, corner = (0.5, 0.25), (4.75, 4.8), (4.5, 0.5)  # end: the target square's nearest point
    d = grid.any_angle_distance(*start, region)
    hand = math.dist(start, corner) + math.dist(corner, end)
    assert d == pytest.approx(hand, abs=0.02)
    assert d == pytest.approx(hand, abs=1e-6)
    assert d < grid.geodesic_distance(*start, grid.distance_field(region))
    np.testing.assert_allclose(grid.any_angle_path(*start, region), [start, corner, end], atol=1e-9)


def test_l_corridor_bends_round_the_inflated_corner():
    # r = 0.18: a cell is navigable iff its centre is > 3.6 cells from the nearest blocked centre;
    # near the bend that is cell (ix 89, iy 10), so (ix - 89)^2 + (iy - 10)^2 > 12.96: cells (90, 7)
    # (91, 8) (92, 9) are blocked, (91, 7) (92, 8) (93, 9) navigable: the inflated corner is the
    # chamfer from corner (91, 7) to (93, 9) (cell units), and the taut path runs along it.
    grid = l_corridor(0.18)
    region = region_cells(grid.shape, [(96, 95)])
    start, end = (0.5, 0.25), (4.75, 4.8)
    chamfer = [(91 * RES, 7 * RES), (93 * RES, 9 * RES)]
    d = grid.any_angle_distance(*start, region)
    assert d == pytest.approx(polyline_length([start, *chamfer, end]), abs=0.02)
    assert d == pytest.approx(polyline_length([start, *chamfer, end]), abs=1e-6)
    assert_path_navigable(grid, grid.any_angle_path(*start, region))
    # the continuous robot (tangents + arc round a 0.18 m disc at the wall corner) is ~4 cm longer:
    # the grid lets the centre anywhere in a navigable square, up to half a cell past its centre
    c, r = (4.5, 0.5), 0.18
    arc_from = math.atan2(start[1] - c[1], start[0] - c[0]) + math.acos(r / math.dist(start, c))
    arc_to = math.atan2(end[1] - c[1], end[0] - c[0]) - math.acos(r / math.dist(end, c))
    continuous = (
        math.sqrt(math.dist(start, c) ** 2 - r**2)
        + math.sqrt(math.dist(end, c) ** 2 - r**2)
        + r * abs(arc_to - arc_from)
    )
    assert 0.0 < continuous - d < 0.05


def door_grid(radius: float) -> NavGrid:
    free = np.ones((80, 160), dtype=bool)
    free[:60, 80:82] = False  # wall x in [4.0, 4.1], y in [0, 3.0]; the door is y in [3.0, 4.0]
    return NavGrid(free, RES, radius, walls=~free)


@pytest.mark.parametrize("radius", [THIN, 0.18])
def test_region_behind_a_wall_is_reached_through_the_door(radius):
    grid = door_grid(radius)
    region = grid.goal_region([(4.3, 1.0, 4.5, 1.2)], 1.0)  # against the wall's far side
    assert region.any() and not region[:, :80].any()  # not seen past the wall
    start = (3.0, 1.0)
    field = grid.distance_field(region)
    d = grid.any_angle_distance(*start, region, field)
    # round the bare wall's two top corners, then straight down to the region: no path is shorter
    door_path = math.dist(start, (4.0, 3.0)) + 0.1 + nearest_region_distance(4.1, 3.0, region)
    assert d >= door_path - 1e-9
    assert d > 2.5 * nearest_region_distance(*start, region)
    assert d <= grid.geodesic_distance(*start, field)
    path = grid.any_angle_path(*start, region, field)
    assert_path_navigable(grid, path)
    if radius == THIN:
        assert d == pytest.approx(door_path, abs=1e-6)
    else:  # over the inflated jamb: the path's top is > 0.15 m above the wall's end
        assert min(y for _, y in path) >= 1.0 and max(y for _, y in path) >= 3.15


def test_start_inside_blocked_start_and_unreachable():
    grid = l_corridor(THIN)
    region = region_cells(grid.shape, [(96, 95)])
    assert grid.any_angle_distance(4.76, 4.81, region) == 0.0
    blocked = (2.0, 2.0)  # outside the corridor: measured from the nearest navigable cell centre
    assert grid.any_angle_distance(*blocked, region) == pytest.approx(
        grid.any_angle_distance(*grid.nearest_navigable(*blocked), region)
    )
    sealed = np.ones((40, 80), dtype=bool)
    sealed[:, 40:42] = False
    grid = NavGrid.from_masks(sealed, RES, THIN)
    with pytest.raises(ValueError, match="unreachable"):
        grid.any_angle_distance(0.5, 1.0, region_cells(grid.shape, [(20, 60)]))


def test_bounds_on_random_starts_in_a_cluttered_room():
    rng = np.random.default_rng(0)
    free = np.ones((160, 200), dtype=bool)
    for _ in range(25):  # boxes of furniture
        x0, y0 = rng.integers(0, 180), rng.integers(0, 140)
        free[y0 : y0 + rng.integers(4, 20), x0 : x0 + rng.integers(4, 20)] = False
    grid = NavGrid.from_masks(free, RES, 0.18)
    region = grid.goal_region([(8.0, 6.5, 8.3, 6.8)], 1.0) & grid.largest_component()
    field = grid.distance_field(region)
    cells = np.argwhere(np.isfinite(field) & ~region)
    for iy, ix in cells[rng.choice(len(cells), 20, replace=False)]:
        x, y = grid.cell_to_world(int(iy), int(ix))
        path = grid.any_angle_path(x, y, region, field)
        d = polyline_length(path)
        assert nearest_region_distance(x, y, region) - 1e-9 <= d <= grid.geodesic_distance(x, y, field) + 1e-6
        assert_path_navigable(grid, path)


def test_oracle_never_travels_less_than_l_on_smoke():
    suite = load_suite("smoke-v0")
    env = make_env(suite)
    records = [run_episode(env, OracleAgent(), ep, seed=0) for ep in load_episodes(suite)]
    goals = [g for r in records for g in r.goals if g.success]
    assert len(goals) == sum(len(r.goals) for r in records)
    worst = min(g.path_length - g.shortest_length for g in goals)
    assert worst >= -ORACLE_TOL, worst
