"""NavGrid on hand-made masks (cell coordinates: res 0.05, cell (iy, ix) centre ((ix+.5)*res, (iy+.5)*res))."""

import math

import numpy as np
import pytest

from openin_bench.nav.navgrid import NavGrid
from openin_bench.types import Door, Furniture, Pose2D, Room, Scene, Surface, Wall

RES = 0.05
THIN = 0.01  # robot radius that keeps every free cell navigable: isolates geometry from inflation


def cells_mask(grid: NavGrid, cells) -> np.ndarray:
    mask = np.zeros(grid.shape, dtype=bool)
    for iy, ix in cells:
        mask[iy, ix] = True
    return mask


def point_mask(grid: NavGrid, x: float, y: float) -> np.ndarray:
    return cells_mask(grid, [grid.world_to_cell(x, y)])


def polyline_length(points) -> float:
    return float(np.hypot(*np.diff(np.asarray(points), axis=0).T).sum())


def door_wall_grid(radius: float = THIN) -> NavGrid:
    """8 m x 4 m, a wall x in [4.0, 4.1], y in [0, 3.0]; the gap y in [3.0, 4.0] is the door."""
    free = np.ones((80, 160), dtype=bool)
    free[:60, 80:82] = False
    return NavGrid.from_masks(free, RES, radius)


def test_coordinates_roundtrip_and_bounds():
    grid = NavGrid.from_masks(np.ones((20, 40), dtype=bool), RES, THIN)
    assert grid.world_to_cell(0.26, 0.74) == (14, 5)
    assert grid.cell_to_world(14, 5) == pytest.approx((0.275, 0.725))
    assert grid.is_navigable(1.0, 0.5)
    assert not grid.is_navigable(-0.01, 0.5)
    assert not grid.is_navigable(2.0, 0.5)  # x == width is outside


def test_straight_corridor_distance_is_metric_length():
    free = np.zeros((20, 200), dtype=bool)
    free[5:15, :] = True  # 0.5 m wide, 10 m long
    grid = NavGrid.from_masks(free, RES, 0.1)
    field = grid.distance_field(point_mask(grid, 0.5, 0.5))
    assert grid.geodesic_distance(9.0, 0.5, field) == pytest.approx(8.5, abs=RES)
    assert not grid.is_navigable(5.0, 0.3)  # 0.05 m from the corridor wall: inside the inflation


def test_l_corridor_geodesic_exceeds_euclidean():
    free = np.zeros((100, 100), dtype=bool)
    free[:10, :] = True  # horizontal leg y in [0, 0.5]
    free[:, 90:] = True  # vertical leg x in [4.5, 5.0]
    grid = NavGrid.from_masks(free, RES, THIN)
    start, target = (0.275, 0.475), (4.525, 4.725)  # both hug the inner walls
    field = grid.distance_field(point_mask(grid, *target))
    d = grid.geodesic_distance(*start, field)
    hand = (4.525 - 0.275) + (4.725 - 0.475)  # round the inner corner at (4.5, 0.5)
    assert d > math.dist(start, target) * 1.3
    assert d == pytest.approx(hand, rel=0.02)


def test_wall_with_door_gap_geodesic():
    grid = door_wall_grid()
    start, target = (1.825, 0.975), (6.225, 0.975)
    field = grid.distance_field(point_mask(grid, *target))
    d = grid.geodesic_distance(*start, field)
    hand = polyline_length([start, (3.975, 3.025), (4.125, 3.025), target])  # over the wall's end
    assert d > 1.3 * math.dist(start, target)
    assert d == pytest.approx(hand, rel=0.02)


def test_unreachable_region_is_inf_and_blocked_targets_ignored():
    free = np.ones((40, 80), dtype=bool)
    free[:, 40:42] = False  # full-height wall
    grid = NavGrid.from_masks(free, RES, THIN)
    field = grid.distance_field(point_mask(grid, 3.0, 1.0))
    assert np.isinf(grid.geodesic_distance(0.5, 1.0, field))
    assert field[grid.world_to_cell(3.0, 1.0)] == 0.0
    assert np.isinf(grid.distance_field(~grid.navigable)).all()
    assert field.dtype == np.float32


