"""VLFM-like baseline (Yokoyama et al., "VLFM: Vision-Language Frontier Maps", ICRA 2024).

Adapted to this benchmark's simulated perception (DESIGN.md sections 6 and 8):

- **Category only, text only.** VLFM navigates to a semantic category named in text. Each goal's
  instruction is parsed by the offline language model to categories ("the yellow bottle" ->
  "bottle"; a demand -> the categories that serve it); colour and carrier are dropped. An
  image-only goal gives no text, hence no category: the agent just explores (value 0 everywhere,
  nearest frontier first) until no frontier is left or the step budget runs out.
- **No memory between goals.** Every goal starts from an empty occupancy map and value map,
  with a 360 deg spin (12 turns of 30 deg).
- **Value map.** VLFM scores every frame by BLIP-2's image-text cosine to "Seems like there is a
  <target> ahead."; our stand-in for it is the frame's scalar value
  ``max_d conf_d * cos_SBERT(caption_d, "a <category>")`` over the frame's detections (max over
  the goal's categories), with the real SBERT. The value is written into a 2D map over the
  visible cone (the camera's HFOV, out to each image column's depth ray, inside the explored
  area) with per-cell confidence ``cos^2(theta / (HFOV/2) * pi/2)``, theta the cell's bearing
  off the optical axis, remapped to ``[0.25, 1]`` as VLFM does (its ``_min_confidence`` 0.25).
  Fusion is VLFM's confidence-weighted average: new cells whose confidence is below VLFM's
  ``_decision_threshold`` 0.35 and below the stored confidence are ignored; otherwise
  ``v = (c1 v1 + c2 v2) / (c1 + c2)`` and ``c = (c1^2 + c2^2) / (c1 + c2)``.
- **Frontiers.** From the agent's ``OccupancyMap``; each frontier is scored by the maximum
  value-map value within 0.5 m of its midpoint (its cell nearest the centroid). The current
  frontier is kept unless another one beats its score by ``hysteresis`` (ties: the nearer).
  Frontiers are re-scored every ``replan_every`` steps, or when the current one is reached,
  unreachable or gone. No frontier left: STOP.
- **Target.** Category-level detection only: a detection whose label is one of the goal's
  categories with confidence >= ``detect_threshold`` (0.4: VLFM's Grounding-DINO threshold for
  non-COCO classes). Its goal point is the median of its mask's back-projected depth pixels; the
  agent drives there with the ``PathFollower`` (right away, as VLFM does) and STOPs within
  ``stop_radius`` (0.8 m) once the object has been seen in ``confirm_frames`` (2) frames within
  0.5 m of each other: our stand-in for VLFM's object point-cloud map, which keeps one-frame
  false positives of the simulated detector from ending the goal. A target it cannot reach, or
  reaches without confirmation, is ignored from then on.

Uses only observations and the agent-side tools in ``openin_bench.nav`` (never the GT grid).
"""

from __future__ import annotations

import math

import numpy as np

from ..llm import make_language_model
from ..nav.follower import MOVING, REACHED, PathFollower
from ..nav.frontiers import approach_point, find_frontiers, reachable_area
from ..nav.mapping import OccupancyMap
from ..nav.pointcloud import as_pose, backproject, pixel_offsets
from ..perception.sbert import get_encoder
from .base import STOP, TURN_LEFT, EpisodeStart

MIN_CONFIDENCE = 0.25  # VLFM ValueMap._min_confidence: the cone's edge confidence after the remap
DECISION_THRESHOLD = 0.35  # VLFM ValueMap._decision_threshold: weaker new cells are ignored
SPIN_TURNS = 12  # 360 deg in 30 deg turns
FRONTIER_RADIUS_M = 0.5  # frontier score = max value within this of its midpoint


def cone_confidence(theta, hfov: float) -> np.ndarray:
    """VLFM's cos^2 confidence across the field of view: 1 on the optical axis, 0 at +-hfov/2
    (radians), 0 outside."""
    theta = np.abs(np.asarray(theta, dtype=np.float64))
    c = np.cos(np.minimum(theta / (hfov / 2), 1.0) * (math.pi / 2)) ** 2
    return np.where(theta <= hfov / 2, c, 0.0)


