"""Agent-side navigation tools: back-projection, occupancy mapping, frontiers, path following.

Exact geometry on hand-made depth images; agreement with the ground truth on frames rendered
by the real SAPIEN renderer (the GT is used here only to check, never by the tools).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from openin_bench.vocab import TURN_LEFT, TURN_RIGHT
from openin_bench.env.rollout import make_env
from openin_bench.nav.follower import REACHED, UNREACHABLE, PathFollower
from openin_bench.nav.frontiers import (
    _seen_box,
    approach_point,
    filtered_explored,
    find_frontiers,
    frontier_mask,
    reachable_area,
)
from openin_bench.nav.mapping import OccupancyMap
from openin_bench.nav.pointcloud import backproject, pixel_offsets
from openin_bench.types import CameraConfig, Pose2D
from lattice_reference import squeezes

CAM = CameraConfig(width=16, height=12)


def floor_depth(camera: CameraConfig, pitch: float = 0.0, wall: float | None = None) -> np.ndarray:
    """Z-depth of a flat floor (and optionally a wall ``wall`` m ahead, facing the camera, at pitch 0)."""
    right, up = pixel_offsets(camera)
    u = np.broadcast_to(up[:, None], (camera.height, camera.width))
    down = -(math.sin(pitch) + math.cos(pitch) * u)  # height lost per metre of z-depth
    depth = np.where(down > 1e-6, camera.mount_height / np.maximum(down, 1e-6), 0.0)
    if wall is not None:
        depth = np.where((depth == 0) | (depth > wall), wall, depth)
    return depth.astype(np.float32)


# ---- point clouds ----------------------------------------------------------------------------


def test_backproject_wall_facing_north_is_a_plane_at_its_distance():
    depth = np.full((CAM.height, CAM.width), 2.0, np.float32)
    pts = backproject(depth, Pose2D(1.0, 2.0, math.pi / 2), CAM)
    assert pts.shape == (CAM.height * CAM.width, 3)
    np.testing.assert_allclose(pts[:, 1], 4.0, atol=1e-5)
    right, up = pixel_offsets(CAM)
    # facing +y, the image's right is +x; row 0 is the top of the image
    np.testing.assert_allclose(pts.reshape(CAM.height, CAM.width, 3)[0, :, 0], 1.0 + 2.0 * right, atol=1e-5)
    np.testing.assert_allclose(pts.reshape(CAM.height, CAM.width, 3)[:, 0, 2], CAM.mount_height + 2.0 * up, atol=1e-5)
    assert right[-1] == pytest.approx(math.tan(math.radians(CAM.hfov_deg) / 2) * (1 - 1 / CAM.width))


@pytest.mark.parametrize("pitch", [0.0, -0.3, 0.2])
def test_backproject_floor_lies_at_zero_at_any_pitch(pitch):
    depth = floor_depth(CAM, pitch)
    pts = backproject(depth, np.array([3.0, -1.0, 0.7]), CAM, pitch=pitch)
    assert len(pts) == int((depth > 0).sum()) > 0
    np.testing.assert_allclose(pts[:, 2], 0.0, atol=1e-4)


def test_backproject_mask_stride_and_range():
    depth = np.full((CAM.height, CAM.width), 3.0, np.float32)
    depth[0, 0] = 0.0
    depth[2, 2] = 30.0
    pose = Pose2D(0.0, 0.0, 0.0)
    assert len(backproject(depth, pose, CAM)) == CAM.height * CAM.width - 2  # no hit, beyond far
    assert len(backproject(depth, pose, CAM, max_range=2.5)) == 0
    assert len(backproject(depth, pose, CAM, stride=2)) == (CAM.height // 2) * (CAM.width // 2) - 2
    mask = np.zeros(depth.shape, bool)
    mask[5, 3] = True
    ((x, y, z),) = backproject(depth, pose, CAM, mask=mask)
    right, up = pixel_offsets(CAM)
    assert (x, y, z) == pytest.approx((3.0, -3.0 * right[3], CAM.mount_height + 3.0 * up[5]), abs=1e-5)


# ---- occupancy map on hand-made depth -----------------------------------------------------------


def test_world_to_cell_of_one_point_is_that_of_the_array_path():
    """The scalar path (Python and numpy float64) gives the array path's cells, on cell boundaries too."""
    occ = OccupancyMap(CameraConfig(width=64, height=48), Pose2D(0.123, -4.56, 0.0))
    rng = np.random.default_rng(0)
    xs = np.concatenate([rng.uniform(-20, 20, 3000), rng.integers(-400, 400, 3000) * occ.resolution])
    ys = np.concatenate([rng.uniform(-20, 20, 3000), rng.integers(-400, 400, 3000) * occ.resolution + 0.025])
    iy, ix = occ.world_to_cell(xs, ys)
    for x, y, want in zip(xs.tolist(), ys.tolist(), zip(iy.tolist(), ix.tolist())):
        got = occ.world_to_cell(x, y)
        assert got == want and isinstance(got[0], np.int64) and occ.world_to_cell(np.float64(x), np.float64(y)) == want


