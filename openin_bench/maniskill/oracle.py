"""``OracleDriver``: the privileged reference policy of ``OpenINNav-MS-v0``.

The continuous counterpart of ``agents.reference.OracleAgent``: at each goal it plans the
any-angle shortest path (``NavGrid.any_angle_path``) into the goal region on a grid inflated
for Fetch plus a margin, turns toward the next waypoint and drives, and stops once the base
stands inside the goal region (the harness's test, ``GoalState.inside``).
"""

from __future__ import annotations

import math

import numpy as np

from ..nav.navgrid import NavGrid
from .scene_builder import FETCH_RADIUS

PLAN_RADIUS = FETCH_RADIUS + 0.05  # m: the path keeps 5 cm between Fetch's base and any corner
REACHED = 0.15  # m: a waypoint this close is passed
TURN_GAIN = 2.0  # turn command per radian of heading error (fraction of the top turn rate)
DRIVE_CONE = 0.3  # rad: drive only when the heading error is below this


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


class OracleDriver:
    """``act()`` returns the next action of ``env`` (an ``OpenINNavMSEnv``, wrapped or not)."""

    privileged = True

    def __init__(self, env):
        self.env = env.unwrapped
        self._grid: NavGrid | None = None
        self._goal = None
        self._path: list[tuple[float, float]] = []

    def _plan(self) -> list[tuple[float, float]]:
        """Waypoints to the goal region, ending at the centre of a region cell (the path's own end is
        on a cell's rim); on the benchmark's own grid when Fetch's clearance closes every way."""
        env, pose = self.env, self.env.pose
        if self._grid is None or self._grid.shape != env.grid.shape:
            self._grid = NavGrid.from_scene(env.scene_builder.home, robot_radius=PLAN_RADIUS)
        for grid in (self._grid, env.grid):
            target = env.goal.region & grid.navigable
            try:
                path = grid.any_angle_path(pose.x, pose.y, target)
            except ValueError:
                continue
            cells = np.argwhere(target)
            centres = (cells[:, ::-1] + 0.5) * grid.resolution
            end = centres[np.argmin(np.hypot(*(centres - path[-1]).T))]
            return path[1:] + [(float(end[0]), float(end[1]))]
        raise RuntimeError(f"goal {env.goal.spec.index} is unreachable from ({pose.x:.2f}, {pose.y:.2f})")

    def act(self, observation=None) -> np.ndarray:
        env, pose = self.env, self.env.pose
        if env.goal.inside(pose):
            return env.make_action(stop=True)
        if env.goal is not self._goal:
            self._goal, self._path = env.goal, self._plan()
        while len(self._path) > 1 and math.dist(self._path[0], (pose.x, pose.y)) < REACHED:
            self._path.pop(0)
        tx, ty = self._path[0]
        error = _wrap(math.atan2(ty - pose.y, tx - pose.x) - pose.yaw)
        distance = math.hypot(tx - pose.x, ty - pose.y)
        forward = min(1.0, 2.0 * distance) * math.cos(error) if abs(error) < DRIVE_CONE else 0.0
        return env.make_action(forward=forward, turn=float(np.clip(TURN_GAIN * error, -1.0, 1.0)))