def test_diagonal_cannot_cut_a_corner():
    free = np.zeros((20, 20), dtype=bool)
    free[:10, :10] = True
    free[10:, 10:] = True  # the two squares touch only at a corner
    grid = NavGrid.from_masks(free, RES, THIN)
    field = grid.distance_field(cells_mask(grid, [(10, 10)]))
    assert np.isinf(field[9, 9])
    assert grid.component_labels[9, 9] != grid.component_labels[10, 10]

    open_free = np.ones((20, 20), dtype=bool)
    open_free[5, 6] = False
    grid = NavGrid.from_masks(open_free, RES, THIN)
    field = grid.distance_field(cells_mask(grid, [(6, 6)]))
    assert field[5, 5] == pytest.approx(2 * RES)  # not sqrt(2) * RES past the blocked corner
    assert field[7, 7] == pytest.approx(math.sqrt(2) * RES)


def test_inflation_is_exact_euclidean_on_cell_centres():
    free = np.ones((41, 41), dtype=bool)
    free[20, 20] = False
    grid = NavGrid.from_masks(free, RES, 0.18)
    assert grid.navigable[20, 24]  # 0.20 m
    assert not grid.navigable[20, 23]  # 0.15 m
    assert grid.navigable[23, 22]  # sqrt(13) * 0.05 = 0.1803 m
    assert not NavGrid.from_masks(free, RES, 0.181).navigable[23, 22]
    assert grid.free[20, 23] and not grid.free[20, 20]


@pytest.mark.parametrize(("gap_cells", "passable"), [(6, False), (10, True)])
def test_inflation_closes_gaps_narrower_than_the_robot(gap_cells, passable):
    free = np.ones((40, 80), dtype=bool)
    free[:, 40:42] = False
    lo = 20 - gap_cells // 2
    free[lo : lo + gap_cells, 40:42] = True  # 0.30 m < 2 * 0.18 m, 0.50 m > 2 * 0.18 m
    grid = NavGrid.from_masks(free, RES, 0.18)
    field = grid.distance_field(point_mask(grid, 3.0, 1.0))
    assert np.isfinite(grid.geodesic_distance(1.0, 1.0, field)) == passable
    assert grid.is_navigable(2.05, 1.0) == passable


def test_goal_region_is_exactly_cells_within_distance_of_rect():
    free = np.ones((80, 80), dtype=bool)
    free[:, 70:] = False
    grid = NavGrid.from_masks(free, RES, 0.18)
    rect = (2.0, 2.0, 2.5, 2.3)
    region = grid.goal_region([rect], success_distance=1.0)
    expected = np.zeros_like(region)
    for iy in range(80):
        for ix in range(80):
            x, y = grid.cell_to_world(iy, ix)
            dx = max(rect[0] - x, 0.0, x - rect[2])
            dy = max(rect[1] - y, 0.0, y - rect[3])
            expected[iy, ix] = math.hypot(dx, dy) <= 1.0 and grid.navigable[iy, ix]
    assert region.sum() > 100
    np.testing.assert_array_equal(region, expected)
    assert region[grid.world_to_cell(2.2, 3.275)] and not region[grid.world_to_cell(2.2, 3.325)]  # 0.975 / 1.025 m


def test_shortest_path_length_equals_field_value():
    grid = door_wall_grid(radius=0.18)
    target = grid.goal_region([(6.0, 0.5, 6.5, 1.0)], 1.0)
    field = grid.distance_field(target)
    path = grid.shortest_path(1.0, 1.0, field)
    assert polyline_length(path) == pytest.approx(grid.geodesic_distance(1.0, 1.0, field), abs=1e-4)
    assert all(grid.is_navigable(x, y) for x, y in path)
    assert target[grid.world_to_cell(*path[-1])] and not target[grid.world_to_cell(*path[-2])]
    steps = np.abs(np.diff(np.asarray(path), axis=0))
    assert steps.max() == pytest.approx(RES)  # neighbouring cells only
    assert max(y for _, y in path) > 3.0  # went through the door