def test_map_of_a_wall_ahead_marks_the_wall_and_the_floor_before_it():
    cam = CameraConfig(width=64, height=48)
    occ = OccupancyMap(cam, Pose2D(0.0, 0.0, 0.0), size=10.0, stride=1)
    occ.update(floor_depth(cam, wall=2.0), Pose2D(0.0, 0.0, 0.0))
    iy, ix = np.nonzero(occ.obstacle)
    x, y = occ.cell_to_world(iy, ix)
    half = 2.0 * math.tan(math.radians(cam.hfov_deg) / 2)
    assert np.all((x > 2.0) & (x < 2.05)) and y.min() < -half + 0.1 and y.max() > half - 0.1
    fy, fx = np.nonzero(occ.free)
    x, y = occ.cell_to_world(fy, fx)
    assert x.max() < 2.0 and np.all(np.abs(y) <= np.abs(x) * math.tan(math.radians(cam.hfov_deg) / 2) + 0.2)
    assert occ.is_navigable(1.0, 0.0) and not occ.is_navigable(1.9, 0.0) and not occ.is_navigable(3.0, 0.0)
    assert occ.is_navigable(3.0, 0.0, optimistic=True) and not occ.is_navigable(2.0, 0.0, optimistic=True)
    # the band between the explored floor and the unknown beyond the field of view is frontier
    assert find_frontiers(occ)


# ---- the real renderer: a 360 deg spin at the start of scene_1/00 ---------------------------------


@pytest.fixture(scope="module")
def env():
    e = make_env("smoke-v0")
    yield e
    e.close()


def spin(env, episode: str):
    obs, _ = env.reset(seed=0, options={"episode": episode})
    views = [(obs["depth"], obs["pose"])]
    for _ in range(12):
        obs, *_ = env.step(TURN_LEFT)
        views.append((obs["depth"], obs["pose"]))
    return views


@pytest.fixture(scope="module")
def spun(env):
    views = spin(env, "scene_1/00")
    occ = OccupancyMap(env.unwrapped.camera, views[0][1], stride=1)
    for depth, pose in views:
        occ.update(depth, pose)
    return env.unwrapped.w.scene, env.unwrapped.w.grid, views, occ


def rect_distance(pts: np.ndarray, rects: np.ndarray) -> np.ndarray:
    dx = np.maximum(np.maximum(rects[None, :, 0] - pts[:, None, 0], pts[:, None, 0] - rects[None, :, 2]), 0)
    dy = np.maximum(np.maximum(rects[None, :, 1] - pts[:, None, 1], pts[:, None, 1] - rects[None, :, 3]), 0)
    return np.hypot(dx, dy).min(axis=1)