def map_confidence(theta, hfov: float) -> np.ndarray:
    """``cone_confidence`` remapped to ``[MIN_CONFIDENCE, 1]`` inside the FOV (VLFM), 0 outside."""
    theta = np.abs(np.asarray(theta, dtype=np.float64))
    c = MIN_CONFIDENCE + (1.0 - MIN_CONFIDENCE) * cone_confidence(theta, hfov)
    return np.where(theta <= hfov / 2, c, 0.0)


def fuse(value: np.ndarray, confidence: np.ndarray, new_value, new_confidence: np.ndarray
         ) -> tuple[np.ndarray, np.ndarray]:
    """VLFM's confidence-weighted fusion of a new observation into (value, confidence) maps.

    New cells below ``DECISION_THRESHOLD`` and below the stored confidence are dropped; elsewhere
    ``v = (c1 v1 + c2 v2) / (c1 + c2)``, ``c = (c1^2 + c2^2) / (c1 + c2)``; cells with both
    confidences 0 stay as they are.
    """
    c1 = np.asarray(confidence, dtype=np.float64)
    c2 = np.array(new_confidence, dtype=np.float64)
    c2[(c2 < DECISION_THRESHOLD) & (c2 < c1)] = 0.0
    total = c1 + c2
    safe = np.where(total > 0, total, 1.0)
    v = np.where(total > 0, (c1 * value + c2 * new_value) / safe, value)
    c = np.where(total > 0, (c1 * c1 + c2 * c2) / safe, c1)
    return v, c


