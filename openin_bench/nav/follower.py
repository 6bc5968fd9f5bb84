"""Turn a target point into the next discrete action on the agent's own ``OccupancyMap``.

Plans with ``lattice.plan_moves`` (fewest 0.25 m moves along 30 deg headings). Unknown cells
are **optimistically traversable** by default: a target at or beyond a frontier is reachable,
and the plan is checked against the map every step and redone when newly seen obstacles cut
it, when the robot is not where the plan put it (a turn offset or a bump), or when the target
changes. Planning is limited to the box around everything seen, the robot and the target plus
a margin, so an unreachable target does not flood the whole map. A forward move that stops
short marks an obstacle just ahead (a bump), so the next plan avoids the spot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..vocab import FORWARD_STEP_M, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT, TURN_STEP_RAD
from ..types import Pose2D
from .grid_kernels import bounding_box
from .lattice import HEADINGS, plan_moves
from .lattice_kernel import plan_is_clear
from .mapping import OccupancyMap
from .pointcloud import as_pose

MOVING, REACHED, UNREACHABLE = "moving", "reached", "unreachable"
DEVIATION_M = 0.02  # farther than this from where the plan put the robot: replan
_ANGLES = np.arange(HEADINGS) * (2 * math.pi / HEADINGS)
_MOVES = FORWARD_STEP_M * np.stack([np.cos(_ANGLES), np.sin(_ANGLES)], 1)  # one forward move per heading


@dataclass(frozen=True)
class FollowStep:
    """The next action (None once reached or unreachable) and the status."""

    action: int | None
    status: str


class PathFollower:
    """Drives the robot to a world point; call ``step`` once per env step, after the map update."""

    def __init__(self, occupancy: OccupancyMap, optimistic: bool = True, margin: float = 1.0, max_moves: int = 400):
        self.map = occupancy
        self.optimistic = optimistic
        self.margin = margin
        self.max_moves = max_moves
        self.plan: list[int] | None = None  # remaining heading indices
        self._at: tuple[float, float] | None = None  # where the remaining plan starts
        self._goal: tuple[float, float, float] | None = None  # (x, y, radius) the plan is for
        n = math.ceil(FORWARD_STEP_M / (occupancy.resolution / 2))
        self._samples = np.arange(1, n + 1) / n  # fractions of a move where the plan check samples it
        self._forward_from: tuple[float, float, float] | None = None  # pose before the last forward move

    def step(self, pose: Pose2D | np.ndarray, target: tuple[float, float], radius: float = 0.25) -> FollowStep:
        """Next action towards ``target``; REACHED once within ``radius`` of it."""
        pose = as_pose(pose)
        self._record_bump(pose)
        if math.hypot(pose.x - target[0], pose.y - target[1]) <= radius:
            return FollowStep(None, REACHED)
        goal = (float(target[0]), float(target[1]), float(radius))
        if (
            self.plan is None
            or goal != self._goal
            or math.hypot(pose.x - self._at[0], pose.y - self._at[1]) > DEVIATION_M
            or not self._still_clear()
        ):
            self._replan(pose, goal)
        if not self.plan:  # None: no path; []: the plan ends here but the target is not within radius
            return FollowStep(None, UNREACHABLE)
        heading = self.plan[0] * 2 * math.pi / HEADINGS
        error = math.remainder(heading - pose.yaw, 2 * math.pi)
        if abs(error) > TURN_STEP_RAD / 2:
            return FollowStep(TURN_LEFT if error > 0 else TURN_RIGHT, MOVING)
        self.plan.pop(0)
        self._at = (self._at[0] + FORWARD_STEP_M * math.cos(heading), self._at[1] + FORWARD_STEP_M * math.sin(heading))
        self._forward_from = (pose.x, pose.y, pose.yaw)
        return FollowStep(MOVE_FORWARD, MOVING)

    def _record_bump(self, pose: Pose2D) -> None:
        """A forward move that covered less than its step hit something just ahead of the robot."""
        if self._forward_from is None:
            return
        x, y, yaw = self._forward_from
        self._forward_from = None
        if math.hypot(pose.x - x, pose.y - y) < FORWARD_STEP_M - 1e-3:
            ahead = self.map.robot_radius + self.map.resolution
            self.map.mark_obstacle(pose.x + ahead * math.cos(yaw), pose.y + ahead * math.sin(yaw))

    def _mask(self, robot: tuple[float, float], rows: slice, cols: slice) -> np.ndarray:
        """Where plans may go, in the window ``rows`` x ``cols``: navigable cells, plus a 2-cell disk of
        non-obstacle cells around the robot (it stands there, so it may leave a spot the inflated map
        calls too close)."""
        occ = self.map
        mask = occ.navigable(self.optimistic)[rows, cols].copy()
        ry, rx = occ.world_to_cell(*robot)
        y0, y1 = max(ry - 2, rows.start), min(ry + 3, rows.stop)
        x0, x1 = max(rx - 2, cols.start), min(rx + 3, cols.stop)
        if y0 < y1 and x0 < x1:
            iy, ix = np.mgrid[y0:y1, x0:x1]
            mask[y0 - rows.start : y1 - rows.start, x0 - cols.start : x1 - cols.start] |= self._near(ry, rx, iy, ix)
        return mask

    def _near(self, ry: int, rx: int, iy: np.ndarray, ix: np.ndarray) -> np.ndarray:
        """Whether cells (iy, ix) of the map lie in the robot's 2-cell disk and are no obstacle."""
        return ((iy - ry) ** 2 + (ix - rx) ** 2 <= 4) & ~self.map.obstacle[iy, ix]

    def _window(self, robot: tuple[float, float], target: tuple[float, float]) -> tuple[slice, slice]:
        """The box around seen cells, robot and target, grown by ``margin``."""
        occ = self.map
        r0, r1, c0, c1 = bounding_box(occ.explored, occ.obstacle)  # never empty: the robot's footprint is explored
        ry, rx = occ.world_to_cell(*robot)
        ty, tx = occ.world_to_cell(*target)
        pad = math.ceil(self.margin / occ.resolution)
        h, w = occ.shape
        y0, y1 = max(min(r0, ry, ty) - pad, 0), min(max(r1, ry, ty) + pad + 1, h)
        x0, x1 = max(min(c0, rx, tx) - pad, 0), min(max(c1, rx, tx) + pad + 1, w)
        return slice(y0, y1), slice(x0, x1)

    def _replan(self, pose: Pose2D, goal: tuple[float, float, float]) -> None:
        occ = self.map
        tx, ty, radius = goal
        rows, cols = self._window((pose.x, pose.y), (tx, ty))
        inside = self._goal_cells(rows, cols, (tx, ty), radius)
        lx, ly = occ.to_local(pose.x, pose.y)
        start = (lx - cols.start * occ.resolution, ly - rows.start * occ.resolution)
        mask = self._mask((pose.x, pose.y), rows, cols)
        self.plan = plan_moves(mask, occ.resolution, start, inside, FORWARD_STEP_M, self.max_moves)
        self._at = (pose.x, pose.y)
        self._goal = goal

    def _goal_cells(self, rows: slice, cols: slice, target: tuple[float, float], radius: float) -> np.ndarray:
        """The window's cells wholly within ``radius`` of ``target`` (ending anywhere in one is
        "reached"): centres within radius less half a cell diagonal, tested in the box around the
        target grown by 2 cells (every cell beyond it is farther by a whole cell)."""
        occ = self.map
        reach = radius - occ.resolution / math.sqrt(2)
        inside = np.zeros((rows.stop - rows.start, cols.stop - cols.start), dtype=bool)
        lo_y, lo_x = occ.world_to_cell(target[0] - reach, target[1] - reach)
        hi_y, hi_x = occ.world_to_cell(target[0] + reach, target[1] + reach)
        y0, y1 = max(int(lo_y) - 2, rows.start), min(int(hi_y) + 3, rows.stop)
        x0, x1 = max(int(lo_x) - 2, cols.start), min(int(hi_x) + 3, cols.stop)
        if y0 < y1 and x0 < x1:
            gx, gy = occ.cell_to_world(np.arange(y0, y1)[:, None], np.arange(x0, x1)[None, :])
            box = np.hypot(gx - target[0], gy - target[1]) <= reach
            inside[y0 - rows.start : y1 - rows.start, x0 - cols.start : x1 - cols.start] = box
        return inside

    def _still_clear(self) -> bool:
        """Whether every remaining move still avoids non-navigable cells of the current map."""
        occ = self.map
        if not self.plan:
            return False
        ry, rx = occ.world_to_cell(*self._at)
        return plan_is_clear(
            float(self._at[0]),
            float(self._at[1]),
            np.array(self.plan, dtype=np.int64),
            _MOVES,
            self._samples,
            float(occ.origin[0]),
            float(occ.origin[1]),
            float(occ.resolution),
            occ.navigable(self.optimistic),
            occ.obstacle,
            int(ry),
            int(rx),
        )
