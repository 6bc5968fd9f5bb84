"""The action-lattice planner the oracle and the agents' follower use, and its compiled kernel."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from lattice_reference import plan_moves_reference
from scipy import ndimage

from openin_bench.nav.lattice import plan_moves
from openin_bench.nav.lattice_kernel import plan_is_clear
from openin_bench.nav.navgrid import NavGrid
from openin_bench.scenes.io import load_scene
from openin_bench.types import Pose2D

RES = 0.05


def follow(grid: NavGrid, start: Pose2D, plan: list[int]) -> tuple[Pose2D, bool]:
    pose, hit_any = start, False
    for k in plan:
        pose, hit = grid.move(Pose2D(pose.x, pose.y, k * math.pi / 6), 0.25)
        hit_any |= hit
    return pose, hit_any


def test_straight_line_takes_the_fewest_moves():
    grid = NavGrid.from_masks(np.ones((40, 200), dtype=bool), RES, 0.18)
    goal = np.zeros(grid.shape, dtype=bool)
    goal[:, 160:] = True  # x >= 8.0
    start = Pose2D(1.025, 1.025, 0.0)
    plan = plan_moves(grid.navigable, RES, (start.x, start.y), goal)
    assert plan is not None and len(plan) == math.ceil((8.0 - 1.025) / 0.25)
    end, hit = follow(grid, start, plan)
    assert not hit and goal[grid.world_to_cell(end.x, end.y)]


def test_plan_goes_through_a_door_without_colliding_and_none_when_sealed():
    free = np.ones((80, 160), dtype=bool)
    free[:, 78:82] = False
    free[10:30, 78:82] = True  # a 1 m door near the bottom
    grid = NavGrid.from_masks(free, RES, 0.18)
    goal = np.zeros(grid.shape, dtype=bool)
    goal[60:70, 140:150] = True
    start = Pose2D(0.6, 3.4, 0.0)
    plan = plan_moves(grid.navigable, RES, (start.x, start.y), goal)
    end, hit = follow(grid, start, plan)
    assert not hit and goal[grid.world_to_cell(end.x, end.y)]
    field = grid.distance_field(goal)
    assert 0.25 * len(plan) <= grid.geodesic_distance(start.x, start.y, field) * 1.08 + 0.25
    free[10:30, 78:82] = False
    sealed = NavGrid.from_masks(free, RES, 0.18)
    assert plan_moves(sealed.navigable, RES, (start.x, start.y), goal) is None


def test_no_plan_squeezes_between_two_blocks_meeting_at_a_corner():
    free = np.ones((20, 20), dtype=bool)
    free[:10, 10:] = False
    free[10:, :10] = False  # free squares bottom-left and top-right touch only at a corner
    start, goal = (0.15, 0.15), np.zeros((20, 20), dtype=bool)
    goal[12:, 12:] = True
    assert plan_moves(free, RES, start, goal) is None
    assert plan_moves_reference(free, RES, start, goal, corner_rule=False)  # the old rule squeezed through
    free[9, 10] = True  # one side cell open: the corner passes
    grid = NavGrid.from_masks(free, RES, 0.01)
    plan = plan_moves(grid.navigable, RES, start, goal)
    end, hit = follow(grid, Pose2D(*start, 0.0), plan)
    assert not hit and goal[grid.world_to_cell(end.x, end.y)]


def test_plan_check_fails_a_move_that_squeezes_between_two_blocks_meeting_at_a_corner():
    navigable = np.ones((20, 20), dtype=bool)
    navigable[:10, 10:] = False
    navigable[10:, :10] = False
    obstacle = ~navigable
    diagonal = 0.25 * np.array([[math.cos(math.pi / 4), math.sin(math.pi / 4)]])
    t = np.arange(1, 11) / 10

    def clear(robot_cell=(-99, -99)) -> bool:
        return plan_is_clear(0.4, 0.4, np.array([0]), diagonal, t, 0.0, 0.0, RES, navigable, obstacle, *robot_cell)

    assert not clear()
    obstacle[9, 10] = False
    assert not clear()  # an unknown side cell is no way through ...
    assert clear(robot_cell=(8, 9))  # ... unless it lies within 2 cells of the robot's
    navigable[9, 10] = True
    assert clear()


# ---- the compiled kernel against the numpy planner it replaced ------------------------------


def _random_case(rng: np.random.Generator, trial: int):
    h, w = (int(v) for v in rng.integers(5, 90, 2))
    navigable = rng.random((h, w)) > rng.uniform(0, 0.4)
    if trial % 2:
        navigable = ndimage.binary_opening(navigable)  # corridors and rooms rather than salt
    res = (0.05, 0.1, 0.04)[trial % 3]
    start = (rng.uniform(-0.1, w * res + 0.1), rng.uniform(-0.1, h * res + 0.1))  # may lie outside
    if trial % 5 == 0:  # exactly on cell edges
        start = (round(start[0] / res) * res, round(start[1] / res) * res)
    gy, gx = np.mgrid[0:h, 0:w]
    goal = np.hypot(gy - rng.uniform(0, h), gx - rng.uniform(0, w)) <= rng.uniform(0.5, 8)
    return navigable, res, start, goal, float(rng.choice([0.25, 0.3])), int(rng.choice([400, 3, 10]))


def test_kernel_matches_the_numpy_planner_on_random_grids():
    rng = np.random.default_rng(7)
    outcomes, cornered = set(), 0
    for trial in range(150):
        navigable, res, start, goal, step, max_moves = _random_case(rng, trial)
        expected = plan_moves_reference(navigable, res, start, goal, step, max_moves)
        assert plan_moves(navigable, res, start, goal, step, max_moves) == expected, trial
        outcomes.add("none" if expected is None else "here" if not expected else "path")
        cornered += expected != plan_moves_reference(navigable, res, start, goal, step, max_moves, corner_rule=False)
    assert outcomes == {"none", "here", "path"}  # every kind of answer was compared
    assert cornered  # and grids where the corner rule changes the plan


def test_kernel_matches_the_numpy_planner_on_a_home_and_on_an_agents_maps():
    """The oracle's input (scene_1's grid, goal regions of its carriers) and five plans vlfm made on
    its own map on smoke-v0 (``data/vlfm_plans.npz``, windows of the follower's mask)."""
    scene = load_scene(Path(__file__).parents[1] / "scenes" / "scene_1.json")
    grid = NavGrid.from_scene(scene)
    rng = np.random.default_rng(3)
    free_cells = np.argwhere(grid.navigable)
    for carrier in scene.carriers[:4]:
        goal = grid.goal_region([carrier.footprint], 1.0)
        iy, ix = free_cells[rng.integers(len(free_cells))]
        start = ((ix + rng.random()) * grid.resolution, (iy + rng.random()) * grid.resolution)
        expected = plan_moves_reference(grid.navigable, grid.resolution, start, goal)
        assert plan_moves(grid.navigable, grid.resolution, start, goal) == expected
    recorded = np.load(Path(__file__).with_name("data") / "vlfm_plans.npz")
    for i in range(5):
        navigable, goal, start = recorded[f"navigable_{i}"], recorded[f"goal_{i}"], tuple(recorded[f"start_{i}"])
        expected = plan_moves_reference(navigable, RES, start, goal)
        assert expected
        assert plan_moves(navigable, RES, start, goal) == expected
        padded = np.zeros((navigable.shape[0] + 4, navigable.shape[1] + 6), bool)
        padded[2:-2, 3:-3] = navigable  # a strided view, as the follower passes its window
        assert plan_moves(padded[2:-2, 3:-3], RES, start, goal) == expected
