"""VLFM-like baseline (Yokoyama et al., "VLFM: Vision-Language Frontier Maps", ICRA 2024).

Follows the released code, bdaiinstitute/vlfm (files cited per point), adapted to this
benchmark's simulated perception (DESIGN.md sections 6 and 8):

- **Category only, text only.** VLFM navigates to a semantic category named in text. Each goal's
  instruction is parsed by the offline language model to categories ("the yellow bottle" ->
  "bottle"; a demand -> the categories that serve it); colour and carrier are dropped. An
  image-only goal gives no text, hence no category: the agent just explores (value 0 everywhere)
  until no frontier is left or the step budget runs out.
- **No memory between goals.** Every goal starts from an empty occupancy map, value map and
  object map, with a 360 deg spin of 12 turns of 30 deg (``vlfm/policy/habitat_policies.py``
  ``HabitatMixin._initialize``; ``BaseObjectNavPolicy._reset`` clears the maps per episode).
- **Value signal (the stand-in).** VLFM scores a whole frame by BLIP-2's image-text matching of
  the RGB against "Seems like there is a <target> ahead." (``itm_policy.py``
  ``BaseITMPolicy._update_value_map``, ``VLFMConfig.text_prompt``): scene context, not object
  identity. We have no pixels a text model can read, so our stand-in scores what the frame
  shows, by its detections' labels only (no confidence, no caption colour, nothing
  privileged): each label gets the language model's co-location prior
  ``rank_carriers(category, [label])`` (offline model: Housekeep votes, SBERT fallback), a goal
  category's own label 1; the frame's value is a soft max of the label scores weighted by
  their pixel-area share of the detected pixels (``frame_value``: temperature 0.1, so a
  small shelf in view outweighs a large near toilet for "book"). Max over the goal's
  categories; cached per (category, label).
- **Value map.** The value is written into a 2D map over the visible cone (the camera's HFOV,
  out to each image column's depth ray, inside the explored area) with per-cell confidence
  ``cos^2(theta / (HFOV/2) * pi/2)``, theta the cell's bearing off the optical axis, remapped to
  ``[0.25, 1]`` (``vlfm/mapping/value_map.py`` ``ValueMap._get_confidence_mask``,
  ``_min_confidence`` 0.25). Fusion is VLFM's confidence-weighted average
  (``ValueMap._fuse_new_data``, ``use_max_confidence=False``): new cells whose confidence is
  below ``_decision_threshold`` 0.35 and below the stored one are ignored; otherwise
  ``v = (c1 v1 + c2 v2) / (c1 + c2)`` and ``c = (c1^2 + c2^2) / (c1 + c2)``.
- **Frontiers as VLFM keeps them.** From the agent's ``OccupancyMap`` with VLFM's filtering
  (``vlfm/mapping/obstacle_map.py`` ``ObstacleMap._get_frontiers``): the explored area dilated
  by 0.1 m (its 5 x 5 px kernel at 20 px/m) and frontiers dropped unless the unknown region
  behind them is at least 1.5 m^2 (``VLFMConfig.obstacle_map_area_threshold``, applied by
  frontier_exploration's ``filter_out_small_unexplored``): ``find_frontiers(...,
  min_unknown_area=1.5, explored_dilation_m=0.1)``. Each frontier's point is its cell nearest
  its centroid (VLFM: the contour midpoint, ``get_frontier_midpoint``), its value the maximum
  value-map value within 0.5 m (``ITMPolicyV2._sort_frontiers_by_value`` ->
  ``ValueMap.sort_waypoints(frontiers, 0.5)``).
- **Frontier choice, every step** (``itm_policy.py`` ``BaseITMPolicy._get_best_frontier``,
  ``choose_frontier`` here): the frontiers are re-scored every step; the last frontier pursued
  (the same point, or the nearest within 0.5 m) is kept while its value + 0.01 exceeds the
  value it had when last chosen; otherwise the best one whose (robot position, frontier, top
  two values) state was not chosen before (the loop guard, ``policy/utils/acyclic_enforcer.py``
  ``AcyclicEnforcer``; positions quantised here to 0.1 m, values to 0.01), else the nearest.
  Two departures, both from what the code means rather than what it does: VLFM's
  ``StateAction`` defines ``__hash__`` but no ``__eq__``, so its set lookup never finds a
  repeat and the guard never fires; and its all-cyclic fallback, commented "choosing the
  closest one", takes the ``max`` distance. We compare states by value and take the nearest.
- **No Stop while frontiers remain.** VLFM stops when there is no frontier
  (``BaseITMPolicy._explore``). A point-goal policy drives VLFM to its frontier; our planner
  can reach a frontier's approach point without the frontier vanishing, or find it
  unreachable: such a frontier is given up for the goal and the choice is made again among
  the others, as many times as there are frontiers. Only when every remaining frontier has
  been given up does the agent spin once more in place (new views may open or close
  frontiers), and it STOPs after that spin if none is usable.
- **Detection.** Category-level: a detection whose label is one of the goal's categories,
  with confidence >= ``detect_threshold`` 0.4 (VLFM: ``coco_threshold`` 0.8 for YOLOv7 on COCO
  classes, ``non_coco_threshold`` 0.4 for Grounding-DINO, ``BaseObjectNavPolicy._get_object_detections``;
  our one detector gets one threshold). Calibrated on our detector's confidence model, not on
  any test episode: over 811 scene_1 frames (the 211 survey poses plus 600 random navigable
  poses, 160x120, detector noise v2; ground truth read by the calibration script only), the
  small-object detections' confidences have median 0.60 when the label is right and 0.40-0.44
  when it is a confusion or a phantom. 0.4 sits at the false ones' median: it keeps 78% of
  the right ones per frame and drops half of the phantoms, while a higher cut buys almost no
  precision (0.906 at 0.4, 0.914 at 0.5, 0.911 at 0.6) for much recall (0.63 at 0.5, 0.21 at
  0.8): a moderate cut on its detector's scale, as 0.4 is on Grounding-DINO's.
- **Object map and stop.** Every accepted detection's mask is back-projected to points
  (VLFM ``vlfm/mapping/object_point_cloud_map.py`` ``ObjectPointCloudMap.update_map``; our
  masks are clean, so no DBSCAN); a detection whose nearest point is under 1 m from the camera
  is ignored ("Object is too close to trust as a valid object"). The goal is the target
  points' point nearest the robot (``_get_closest_point``), updated as in ``get_best_object``
  (kept if it moved < 0.1 m, or < 0.5 m while the robot is over 2 m away). The agent drives
  there right away and STOPs within ``stop_radius`` 0.9 m (``VLFMConfig.pointnav_stop_radius``;
  ``BaseObjectNavPolicy._pointnav``), inside the env's success region (navigable cells within
  1.0 m of the target's footprint); when no plan gets that close it accepts 1.0 m. Detections
  are grouped into objects by centroid (0.5 m); the object seen in most frames is the target,
  and it must have been seen in ``confirm_frames`` (2) frames (close frames, under 1 m, count
  as sightings but add no points) before the agent stops at it: our stand-in for VLFM's
  ``update_explored`` suppression of ephemeral false positives. A target it cannot reach, or
  reaches unconfirmed, is ignored from then on.

Uses only observations and the agent-side tools in ``openin_bench.nav`` (never the GT grid).
"""

