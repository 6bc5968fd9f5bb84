"""The action-lattice planner the oracle follows."""

from __future__ import annotations

import math

import numpy as np

from openin_bench.nav.lattice import plan_moves
from openin_bench.nav.navgrid import NavGrid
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