def test_spin_points_floor_at_zero_and_walls_on_the_scene_walls(env, spun):
    scene, _, views, _ = spun
    walls = np.array([w.bounds for w in scene.walls])
    furniture = np.array([f.footprint for f in scene.furniture])
    n_floor = n_wall = 0
    for depth, pose in views:
        pts = backproject(depth, pose, env.unwrapped.camera)
        structure = pts[rect_distance(pts, furniture) > 0.05]  # not on furniture or the objects on it
        floor = structure[(rect_distance(structure, walls) > 0.05) & (structure[:, 2] < 0.3)]
        wall = structure[(structure[:, 2] > 0.3) & (structure[:, 2] < 2.0)]  # below the lintels
        assert np.abs(floor[:, 2]).max(initial=0) < 0.03
        assert rect_distance(wall, walls).max(initial=0) < 0.05
        n_floor, n_wall = n_floor + len(floor), n_wall + len(wall)
    assert n_floor > 5000 and n_wall > 50000


def gt_cells_near(grid, occ: OccupancyMap, pose, radius: float = 3.0):
    """GT cell indices within ``radius`` of the pose and the agent map's cells at their centres."""
    gy, gx = np.nonzero(np.ones(grid.shape, bool))
    x, y = grid.cell_to_world(gy, gx)
    near = np.hypot(x - pose[0], y - pose[1]) <= radius
    gy, gx, x, y = gy[near], gx[near], x[near], y[near]
    return gy, gx, occ.world_to_cell(x, y)


def test_spin_map_agrees_with_the_gt_navgrid_within_3m(spun):
    _, grid, views, occ = spun
    pose = views[0][1]
    gy, gx, (my, mx) = gt_cells_near(grid, occ, pose)
    blocked = ~grid.free[gy, gx]
    ours_obstacle, ours_free = occ.obstacle[my, mx], occ.free[my, mx]
    # obstacle: our obstacle cells are GT wall/furniture; seen GT boundary cells are our obstacles
    precision = (ours_obstacle & blocked).sum() / ours_obstacle.sum()
    seen_free = np.zeros(grid.shape, bool)
    seen_free[gy[ours_free], gx[ours_free]] = True
    boundary = (~grid.free & ndimage.binary_dilation(seen_free & grid.free))[gy, gx]
    recall = (boundary & ours_obstacle).sum() / boundary.sum()
    # free: GT-free cells in line of sight (no wall between) are explored free, and rarely wrongly so
    sight = grid._sees(np.full(gy.size, float(pose[0])), np.full(gy.size, float(pose[1])), *grid.cell_to_world(gy, gx))
    los_free = grid.free[gy, gx] & sight
    free_recall = (los_free & ours_free).sum() / los_free.sum()
    free_precision = (ours_free & grid.free[gy, gx]).sum() / ours_free.sum()
    print(
        f"obstacle precision {precision:.3f} recall {recall:.3f}; free recall {free_recall:.3f} "
        f"precision {free_precision:.3f}"
    )
    assert precision > 0.9 and recall > 0.8 and boundary.sum() > 100
    assert free_recall > 0.85 and free_precision > 0.98 and los_free.sum() > 2000
    # what the map calls navigable the GT robot can stand on
    nav = occ.navigable()[my, mx]
    # not 1.0: low furniture within ~1.2 m of the start is under the camera's view (blind zone)
    assert (nav & grid.navigable[gy, gx]).sum() / nav.sum() > 0.95


def test_spin_frontiers_lie_on_the_explored_boundary(spun):
    _, grid, views, occ = spun
    frontiers = find_frontiers(occ)
    assert frontiers and all(f.size >= 5 for f in frontiers)
    assert [f.size for f in frontiers] == sorted((f.size for f in frontiers), reverse=True)
    unknown = ~occ.explored & ~occ.obstacle
    for f in frontiers:
        iy, ix = f.cells.T
        assert occ.free[iy, ix].all()
        assert (unknown[iy - 1, ix] | unknown[iy + 1, ix] | unknown[iy, ix - 1] | unknown[iy, ix + 1]).all()
    assert frontier_mask(occ).sum() >= sum(f.size for f in frontiers)
    reach = reachable_area(occ, tuple(views[0][1][:2]))
    points = [approach_point(occ, f, reach) for f in frontiers]
    assert sum(p is not None for p in points) >= len(frontiers) // 2
    for p, f in zip(points, frontiers):
        if p is not None:
            # unseen furniture may stand near a frontier: GT-free, not necessarily GT-navigable
            assert occ.is_navigable(*p) and grid.free[grid.world_to_cell(*p)]
            assert min(np.hypot(*(np.array(occ.cell_to_world(*f.cells.T)) - np.array(p)[:, None]))) <= 1.0 + 1e-9