class VLFMAgent:
    """VLFM-like frontier exploration on a value map; category-level detection, no memory
    between goals (see the module docstring for the adaptation to simulated perception)."""

    name = "vlfm"
    privileged = False
    uses_survey = False

    def __init__(self, detect_threshold: float = 0.4, stop_radius: float = 0.8, hysteresis: float = 0.05,
                 replan_every: int = 5, max_range: float = 6.0, confirm_frames: int = 2,
                 llm: dict | None = None):
        self.confirm_frames = int(confirm_frames)
        self.detect_threshold = float(detect_threshold)
        self.stop_radius = float(stop_radius)
        self.hysteresis = float(hysteresis)
        self.replan_every = int(replan_every)
        self.max_range = float(max_range)
        self.llm_config = llm
        self._llm = None
        self._encoder = None

    # ---- protocol ------------------------------------------------------------------------------

    def reset(self, start: EpisodeStart) -> None:
        if self._llm is None:
            self._llm = make_language_model(self.llm_config)
            self._encoder = get_encoder()
        self.camera = start.camera
        self.hfov = math.radians(self.camera.hfov_deg)
        self.goal_index = -1
        self.steps = 0

    def act(self, observation: dict) -> int:
        pose = as_pose(observation["pose"])
        if int(observation["goal_index"]) != self.goal_index:
            self._start_goal(observation, pose)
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

    # ---- per goal ------------------------------------------------------------------------------

    def _start_goal(self, observation: dict, pose) -> None:
        """Forget everything: new maps, the instruction's categories, a fresh spin."""
        self.goal_index = int(observation["goal_index"])
        text = str(observation.get("instruction") or "").strip()
        self.categories: tuple[str, ...] = tuple(self._llm.parse_instruction(text).categories) if text else ()
        self.prompts = self._encoder.encode([f"a {c}" for c in self.categories]) if self.categories else None
        self._sims: dict[str, float] = {}  # caption -> max SBERT cosine to the prompts
        self.occ = OccupancyMap(self.camera, pose, max_range=self.max_range)
        self.follower = PathFollower(self.occ)
        self.value = np.zeros(self.occ.shape, np.float32)
        self.confidence = np.zeros(self.occ.shape, np.float32)
        self.spin_left = SPIN_TURNS
        self.target: tuple[float, float] | None = None
        self.bad_targets: list[tuple[float, float]] = []
        self.candidates: list[list] = []  # [x, y, frames seen] of target detections
        self.frontier_goal: tuple[float, float] | None = None  # approach point being driven to
        self.frontier_mid: tuple[float, float] | None = None
        self.frontier_score = 0.0
        self.frontier_steps = 0
        self.bad_frontiers: list[tuple[float, float]] = []
        self._since_select = 0
        self._window_cache()

    def _window_cache(self) -> None:
        """Cell offsets, distances and bearings of the square window the camera can see."""
        r = math.ceil(self.max_range * math.sqrt(1 + math.tan(self.hfov / 2) ** 2) / self.occ.resolution)
        dy, dx = np.mgrid[-r:r + 1, -r:r + 1]
        self._win_r = r
        self._win_dist = (np.hypot(dy, dx) * self.occ.resolution).astype(np.float32)
        self._win_phi = np.arctan2(dy, dx).astype(np.float32)
        k = math.ceil(FRONTIER_RADIUS_M / self.occ.resolution)
        ky, kx = np.mgrid[-k:k + 1, -k:k + 1]
        self._disk = np.hypot(ky, kx) * self.occ.resolution <= FRONTIER_RADIUS_M
        self._disk_r = k

    # ---- value map -------------------------------------------------------------------------------

    def frame_value(self, detections) -> float:
        """Our stand-in for BLIP-2's image-text cosine: max over detections of confidence times
        SBERT cosine(caption, "a <category>") (max over categories); 0 with no category."""
        if self.prompts is None or not detections:
            return 0.0
        captions = [d["caption"] for d in detections]
        misses = [c for c in dict.fromkeys(captions) if c not in self._sims]
        if misses:
            for caption, sim in zip(misses, (self._encoder.encode(misses) @ self.prompts.T).max(axis=1)):
                self._sims[caption] = float(sim)
        sims = np.array([self._sims[c] for c in captions])
        conf = np.array([float(d["confidence"]) for d in detections])
        return float(max(0.0, (np.clip(sims, 0.0, 1.0) * conf).max()))

    def _update_value_map(self, observation: dict, pose) -> None:
        """Fuse this frame's scalar value over the visible cone (cropped to the cone's box)."""
        depth = observation["depth"]
        value = self.frame_value(observation["detections"])
        right, _ = pixel_offsets(self.camera)
        col_range = np.minimum(depth.max(axis=0), self.max_range) * np.hypot(1.0, right)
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
        (ly, hy), (lx, hx) = occ.world_to_cell(np.array([min(xs), max(xs)]), np.array([min(ys), max(ys)]))
        h, w = occ.shape
        y0, y1 = max(ly, cy - r, 0), min(hy + 1, cy + r + 1, h)
        x0, x1 = max(lx, cx - r, 0), min(hx + 1, cx + r + 1, w)
        if y0 >= y1 or x0 >= x1:
            return
        sl = (slice(y0 - cy + r, y1 - cy + r), slice(x0 - cx + r, x1 - cx + r))
        theta = np.remainder(self._win_phi[sl] - np.float32(pose.yaw - math.pi), np.float32(2 * math.pi)) - np.float32(math.pi)
        inside = (np.abs(theta) <= half) & occ.explored[y0:y1, x0:x1]
        iy, ix = np.nonzero(inside)
        th = theta[iy, ix]
        col = np.clip((-np.tan(th) * self.camera.focal_px + self.camera.width / 2).astype(np.int64), 0, self.camera.width - 1)
        keep = self._win_dist[sl][iy, ix] <= col_range[col] + occ.resolution
        iy, ix, th = iy[keep] + y0, ix[keep] + x0, th[keep]
        v, c = fuse(self.value[iy, ix], self.confidence[iy, ix], value, map_confidence(th, self.hfov))
        self.value[iy, ix] = v
        self.confidence[iy, ix] = c

    def value_near(self, x: float, y: float) -> float:
        """Max value-map value within FRONTIER_RADIUS_M of world (x, y)."""
        iy, ix = self.occ.world_to_cell(x, y)
        k = self._disk_r
        h, w = self.occ.shape
        y0, y1, x0, x1 = max(iy - k, 0), min(iy + k + 1, h), max(ix - k, 0), min(ix + k + 1, w)
        if y0 >= y1 or x0 >= x1:
            return 0.0
        disk = self._disk[y0 - iy + k:y1 - iy + k, x0 - ix + k:x1 - ix + k]
        return float(self.value[y0:y1, x0:x1][disk].max(initial=0.0))

    # ---- target ----------------------------------------------------------------------------------

    def _look_for_target(self, observation: dict, pose) -> None:
        if not self.categories:
            return
        best = None
        for i, d in enumerate(observation["detections"]):
            if d["label"] in self.categories and float(d["confidence"]) >= self.detect_threshold:
                if best is None or float(d["confidence"]) > best[1]:
                    best = (i, float(d["confidence"]))
        if best is None:
            return
        mask = observation["detection_labels"] == best[0]
        pts = backproject(observation["depth"], pose, self.camera, mask=mask)
        if len(pts) == 0:
            return
        point = (float(np.median(pts[:, 0])), float(np.median(pts[:, 1])))
        if any(math.hypot(point[0] - bx, point[1] - by) < 0.5 for bx, by in self.bad_targets):
            return
        near = [c for c in self.candidates if math.hypot(point[0] - c[0], point[1] - c[1]) < 0.5]
        if near:  # the same object again: keep its first point (no replanning on jitter), count it
            near[0][2] += 1
        else:
            self.candidates.append([point[0], point[1], 1])
        best_candidate = max(self.candidates, key=lambda c: c[2])
        if self.target is None or best_candidate[2] > self._target_hits():
            self.target = (best_candidate[0], best_candidate[1])

    def _target_hits(self) -> int:
        return next((c[2] for c in self.candidates if (c[0], c[1]) == self.target), 0)

    def _go_to_target(self, pose) -> int | None:
        """Drive to the target; STOP near it once it has been seen in ``confirm_frames`` frames."""
        for radius in (self.stop_radius, self.stop_radius + 0.15):
            step = self.follower.step(pose, self.target, radius=radius)
            if step.status == REACHED:
                if self._target_hits() >= self.confirm_frames:
                    return STOP
                break  # here, and never seen again: a false positive
            if step.status == MOVING:
                return step.action
        self.bad_targets.append(self.target)
        self.candidates = [c for c in self.candidates if (c[0], c[1]) != self.target]
        self.target = None
        return None

    # ---- frontiers -------------------------------------------------------------------------------

    def _select_frontier(self, pose) -> bool:
        """Score the frontiers on the value map and pick one (with hysteresis); False if none."""
        self._since_select = 0
        frontiers = find_frontiers(self.occ)
        candidates = []
        for f in frontiers:
            cells_xy = np.stack(self.occ.cell_to_world(f.cells[:, 0], f.cells[:, 1]), axis=1)
            mid = tuple(float(v) for v in cells_xy[np.argmin(np.hypot(*(cells_xy - f.centroid).T))])
            if any(math.hypot(mid[0] - bx, mid[1] - by) < 0.5 for bx, by in self.bad_frontiers):
                continue
            score = self.value_near(*mid)
            near_current = (self.frontier_mid is not None
                            and math.hypot(mid[0] - self.frontier_mid[0], mid[1] - self.frontier_mid[1]) < 1.0)
            candidates.append((score, math.hypot(mid[0] - pose.x, mid[1] - pose.y), mid, f, near_current))
        if not candidates:
            return False
        candidates.sort(key=lambda c: (-c[0], c[1]))
        current = next((c for c in candidates if c[4]), None)
        if current is not None and candidates[0][0] <= current[0] + self.hysteresis:
            candidates.remove(current)
            candidates.insert(0, current)
        reachable = reachable_area(self.occ, (pose.x, pose.y))
        for score, _, mid, f, is_current in candidates:
            if is_current and self.frontier_goal is not None:
                self.frontier_mid, self.frontier_score = mid, score
                return True
            goal = approach_point(self.occ, f, reachable)
            if goal is None:
                self.bad_frontiers.append(mid)
                continue
            self.frontier_goal, self.frontier_mid, self.frontier_score = goal, mid, score
            self.frontier_steps = 0
            return True
        return False

    def _explore(self, pose) -> int:
        for _ in range(3):
            if self.frontier_goal is None or self._since_select >= self.replan_every:
                if not self._select_frontier(pose):
                    return STOP
            self._since_select += 1
            self.frontier_steps += 1
            step = self.follower.step(pose, self.frontier_goal, radius=0.25)
            if step.status == MOVING and self.frontier_steps <= 150:
                return step.action
            # reached, unreachable or stuck: never this frontier again
            self.bad_frontiers.append(self.frontier_mid)
            self.frontier_goal = self.frontier_mid = None
        return STOP
