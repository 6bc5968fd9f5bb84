"""The harness's bookkeeping of the goal in progress: region, geodesic field, facts so far."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..nav.navgrid import NavGrid
from ..perception.pixel_stats import pixel_counts
from ..types import Goal, GoalRecord, Pose2D, Rect, SmallObject, Vec2

MIN_SEEN_PIXELS = 20  # a target counts as seen once this many of its pixels were in view


def footprint(obj: SmallObject) -> Rect:
    """The square around an object's bounding circle."""
    x, y, _ = obj.position
    r = obj.radius
    return (x - r, y - r, x + r, y + r)


@dataclass
class GoalState:
    spec: Goal
    grid: NavGrid
    region: np.ndarray  # the goal region (DESIGN.md section 4)
    field: np.ndarray  # 8-connected Dijkstra metres to the region (distance_to_goal)
    distractor_region: np.ndarray  # the same around same-category non-targets
    start: Pose2D
    shortest_length: float  # any-angle geodesic from start to the region (SPL's l)
    steps: int = 0
    path_length: float = 0.0
    seen: bool = False
    trajectory: list[Vec2] = field(default_factory=list)
    # (a frame's ids, the targets' indices in them): recomputed only when a frame brings other ids
    _targets_in: tuple = field(default=(None, ()), repr=False, compare=False)

    def _cell(self, pose: Pose2D) -> tuple[int, int]:
        return self.grid.world_to_cell(pose.x, pose.y)

    def inside(self, pose: Pose2D) -> bool:
        iy, ix = self._cell(pose)
        h, w = self.region.shape
        return 0 <= iy < h and 0 <= ix < w and bool(self.region[iy, ix])

    def distance(self, pose: Pose2D) -> float:
        return self.grid.geodesic_distance(pose.x, pose.y, self.field)

    def observe(self, ids: tuple[str, ...], runs: np.ndarray) -> None:
        """Note whether a target is in a view (for the never-seen failure cause): the view's scene
        ``ids`` and its instance map's ``pixel_stats.row_runs``."""
        if self.seen:
            return
        if self._targets_in[0] is not ids:
            self._targets_in = (ids, [i for i, sid in enumerate(ids) if sid in self.spec.target_ids])
        indices = self._targets_in[1]
        if indices:
            counts = pixel_counts(runs, len(ids))
            self.seen = bool(counts[np.array(indices) + 1].max() >= MIN_SEEN_PIXELS)

    def finish(self, pose: Pose2D, stop_called: bool) -> GoalRecord:
        success = stop_called and self.inside(pose)
        if success:
            failure = None
        elif stop_called:
            iy, ix = self._cell(pose)
            near_distractor = bool(self.distractor_region[iy, ix]) if self.grid.is_navigable(pose.x, pose.y) else False
            failure = "wrong_instance" if near_distractor else "stopped_elsewhere"
        else:
            failure = "out_of_steps" if self.seen else "never_seen"
        return GoalRecord(
            index=self.spec.index,
            kind=self.spec.kind,
            modality=self.spec.modality,
            success=success,
            stop_called=stop_called,
            steps=self.steps,
            path_length=round(self.path_length, 4),
            shortest_length=round(self.shortest_length, 4),
            failure=failure,
            start=self.start,
            end=pose,
            trajectory=tuple(self.trajectory),
        )


@dataclass(frozen=True, eq=False)
class GoalRegions:
    """What a goal's bookkeeping needs that does not depend on where it starts: the same for every
    agent run on an episode (``World.goal_regions`` keeps them); shared, so never written (the
    compiled planners take them as writable arrays, so they are not flagged read-only)."""

    region: np.ndarray  # the goal region (DESIGN.md section 4)
    field: np.ndarray  # 8-connected Dijkstra metres to the region (distance_to_goal)
    distractor_region: np.ndarray  # the same around same-category non-targets


def goal_regions(spec: Goal, objects: tuple[SmallObject, ...], grid: NavGrid, success_distance: float) -> GoalRegions:
    """The regions and the Dijkstra field (distance_to_goal) of a goal."""
    targets = [o for o in objects if o.id in spec.target_ids]
    categories = {o.category for o in targets}
    distractors = [o for o in objects if o.category in categories and o.id not in spec.target_ids]
    region = grid.goal_region([footprint(o) for o in targets], success_distance)
    # distance_to_goal keeps the Dijkstra field: one solve answers every step in O(1), where the
    # any-angle value costs a path search per query. SPL's l is the any-angle geodesic (DESIGN.md 4).
    field_ = grid.distance_field(region)
    distractor = (
        grid.goal_region([footprint(o) for o in distractors], success_distance)
        if distractors
        else np.zeros_like(region)
    )
    return GoalRegions(region, field_, distractor)


def start_goal(spec: Goal, regions: GoalRegions, grid: NavGrid, pose: Pose2D) -> GoalState:
    """A goal begun at ``pose``: its ``regions`` and the any-angle shortest length from there (SPL's l)."""
    if not math.isfinite(grid.geodesic_distance(pose.x, pose.y, regions.field)):
        raise RuntimeError(f"goal {spec.index} ({spec.instruction!r}) is unreachable from the start pose")
    return GoalState(
        spec=spec,
        grid=grid,
        region=regions.region,
        field=regions.field,
        distractor_region=regions.distractor_region,
        start=pose,
        shortest_length=grid.any_angle_distance(pose.x, pose.y, regions.region, regions.field),
        trajectory=[(round(pose.x, 3), round(pose.y, 3))],
    )