def test_frontier_of_an_explored_square_is_its_rim():
    occ = OccupancyMap(CAM, Pose2D(5.0, 5.0, 0.0), size=10.0)
    occ.explored[:] = False
    occ.explored[40:60, 40:60] = True
    (f,) = find_frontiers(occ)
    assert f.size == 4 * 19
    assert f.centroid == pytest.approx(occ.cell_to_world(49.5, 49.5))
    occ.explored[40:60, 40:43] = False
    occ.obstacle[40:60, 40:43] = True  # a seen wall on one side is no frontier
    (f,) = find_frontiers(occ)
    assert f.size == 17 + 17 + 18  # top, bottom and open right side


def room_with_a_pocket() -> OccupancyMap:
    """A walled 4 x 4 m room (10 x 10 m map, 5 cm cells), explored but for a 0.5 x 0.5 m pocket
    behind furniture in one corner; its east wall has a 1 m door onto the unknown rest of the map."""
    occ = OccupancyMap(CAM, Pose2D(5.0, 5.0, 0.0), size=10.0)
    occ.explored[:] = False
    occ.obstacle[30:111, 30] = occ.obstacle[30:111, 110] = True  # west, east walls
    occ.obstacle[30, 30:111] = occ.obstacle[110, 30:111] = True  # south, north walls
    occ.explored[31:110, 31:110] = True
    occ.obstacle[60:80, 110] = False  # the door
    occ.obstacle[91:94, 91:110] = True  # furniture along the north-east corner ...
    occ.obstacle[94:110, 91:94] = True
    occ.explored[94:104, 94:104] = False  # ... hides a 10 x 10 cell (0.25 m^2) pocket behind it
    return occ


def test_small_unknown_pockets_are_no_frontier_with_the_area_option():
    occ = room_with_a_pocket()
    plain = find_frontiers(occ)
    assert len(plain) == 2  # the pocket's rim and the door
    door = [f for f in plain if f.cells[:, 1].max() >= 109]
    assert len(door) == 1
    (f,) = find_frontiers(occ, min_unknown_area=1.5)
    assert set(map(tuple, f.cells)) == set(map(tuple, door[0].cells))  # the door survives: the map beyond it
    # the pocket counts once it is big enough: a 2 m^2 region behind the furniture
    occ.obstacle[94:110, 91:94] = False
    occ.obstacle[91:94, 91:110] = False
    occ.obstacle[91:94, 70:110] = True
    occ.obstacle[94:110, 70:73] = True
    occ.explored[94:110, 73:110] = False  # 16 x 37 cells = 1.48 m^2: still below 1.5
    assert len(find_frontiers(occ, min_unknown_area=1.5)) == 1
    occ.explored[94:110, 72] = False
    occ.obstacle[94:110, 72] = False
    occ.explored[94:110, 71] = True  # one more column: 16 x 38 cells = 1.52 m^2, a gap in the wall at 71
    occ.obstacle[94:110, 71] = False
    assert len(find_frontiers(occ, min_unknown_area=1.5)) == 2
    assert len(find_frontiers(occ, min_unknown_area=1.6)) == 1