from __future__ import annotations

import math

import numpy as np

from ..llm import make_language_model
from ..nav.follower import MOVING, REACHED, PathFollower
from ..nav.frontiers import approach_point, find_frontiers, reachable_area
from ..nav.grid_kernels import disk_max
from ..nav.mapping import OccupancyMap
from ..nav.pointcloud import as_pose, backproject, pixel_offsets
from ..vocab import STOP, TURN_LEFT
from .vlfm_kernels import cone_cells, fuse_into, label_areas, remapped_confidences, segment_argmin, visible_cells

MIN_CONFIDENCE = 0.25  # VLFM ValueMap._min_confidence: the cone's edge confidence after the remap
DECISION_THRESHOLD = 0.35  # VLFM ValueMap._decision_threshold: weaker new cells are ignored
SPIN_TURNS = 12  # 360 deg in 30 deg turns (HabitatMixin._initialize)
FRONTIER_RADIUS_M = 0.5  # frontier value = max value within this of its point (ValueMap.sort_waypoints)
KEEP_MARGIN = 0.01  # BaseITMPolicy._get_best_frontier: keep the last frontier while value + 0.01 > last value
SAME_FRONTIER_M = 0.5  # ... the last frontier is the one within this of its point (closest_point_within_threshold)
MIN_UNKNOWN_AREA_M2 = 1.5  # VLFMConfig.obstacle_map_area_threshold
EXPLORED_DILATION_M = 0.1  # ObstacleMap._get_frontiers: a 5 x 5 px dilation at 20 px/m
DETECT_THRESHOLD = 0.4  # calibrated on our detector (module docstring); VLFM non_coco_threshold 0.4
STOP_RADIUS_M = 0.9  # VLFMConfig.pointnav_stop_radius
MIN_DETECTION_DISTANCE_M = 1.0  # ObjectPointCloudMap.update_map: closer objects are not trusted
VALUE_TEMPERATURE = 0.1  # soft max of the label scores in a frame's value
GUARD_POSITION_M, GUARD_VALUE = 0.1, 0.01  # loop-guard state quantisation
FRONTIER_PATIENCE = 150  # steps on one frontier before it is given up (stuck)