def test_nearest_navigable_and_geodesic_from_blocked_point():
    grid = door_wall_grid(radius=0.18)
    x, y = grid.nearest_navigable(4.05, 1.0)  # inside the wall
    assert grid.is_navigable(x, y) and abs(x - 4.05) < 0.35 and abs(y - 1.0) < RES
    assert grid.nearest_navigable(1.0, 1.0) == (1.0, 1.0)
    field = grid.distance_field(point_mask(grid, 1.0, 1.0))
    assert grid.geodesic_distance(4.05, 1.0, field) == pytest.approx(field[grid.world_to_cell(x, y)])


def test_components_and_reachability():
    free = np.ones((40, 100), dtype=bool)
    free[:, 60:62] = False  # a sealed strip on the right
    grid = NavGrid.from_masks(free, RES, 0.18)
    main = grid.largest_component()
    assert main[grid.world_to_cell(1.0, 1.0)] and not main[grid.world_to_cell(4.0, 1.0)]
    right = grid.reachable_from(point_mask(grid, 4.0, 1.0))
    assert right[grid.world_to_cell(4.5, 1.5)] and not right[grid.world_to_cell(1.0, 1.0)]
    assert grid.component_labels[grid.world_to_cell(3.05, 1.0)] == -1
    near, far = (1.5, 0.5, 2.0, 1.0), (4.2, 0.5, 4.5, 1.0)  # far: > 1 m from the main part
    assert grid.unreachable_footprints([near, far]) == [1]
    assert grid.unreachable_footprints([near, far], within=right) == [0]


def test_move_exact_in_free_space_and_stops_before_wall():
    grid = door_wall_grid(radius=0.18)
    pose, hit = grid.move(Pose2D(1.0, 1.0, math.radians(30)), 0.25)
    assert not hit
    assert math.hypot(pose.x - 1.0, pose.y - 1.0) == pytest.approx(0.25, abs=1e-9)
    assert pose.yaw == pytest.approx(math.radians(30))

    start = Pose2D(3.6, 1.0, 0.0)  # the wall's inflated face is at x ~ 3.8
    pose, hit = grid.move(start, 0.25)
    assert hit and grid.is_navigable(pose.x, pose.y)
    assert 3.7 < pose.x < 3.85 and pose.y == 1.0
    assert not grid.is_navigable(pose.x + RES / 2, pose.y)
    again, hit = grid.move(pose, 0.25)
    assert hit and again.x == pytest.approx(pose.x)


def test_move_does_not_squeeze_between_two_blocks_meeting_at_a_corner():
    free = np.ones((20, 20), dtype=bool)
    free[:10, 10:] = False
    free[10:, :10] = False  # free squares bottom-left and top-right touch only at (0.5, 0.5)
    start = Pose2D(0.4, 0.4, math.radians(45))  # heading straight through the corner point
    pose, hit = NavGrid.from_masks(free, RES, THIN).move(start, 0.25)
    assert hit and pose.x < 0.5 and pose.y < 0.5
    free[9, 10] = True  # one side cell free: the robot passes the corner
    pose, hit = NavGrid.from_masks(free, RES, THIN).move(start, 0.25)
    assert not hit and pose.x > 0.5 and pose.y > 0.5


def _move_sample_by_sample(grid: NavGrid, pose: Pose2D, distance: float) -> tuple[Pose2D, bool]:
    """The move rule spelled out in Python: samples every half cell, each on a navigable cell, no
    step between consecutive samples' cells diagonal with both side cells blocked."""
    n = math.ceil(abs(distance) / (grid.resolution / 2))
    sx, sy = distance / n * math.cos(pose.yaw), distance / n * math.sin(pose.yaw)
    nav, (h, w) = grid.navigable, grid.shape
    free = lambda iy, ix: 0 <= iy < h and 0 <= ix < w and nav[iy, ix]  # noqa: E731
    before = grid.world_to_cell(pose.x, pose.y)
    for k in range(1, n + 1):
        cell = grid.world_to_cell(pose.x + k * sx, pose.y + k * sy)
        diagonal = abs(cell[0] - before[0]) == 1 and abs(cell[1] - before[1]) == 1
        if not free(*cell) or (diagonal and not (free(before[0], cell[1]) or free(cell[0], before[1]))):
            return Pose2D(pose.x + (k - 1) * sx, pose.y + (k - 1) * sy, pose.yaw), True
        before = cell
    return Pose2D(pose.x + n * sx, pose.y + n * sy, pose.yaw), False