@pytest.mark.parametrize(
    "options", [{}, {"min_unknown_area": 1.5}, {"explored_dilation_m": 0.1, "min_unknown_area": 1.5}]
)
def test_frontiers_in_the_seen_box_are_those_of_the_whole_map(options):
    """The box around the seen cells gives the clusters the whole map gives: the same room on a
    map whose edge the box reaches (so the whole map is used) has the same frontiers, cell for cell."""
    big = room_with_a_pocket()
    y0, x0 = 29, 29
    tight = big.copy()  # the room's box touches this map's west, south and north edges
    tight.explored, tight.obstacle = big.explored[y0:112, x0:160].copy(), big.obstacle[y0:112, x0:160].copy()
    tight.origin = (big.origin[0] + x0 * big.resolution, big.origin[1] + y0 * big.resolution)
    whole = (slice(0, tight.shape[0]), slice(0, tight.shape[1]))
    assert _seen_box(tight, 1.5, 0.1) == whole and _seen_box(big, 1.5, 0.1) != (slice(0, 200), slice(0, 200))
    expected, got = find_frontiers(tight, **options), find_frontiers(big, **options)
    assert len(got) == len(expected) >= 1
    for g, e in zip(got, expected):
        assert np.array_equal(g.cells, e.cells + (y0, x0))
        assert g.centroid == pytest.approx(e.centroid, abs=1e-9)
    assert np.array_equal(frontier_mask(big, **options)[y0:112, x0:160], frontier_mask(tight, **options))


def test_explored_dilation_closes_one_cell_gaps_along_walls():
    occ = OccupancyMap(CAM, Pose2D(5.0, 5.0, 0.0), size=10.0)
    occ.explored[:] = False
    occ.obstacle[30:111, 30] = occ.obstacle[30:111, 110] = True
    occ.obstacle[30, 30:111] = occ.obstacle[110, 30:111] = True
    occ.explored[32:109, 32:109] = True  # rays stopped one cell short of every wall: a 1-cell unknown gap
    assert find_frontiers(occ)  # the gap rims the whole room as frontier
    assert find_frontiers(occ, explored_dilation_m=0.1) == []
    assert find_frontiers(occ, min_unknown_area=1.0) == []  # the gap is a small region too (312 cells, 0.78 m^2)
    mask = frontier_mask(occ, explored_dilation_m=0.1)
    assert not mask.any()
    # the dilation never crosses a wall: explored up to a 1-cell wall, nothing leaks to its far side
    occ.explored[31:110, 31:110] = True
    assert find_frontiers(occ, explored_dilation_m=0.1) == []
    assert not filtered_explored(occ, explored_dilation_m=0.1)[29, 31:110].any()
    # the dilation never covers obstacles, and a real opening still gives a frontier
    occ.obstacle[60:80, 110] = False
    (f,) = find_frontiers(occ, explored_dilation_m=0.1, min_unknown_area=1.5)
    assert f.cells[:, 1].min() >= 107 and not occ.obstacle[f.cells[:, 0], f.cells[:, 1]].any()


# ---- path following ------------------------------------------------------------------------------


def test_follower_reached_and_unreachable_on_a_hand_made_map():
    occ = OccupancyMap(CAM, Pose2D(5.0, 5.0, 0.0), size=10.0)
    ty, tx = occ.world_to_cell(7.0, 5.0)
    occ.obstacle[ty - 10 : ty + 11, tx - 10 : tx + 11] = True
    occ.obstacle[ty - 8 : ty + 9, tx - 8 : tx + 9] = False  # a closed box around the target
    occ.explored[ty - 8 : ty + 9, tx - 8 : tx + 9] = True
    follower = PathFollower(occ)
    assert follower.step(Pose2D(5.0, 5.0, 0.0), (7.0, 5.0)).status == UNREACHABLE
    assert follower.step(Pose2D(5.0, 5.0, 0.0), (5.1, 5.0)).status == REACHED
    step = PathFollower(occ).step(Pose2D(5.0, 5.0, math.pi), (5.0, 6.0))
    assert step.action == TURN_RIGHT and step.status == "moving"  # facing -x, the target is to the right


def crossing_target(env, start, distance: float = 3.0):
    """A GT-reachable point ``distance`` away whose straight line from ``start`` crosses furniture."""
    grid, scene = env.unwrapped.w.grid, env.unwrapped.w.scene
    main = grid.largest_component()
    t = np.linspace(0, 1, 100)
    for k in range(12):
        a = k * math.pi / 6
        target = (float(start[0]) + distance * math.cos(a), float(start[1]) + distance * math.sin(a))
        iy, ix = grid.world_to_cell(*target)
        if not (0 <= iy < grid.shape[0] and 0 <= ix < grid.shape[1] and main[iy, ix]):
            continue
        line = np.stack([start[0] + (target[0] - start[0]) * t, start[1] + (target[1] - start[1]) * t], 1)
        for f in scene.furniture:
            x0, y0, x1, y1 = f.footprint
            if ((line[:, 0] > x0) & (line[:, 0] < x1) & (line[:, 1] > y0) & (line[:, 1] < y1)).any():
                return target
    return None