def pool_frame_value(scores, areas, temperature: float = VALUE_TEMPERATURE) -> float:
    """A frame's value from its detections' label scores and pixel areas: the scores averaged
    with weights ``area share * exp(score / temperature)``, a soft max that a small but
    telling region can carry against large unrelated ones. 0 with no detection."""
    scores = np.asarray(scores, dtype=np.float64)
    areas = np.asarray(areas, dtype=np.float64)
    if scores.size == 0 or areas.sum() <= 0:
        return 0.0
    w = areas / areas.sum() * np.exp((scores - scores.max()) / temperature)
    return float(np.clip((w * scores).sum() / w.sum(), 0.0, 1.0))


class LoopGuard:
    """VLFM's ``AcyclicEnforcer`` (``vlfm/policy/utils/acyclic_enforcer.py``): the (robot
    position, frontier, top two values) states chosen so far; choosing one again is a loop.
    States compare by value here, positions quantised to ``GUARD_POSITION_M`` and values to
    ``GUARD_VALUE`` (VLFM hashes the raw floats and, lacking ``__eq__``, never matches)."""

    def __init__(self) -> None:
        self.history: set[tuple] = set()

    @staticmethod
    def _key(robot_xy, frontier_xy, top_two) -> tuple:
        q = lambda v, s: int(round(float(v) / s))  # noqa: E731
        return (
            q(robot_xy[0], GUARD_POSITION_M),
            q(robot_xy[1], GUARD_POSITION_M),
            q(frontier_xy[0], GUARD_POSITION_M),
            q(frontier_xy[1], GUARD_POSITION_M),
            tuple(q(v, GUARD_VALUE) for v in top_two),
        )

    def is_cyclic(self, robot_xy, frontier_xy, top_two) -> bool:
        return self._key(robot_xy, frontier_xy, top_two) in self.history

    def add(self, robot_xy, frontier_xy, top_two) -> None:
        self.history.add(self._key(robot_xy, frontier_xy, top_two))


def choose_frontier(
    points, values, robot_xy, last_point, last_value: float, guard: LoopGuard, keep_margin: float = KEEP_MARGIN
) -> int:
    """Index of the frontier to pursue, by VLFM's ``BaseITMPolicy._get_best_frontier``.

    Keep the last frontier (the same point, else the nearest within ``SAME_FRONTIER_M`` of
    ``last_point``) if its value + ``keep_margin`` > ``last_value``; otherwise the best valued
    (ties: nearer) whose state the ``guard`` has not seen; if all are cyclic, the nearest.
    The choice is recorded in the guard.
    """
    points = [tuple(map(float, p)) for p in points]
    dist = [math.hypot(p[0] - robot_xy[0], p[1] - robot_xy[1]) for p in points]
    order = sorted(range(len(points)), key=lambda i: (-values[i], dist[i]))
    top_two = tuple(float(values[i]) for i in order[:2])
    chosen = None
    if last_point is not None:
        gaps = [math.hypot(p[0] - last_point[0], p[1] - last_point[1]) for p in points]
        same = min(range(len(points)), key=lambda i: gaps[i]) if points else None
        if same is not None and gaps[same] <= SAME_FRONTIER_M and values[same] + keep_margin > last_value:
            chosen = same
    if chosen is None:
        chosen = next((i for i in order if not guard.is_cyclic(robot_xy, points[i], top_two)), None)
    if chosen is None:
        chosen = min(range(len(points)), key=lambda i: dist[i])
    guard.add(robot_xy, points[chosen], top_two)
    return chosen