def test_move_on_random_grids_stops_where_the_rule_says_to_the_bit():
    rng = np.random.default_rng(3)
    stopped = 0
    for _ in range(20):
        grid = NavGrid.from_masks(rng.random((30, 30)) > 0.08, RES, THIN)
        for _ in range(50):
            start = Pose2D(*rng.uniform(-0.1, 1.6, 2), rng.uniform(0, 2 * math.pi))
            distance = float(rng.choice([0.25, 0.4, -0.3]))
            got, want = grid.move(start, distance), _move_sample_by_sample(grid, start, distance)
            assert got == want, (start, distance)
            stopped += want[1]
    assert 200 < stopped < 900  # both outcomes well represented


def two_room_scene() -> Scene:
    """Rooms A | B joined by a 1 m door, a sealed closet C, and 0.5 m outside every room on the right."""
    walls = (
        Wall((0.0, 0.0, 10.0, 0.1)),
        Wall((0.0, 3.9, 10.0, 4.0)),
        Wall((0.0, 0.0, 0.1, 4.0)),
        Wall((9.9, 0.0, 10.0, 4.0)),
        Wall((3.95, 0.0, 4.05, 1.5)),
        Wall((3.95, 2.5, 4.05, 4.0)),
        Wall((7.95, 0.0, 8.05, 4.0)),
    )
    rooms = (
        Room("r0", "living_room", "living room", (0.0, 0.0, 4.0, 4.0)),
        Room("r1", "kitchen", "kitchen", (4.0, 0.0, 8.0, 4.0)),
        Room("r2", "closet", "closet", (8.0, 0.0, 10.0, 4.0)),
    )
    table = Furniture(
        "f0", "table", "r1", (6.0, 3.0), 0.0, (1.0, 0.6, 0.75), "table.glb", Surface(0.75, (5.5, 2.7, 6.5, 3.3))
    )
    shelf = Furniture(
        "f1", "shelf", "r2", (9.4, 2.0), 0.0, (0.6, 0.4, 1.0), "shelf.glb", Surface(1.0, (9.1, 1.8, 9.7, 2.2))
    )
    sofa = Furniture("f2", "sofa", "r0", (2.0, 3.4), 0.0, (2.0, 0.8, 0.8), "sofa.glb")
    return Scene(
        "s0",
        0,
        (10.5, 4.0),
        2.5,
        rooms,
        (Door("d0", ("r0", "r1"), (4.0, 2.0), 1.0, "y"),),
        walls,
        (table, shelf, sofa),
        (),
    )


def test_from_scene_rasterises_walls_furniture_and_rooms():
    scene = two_room_scene()
    grid = NavGrid.from_scene(scene)
    assert grid.shape == (80, 210)
    assert not grid.free[grid.world_to_cell(4.0, 1.0)]  # wall
    assert grid.is_navigable(4.0, 2.0)  # door centre
    assert not grid.free[grid.world_to_cell(6.0, 3.0)]  # table
    assert not grid.free[grid.world_to_cell(2.0, 3.4)]  # sofa
    assert not grid.free[:, grid.world_to_cell(10.2, 0)[1]].any()  # outside every room
    assert grid.free[grid.world_to_cell(6.0, 2.5)] and not grid.navigable[grid.world_to_cell(6.0, 2.6)]

    field = grid.distance_field(point_mask(grid, 6.0, 0.6))
    d = grid.geodesic_distance(2.0, 0.6, field)
    hand = polyline_length([(2.0, 0.6), (3.775, 1.675), (4.225, 1.675), (6.0, 0.6)])  # round the inflated door jamb
    assert hand < d < 1.08 * hand  # 8-connected overestimate at ~30 deg
    assert grid.unreachable_footprints([c.footprint for c in scene.carriers]) == [1]


def test_goal_region_does_not_reach_through_a_wall():
    scene = two_room_scene()
    grid = NavGrid.from_scene(scene)
    # A target against the A|B wall (x = 3.95) on A's side: B's cells 0.3 m away, behind the wall, do not count.
    region = grid.goal_region([(3.6, 3.0, 3.9, 3.3)], 1.0)
    assert region[grid.world_to_cell(3.2, 2.9)]
    assert not region[grid.world_to_cell(4.5, 3.1)]
    assert grid.is_navigable(4.5, 3.1)