def test_follower_drives_around_furniture_in_the_real_env(env):
    """From a smoke start, to a point 3 m away whose straight line crosses a furniture piece."""
    for episode in env.unwrapped.episodes:
        views = spin(env, episode)
        start = views[0][1]
        target = crossing_target(env, start)
        if target is not None:
            break
    else:
        pytest.fail("no smoke start has furniture between it and a reachable point 3 m away")
    grid = env.unwrapped.w.grid
    occ = OccupancyMap(env.unwrapped.camera, start)
    for depth, pose in views:
        occ.update(depth, pose)
    follower = PathFollower(occ)
    obs = {"depth": views[-1][0], "pose": views[-1][1]}
    collisions = 0
    for _ in range(60):
        step = follower.step(obs["pose"], target, radius=0.3)
        if step.action is None:
            break
        obs, _, _, _, info = env.step(step.action)
        collisions += info["collided"]
        occ.update(obs["depth"], obs["pose"])
    assert step.status == REACHED and collisions <= 2
    assert math.hypot(obs["pose"][0] - target[0], obs["pose"][1] - target[1]) <= 0.3
    assert grid.is_navigable(float(obs["pose"][0]), float(obs["pose"][1]))


def test_incremental_clearance_equals_a_fresh_distance_transform():
    rng = np.random.default_rng(3)
    occ = OccupancyMap(CameraConfig(width=160, height=120), Pose2D(0.0, 0.0, 0.0), size=6.0)
    occ.navigable(optimistic=True)  # builds the clearance once; later obstacles update it in place
    for _ in range(5):
        iy, ix = rng.integers(0, occ.shape[0], 40), rng.integers(0, occ.shape[1], 40)
        occ._add_obstacles(iy, ix)
        incremental = occ.navigable(optimistic=True).copy()
        occ._cache.clear()
        assert np.array_equal(incremental, occ.navigable(optimistic=True))
    assert not incremental.all() and incremental.any()


def _full_mask_before(follower: PathFollower, robot: tuple[float, float]) -> np.ndarray:
    """The follower's mask as it was computed over the whole map (main at 0ec14b3)."""
    occ = follower.map
    mask = occ.navigable(follower.optimistic).copy()
    iy, ix = occ.world_to_cell(*robot)
    y0, y1, x0, x1 = max(iy - 2, 0), iy + 3, max(ix - 2, 0), ix + 3
    near = np.hypot(*np.mgrid[y0 - iy : y1 - iy, x0 - ix : x1 - ix]) <= 2
    block = mask[y0:y1, x0:x1]
    block |= near[: block.shape[0], : block.shape[1]] & ~occ.obstacle[y0:y1, x0:x1]
    return mask


def _still_clear_before(follower: PathFollower, full: np.ndarray) -> bool:
    """The follower's check of its remaining plan as it was, vectorised over ``full`` (main at 0ec14b3),
    with the corner rule added since."""
    occ = follower.map
    angles = np.array(follower.plan) * (2 * math.pi / 12)
    ends = np.array(follower._at) + np.cumsum(0.25 * np.stack([np.cos(angles), np.sin(angles)], 1), axis=0)
    starts = np.vstack([follower._at, ends[:-1]])
    n = math.ceil(0.25 / (occ.resolution / 2))
    t = np.arange(1, n + 1)[None, :, None] / n
    pts = starts[:, None, :] + (ends - starts)[:, None, :] * t
    iy, ix = occ.world_to_cell(pts[..., 0], pts[..., 1])
    if not (occ.inside(iy, ix).all() and full[iy, ix].all()):
        return False
    sy, sx = occ.world_to_cell(*follower._at)
    path_y, path_x = np.concatenate([[sy], iy.ravel()]), np.concatenate([[sx], ix.ravel()])
    return not squeezes(path_y[None], path_x[None], full).any()