def cone_angle(theta, hfov: float) -> np.ndarray:
    """The argument of VLFM's cos^2 confidence: ``|theta| / (hfov / 2)``, at most 1, times pi / 2 (float64)."""
    return np.minimum(np.abs(np.asarray(theta, dtype=np.float64)) / (hfov / 2), 1.0) * (math.pi / 2)


def cone_confidence(theta, hfov: float) -> np.ndarray:
    """VLFM's cos^2 confidence across the field of view: 1 on the optical axis, 0 at +-hfov/2
    (radians), 0 outside."""
    theta = np.abs(np.asarray(theta, dtype=np.float64))
    return np.where(theta <= hfov / 2, np.cos(cone_angle(theta, hfov)) ** 2, 0.0)


def map_confidence(theta, hfov: float) -> np.ndarray:
    """``cone_confidence`` remapped to ``[MIN_CONFIDENCE, 1]`` inside the FOV (VLFM), 0 outside
    (``vlfm_kernels.remapped_confidences`` of the cosines)."""
    theta = np.abs(np.asarray(theta, dtype=np.float64))
    return remapped_confidences(np.atleast_1d(theta), np.atleast_1d(np.cos(cone_angle(theta, hfov))), hfov / 2,
                                MIN_CONFIDENCE).reshape(theta.shape)  # fmt: skip


class VLFMAgent:
    """VLFM-like frontier exploration on a value map; category-level detection, no memory
    between goals (see the module docstring for the adaptation to simulated perception)."""

    name = "vlfm"
    privileged = False
    uses_survey = False

    def __init__(
        self,
        detect_threshold: float = DETECT_THRESHOLD,
        stop_radius: float = STOP_RADIUS_M,
        min_detection_distance: float = MIN_DETECTION_DISTANCE_M,
        keep_margin: float = KEEP_MARGIN,
        min_unknown_area: float = MIN_UNKNOWN_AREA_M2,
        explored_dilation: float = EXPLORED_DILATION_M,
        value_temperature: float = VALUE_TEMPERATURE,
        max_range: float = 6.0,
        confirm_frames: int = 2,
        llm: dict | None = None,
    ):
        self.detect_threshold = float(detect_threshold)
        self.stop_radius = float(stop_radius)
        self.min_detection_distance = float(min_detection_distance)
        self.keep_margin = float(keep_margin)
        self.min_unknown_area = float(min_unknown_area)
        self.explored_dilation = float(explored_dilation)
        self.value_temperature = float(value_temperature)
        self.max_range = float(max_range)
        self.confirm_frames = int(confirm_frames)
        self.llm_config = llm
        self._llm = None
        self._priors: dict[tuple[str, str], float] = {}  # (category, label) -> co-location prior

    # ---- protocol ------------------------------------------------------------------------------

    def reset(self, start) -> None:
        if self._llm is None:
            self._llm = make_language_model(self.llm_config)
        self.camera = start.camera
        self.hfov = math.radians(self.camera.hfov_deg)
        self.goal_index = -1
        self.steps = 0

    def act(self, observation: dict) -> int:
        pose = as_pose(observation["pose"])
        if int(observation["goal_index"]) != self.goal_index:
            self.goal_index = int(observation["goal_index"])
            text = str(observation.get("instruction") or "").strip()
            self._init_goal(pose, tuple(self._llm.parse_instruction(text).categories) if text else ())
        self.steps += 1
        self.occ.update(observation["depth"], pose)
        self._update_value_map(observation, pose)
        self._look_for_target(observation, pose)
        if self.spin_left > 0:
            self.spin_left -= 1
            return TURN_LEFT
        if self.target is not None:
            action = self._go_to_target(pose)
            if action is not None:
                return action
        return self._explore(pose)

    def state_picture(self, observation: dict) -> np.ndarray | None:
        """The value map, frontiers and object map after acting on ``observation`` (``agents.pictures``)."""
        from .pictures import draw_vlfm

        return draw_vlfm(self, observation) if getattr(self, "goal_index", -1) >= 0 else None

    # ---- per goal ------------------------------------------------------------------------------

    def _init_goal(self, pose, categories: tuple[str, ...]) -> None:
        """Forget everything: new maps, the goal's categories, a fresh spin."""
        self.categories = tuple(categories)
        self.occ = OccupancyMap(self.camera, pose, max_range=self.max_range)
        self.follower = PathFollower(self.occ)
        self.value = np.zeros(self.occ.shape, np.float32)
        self.confidence = np.zeros(self.occ.shape, np.float32)
        self.spin_left = SPIN_TURNS
        self.rescue_spin_left = SPIN_TURNS  # one more spin once every frontier has been given up
        # object map: per object [centroid (x, y), (n, 2) points, frames seen]
        self.objects: list[list] = []
        self.target: int | None = None  # index into self.objects
        self.target_point: tuple[float, float] | None = None
        self.bad_targets: list[tuple[float, float]] = []
        # frontier choice (BaseITMPolicy._last_frontier, _last_value, _acyclic_enforcer)
        self.guard = LoopGuard()
        self.last_frontier: tuple[float, float] | None = None
        self.last_value = -math.inf
        self.frontier_goal: tuple[float, float] | None = None  # approach point being driven to
        self.frontier_steps = 0
        self.bad_frontiers: list[tuple[float, float]] = []
        self._window_cache()

    def _window_cache(self) -> None:
        """Cell offsets, distances and bearings of the square window the camera can see."""
        r = math.ceil(self.max_range * math.sqrt(1 + math.tan(self.hfov / 2) ** 2) / self.occ.resolution)
        dy, dx = np.mgrid[-r : r + 1, -r : r + 1]
        self._win_r = r
        self._win_dist = (np.hypot(dy, dx) * self.occ.resolution).astype(np.float32)
        self._win_phi = np.arctan2(dy, dx).astype(np.float32)
        self._ray_scale = np.hypot(1.0, pixel_offsets(self.camera)[0])  # per image column: ray length / z-depth
        k = math.ceil(FRONTIER_RADIUS_M / self.occ.resolution)
        ky, kx = np.mgrid[-k : k + 1, -k : k + 1]
        self._disk = np.hypot(ky, kx) * self.occ.resolution <= FRONTIER_RADIUS_M

    # ---- value map -------------------------------------------------------------------------------

    def label_score(self, label: str) -> float:
        """A detected label's score for the goal: 1 for a goal category, else the language
        model's co-location prior ``rank_carriers(category, [label])``, max over categories."""
        if label in self.categories:
            return 1.0
        misses = [c for c in self.categories if (c, label) not in self._priors]
        for c in misses:
            self._priors[(c, label)] = float(np.clip(self._llm.rank_carriers(c, [label])[0], 0.0, 1.0))
        return max((self._priors[(c, label)] for c in self.categories), default=0.0)

    def frame_value(self, detections, label_image: np.ndarray) -> float:
        """Our stand-in for BLIP-2's whole-frame image-text match: the soft max
        (``pool_frame_value``) of the detections' label scores (``label_score``) weighted by
        their pixel areas in ``label_image``. Labels only: no confidence, no caption; 0 with no
        goal category or no detection."""
        if not self.categories or not detections:
            return 0.0
        areas = label_areas(label_image, len(detections))
        scores = [self.label_score(d["label"]) for d in detections]
        return pool_frame_value(scores, areas, self.value_temperature)

    def _update_value_map(self, observation: dict, pose) -> None:
        """Fuse this frame's scalar value over the visible cone (cropped to the cone's box)."""
        depth = observation["depth"]
        value = self.frame_value(observation["detections"], observation["detection_labels"])
        col_range = np.minimum(depth.max(axis=0), self.max_range) * self._ray_scale
        reach = float(col_range.max()) + self.occ.resolution
        if reach <= self.occ.resolution:
            return
        occ, r, half = self.occ, self._win_r, self.hfov / 2
        # the cone's bounding box: the robot, both edge rays and any axis direction between them
        angles = [pose.yaw - half, pose.yaw + half]
        k0 = math.ceil((pose.yaw - half) / (math.pi / 2))
        angles += [k * math.pi / 2 for k in range(k0, math.floor((pose.yaw + half) / (math.pi / 2)) + 1)]
        xs = [pose.x] + [pose.x + reach * math.cos(a) for a in angles]
        ys = [pose.y] + [pose.y + reach * math.sin(a) for a in angles]
        cy, cx = occ.world_to_cell(pose.x, pose.y)
        (ly, lx), (hy, hx) = occ.world_to_cell(min(xs), min(ys)), occ.world_to_cell(max(xs), max(ys))
        h, w = occ.shape
        y0, y1 = max(ly, cy - r, 0), min(hy + 1, cy + r + 1, h)
        x0, x1 = max(lx, cx - r, 0), min(hx + 1, cx + r + 1, w)
        if y0 >= y1 or x0 >= x1:
            return
        f32 = np.float32
        iy, ix, th, dist = cone_cells(
            self._win_phi, self._win_dist, r, int(cy), int(cx), int(y0), int(y1), int(x0), int(x1), occ.explored,
            f32(pose.yaw - math.pi), f32(2 * math.pi), f32(math.pi), f32(half),
        )  # fmt: skip
        cam = self.camera
        kept = visible_cells(
            np.tan(th), dist, col_range, f32(cam.focal_px), f32(cam.width / 2), cam.width, occ.resolution
        )
        confidence = map_confidence(th[kept], self.hfov)
        fuse_into(self.value, self.confidence, iy[kept], ix[kept], value, confidence, DECISION_THRESHOLD)

    def value_near(self, x: float, y: float) -> float:
        """Max value-map value within FRONTIER_RADIUS_M of world (x, y)."""
        return self.values_near([(x, y)])[0]

    def values_near(self, points) -> list[float]:
        """``value_near`` of each world point (x, y), their cells found in one call."""
        if not points:
            return []
        iy, ix = self.occ.world_to_cell(np.array([p[0] for p in points]), np.array([p[1] for p in points]))
        return [float(disk_max(self.value, y, x, self._disk)) for y, x in zip(iy.tolist(), ix.tolist())]

    # ---- target ----------------------------------------------------------------------------------

    def _look_for_target(self, observation: dict, pose) -> None:
        """Add every accepted target detection to the object map (ObjectPointCloudMap.update_map)."""
        if not self.categories:
            return
        camera_xyz = np.array([pose.x, pose.y, self.camera.mount_height])
        for i, d in enumerate(observation["detections"]):
            if d["label"] not in self.categories or float(d["confidence"]) < self.detect_threshold:
                continue
            pts = backproject(observation["depth"], pose, self.camera, mask=observation["detection_labels"] == i)
            if len(pts) == 0:
                continue
            centroid = (float(np.median(pts[:, 0])), float(np.median(pts[:, 1])))
            if any(math.hypot(centroid[0] - bx, centroid[1] - by) < 0.5 for bx, by in self.bad_targets):
                continue
            near = next(
                (
                    k
                    for k, o in enumerate(self.objects)
                    if math.hypot(centroid[0] - o[0][0], centroid[1] - o[0][1]) < 0.5
                ),
                None,
            )
            too_close = float(np.linalg.norm(pts - camera_xyz, axis=1).min()) < self.min_detection_distance
            if too_close:  # not trusted: no points; a sighting of an object already mapped
                if near is not None:
                    self.objects[near][2] += 1
                continue
            xy = pts[:: max(1, len(pts) // 200), :2]
            if near is None:
                self.objects.append([centroid, xy, 1])
            else:
                self.objects[near][1] = np.vstack([self.objects[near][1], xy])
                self.objects[near][2] += 1
        if self.objects:
            best = max(range(len(self.objects)), key=lambda k: self.objects[k][2])
            if self.target is None or self.objects[best][2] > self.objects[self.target][2]:
                self.target = best
            self._update_target_point(pose)

    def _update_target_point(self, pose) -> None:
        """The target's points' point nearest the robot, kept as in ObjectPointCloudMap.get_best_object."""
        xy = self.objects[self.target][1]
        nearest = xy[np.argmin(np.hypot(xy[:, 0] - pose.x, xy[:, 1] - pose.y))]
        nearest = (float(nearest[0]), float(nearest[1]))
        if self.target_point is not None:
            delta = math.hypot(nearest[0] - self.target_point[0], nearest[1] - self.target_point[1])
            if delta < 0.1 or (delta < 0.5 and math.hypot(nearest[0] - pose.x, nearest[1] - pose.y) > 2.0):
                return
        self.target_point = nearest

    def _go_to_target(self, pose) -> int | None:
        """Drive to the target point; STOP within ``stop_radius`` once the object has been seen in
        ``confirm_frames`` frames (1.0 m when no plan gets within ``stop_radius``)."""
        self._update_target_point(pose)
        for radius in (self.stop_radius, max(self.stop_radius, 1.0)):
            step = self.follower.step(pose, self.target_point, radius=radius)
            if step.status == REACHED:
                if self.objects[self.target][2] >= self.confirm_frames:
                    return STOP
                break  # here, and never seen again: a false positive
            if step.status == MOVING:
                return step.action
        self.bad_targets.append(self.objects[self.target][0])
        del self.objects[self.target]
        self.target = self.target_point = None
        if self.objects:
            self.target = max(range(len(self.objects)), key=lambda k: self.objects[k][2])
            self._update_target_point(pose)
        return None

    # ---- frontiers -------------------------------------------------------------------------------

    def frontier_points(self):
        """The frontiers VLFM keeps, each with its point (the cell nearest its centroid)."""
        frontiers = find_frontiers(
            self.occ, min_unknown_area=self.min_unknown_area, explored_dilation_m=self.explored_dilation
        )
        if not frontiers:
            return []
        sizes = [f.size for f in frontiers]
        starts = np.cumsum([0] + sizes)
        cells = np.concatenate([f.cells for f in frontiers])
        x, y = self.occ.cell_to_world(cells[:, 0], cells[:, 1])
        centroid = np.repeat(np.array([f.centroid for f in frontiers]), sizes, axis=0)
        gap = np.hypot(x - centroid[:, 0], y - centroid[:, 1])
        nearest = segment_argmin(gap, starts)
        return list(zip(frontiers, zip(x[nearest].tolist(), y[nearest].tolist())))

    def _give_up_frontier(self, point) -> None:
        self.bad_frontiers.append(point)
        self.last_frontier, self.last_value, self.frontier_goal = None, -math.inf, None

    def _explore(self, pose) -> int:
        """Re-score the frontiers and pursue the chosen one (BaseITMPolicy._explore); a frontier
        reached, unreachable or stuck on is given up and the choice made again among the rest."""
        frontiers = self.frontier_points()
        if not frontiers:
            return STOP  # "No frontiers found during exploration, stopping."
        usable = [
            (f, p)
            for f, p in frontiers
            if not any(math.hypot(p[0] - bx, p[1] - by) < 0.5 for bx, by in self.bad_frontiers)
        ]
        values = self.values_near([p for _, p in usable])
        robot = (pose.x, pose.y)
        reachable = None
        while usable:
            i = choose_frontier(
                [p for _, p in usable], values, robot, self.last_frontier, self.last_value, self.guard, self.keep_margin
            )
            f, point = usable[i]
            kept = (
                self.last_frontier is not None
                and math.hypot(point[0] - self.last_frontier[0], point[1] - self.last_frontier[1]) <= SAME_FRONTIER_M
            )
            if not kept:
                self.frontier_goal, self.frontier_steps = None, 0
            self.last_frontier, self.last_value = point, values[i]
            if (
                self.frontier_goal is None
                or math.hypot(self.frontier_goal[0] - point[0], self.frontier_goal[1] - point[1]) > 1.5
            ):
                if reachable is None:
                    reachable = reachable_area(self.occ, robot)
                self.frontier_goal = approach_point(self.occ, f, reachable)
            if self.frontier_goal is not None:
                self.frontier_steps += 1
                step = self.follower.step(pose, self.frontier_goal, radius=0.25)
                if step.status == MOVING and self.frontier_steps <= FRONTIER_PATIENCE:
                    self.rescue_spin_left = SPIN_TURNS
                    return step.action
            self._give_up_frontier(point)  # reached, unreachable or stuck: never this frontier again
            del usable[i], values[i]
        if self.rescue_spin_left > 0:  # frontiers remain, all given up: look around once more
            self.rescue_spin_left -= 1
            return TURN_LEFT
        return STOP