def test_follower_window_mask_and_plan_check_agree_with_the_whole_map_mask():
    rng = np.random.default_rng(5)
    occ = OccupancyMap(CAM, Pose2D(2.0, 2.0, 0.0), size=4.0)
    h, w = occ.shape
    agreed_clear = agreed_blocked = 0
    for trial in range(300):
        occ.obstacle[:] = ndimage.binary_dilation(rng.random(occ.shape) < 0.0005, iterations=int(rng.integers(0, 3)))
        occ.explored[:] = rng.random(occ.shape) < 0.995
        occ._cache.clear()
        follower = PathFollower(occ, optimistic=bool(trial % 2))
        ry, rx = int(rng.integers(0, h)), int(rng.integers(0, w))
        if trial % 3 == 0:  # the robot on the map's rim, or just beyond it
            ry, rx = int(rng.choice([-2, -1, 0, 1, h - 2, h - 1, h, h + 1])), int(rng.choice([0, 1, w - 1, w]))
        robot = tuple(float(v) for v in occ.cell_to_world(ry + rng.random() - 0.5, rx + rng.random() - 0.5))
        if trial % 4 == 1:  # on a cell corner: samples along the axes run on cell edges
            robot = tuple(float(v) for v in occ.cell_to_world(ry - 0.5, rx - 0.5))
        if trial % 3 == 2:  # obstacles 3-5 cells away: the robot stands where only its 2-cell disk lets it go
            cy, cx = occ.world_to_cell(*robot)
            for dy, dx in rng.integers(-5, 6, (3, 2)):
                if 9 <= dy * dy + dx * dx <= 25 and occ.inside(cy + dy, cx + dx):
                    occ.obstacle[cy + dy, cx + dx] = True
            occ._cache.clear()
        full = _full_mask_before(follower, robot)
        y0, x0 = int(rng.integers(0, h)), int(rng.integers(0, w))
        rows, cols = slice(y0, int(rng.integers(y0 + 1, h + 1))), slice(x0, int(rng.integers(x0 + 1, w + 1)))
        assert np.array_equal(follower._mask(robot, rows, cols), full[rows, cols])
        follower._at, follower.plan = robot, [int(k) for k in rng.integers(0, 12, int(rng.integers(1, 4)))]
        ok = _still_clear_before(follower, full)
        assert follower._still_clear() == ok
        agreed_clear, agreed_blocked = agreed_clear + ok, agreed_blocked + (not ok)
    assert agreed_clear and agreed_blocked


def test_follower_goal_cells_are_those_of_the_whole_window():
    rng = np.random.default_rng(11)
    occ = OccupancyMap(CAM, Pose2D(2.0, 2.0, 0.0), size=4.0)
    follower, (h, w), found = PathFollower(occ), occ.shape, 0
    for _ in range(200):
        y0, x0 = int(rng.integers(0, h)), int(rng.integers(0, w))
        rows, cols = slice(y0, int(rng.integers(y0 + 1, h + 1))), slice(x0, int(rng.integers(x0 + 1, w + 1)))
        target = tuple(
            float(v) for v in occ.cell_to_world(rng.uniform(y0 - 8, rows.stop + 8), rng.uniform(x0 - 8, cols.stop + 8))
        )
        if rng.random() < 0.3:  # on a cell corner
            target = tuple(
                float(v) for v in occ.cell_to_world(int(rng.integers(0, h)) - 0.5, int(rng.integers(0, w)) - 0.5)
            )
        radius = float(rng.choice([0.0, 0.03, 0.2, 0.25, rng.uniform(0, 1.5)]))
        gx, gy = occ.cell_to_world(np.arange(rows.start, rows.stop)[:, None], np.arange(cols.start, cols.stop)[None, :])
        whole = np.hypot(gx - target[0], gy - target[1]) <= radius - occ.resolution / math.sqrt(2)  # main's test
        assert np.array_equal(follower._goal_cells(rows, cols, target, radius), whole)
        found += bool(whole.any())
    assert found > 40  # windows that hold goal cells were compared, not only empty ones
