"""CRSG adaptation while navigating (paper, Method: "CRSG Adaptation").

``LiveCRSG`` is the agent's working copy of S_G: the carrier layer O-bar (fixed: furniture
does not move) and the carried objects, which the agent's own frames add, remove or keep.
Per processed frame (``adapt``):

1. the frame's detections become world-point observations through the same instance fusion
   front end as the survey (``instances.frame_observations``);
2. **matching carrier-layer objects**: observations whose label the language model calls a
   carrier are compared with O-bar_sub, the carriers in the robot's heading half-plane (Eq.
   "subset of carried objects", ``(x_yaw, y_yaw) . (x_i - x_r, y_i - y_r) >= 0``), by size,
   centre distance and SBERT similarity (plus the share of the observation's points on the
   carrier's points), giving O^cr_match;
3. **addition and removal of carried objects**: the other small observations carried by a
   matched carrier by h() (``crsg.carry_evidence``, the survey's own test) form O^crd; each is
   matched to the carrier's recorded carried objects by size, centre distance and SBERT
   similarity: matched ones are kept (and refreshed), unmatched ones added; a recorded object
   that was not re-observed is removed only if the frame should have shown it (inside the
   image, not occluded in the depth image, within range) **and** it lies near the part of the
   carrier this frame saw (the paper's partial-view guard: otherwise it is left unchanged).

Every threshold is an ``AdaptParams`` field saying how it was chosen. Only observations and
the survey's graph are read (agent side, DESIGN.md section 8).
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from openin_bench.maps.crsg import CRSG, CRSGParams, carry_evidence, room_index
from openin_bench.maps.inputs import FloorPlanRoomLike, FrameLike
from openin_bench.maps.instances import Instance, Observation, nearest_distances, overlap_fraction
from openin_bench.perception.histogram import rgb_histogram
from openin_bench.perception.sbert import cosines
from openin_bench.types import CameraConfig, Pose2D


@dataclass(frozen=True)
class AdaptParams:
    """Thresholds of the adaptation. Lengths in metres, similarities SBERT cosines."""

    carrier_overlap: float = 0.5
    """An observation is (part of) a carrier when at least this share of its points lies within
    ``overlap_m`` of the carrier's survey points (ConceptGraphs' spatial overlap, the survey
    fusion's test): a partial view of a table lies on the table's points, a cup standing on
    it does not (only its bottom rim touches)."""

    overlap_m: float = 0.05
    """Point-overlap distance (two voxels, as the survey fusion's ``overlap_distance_m``)."""

    carrier_center_pad_m: float = 0.2
    """Centre distance: the observation's box centre must lie inside the carrier's box grown
    by this (a partial view's centre lies inside the whole piece's box)."""

    carrier_size_slack_m: float = 0.3
    """Size: the observation's larger horizontal side may exceed the carrier's by at most this
    (a view sees part of a carrier, never much more than all of it)."""

    carrier_min_sim: float = 0.3
    """SBERT similarity of the observation's caption to the carrier's T_F. Low on purpose: the
    detector confuses furniture labels at range ("tv stand" for a shelf) and colours, while
    geometry already decides; it rejects only captions of a different kind of thing. A thin
    object lying flat on a carrier (a book on a bed) also has its points on the carrier's, so
    an observation is a carrier part only if, besides, the language model calls its label a
    carrier (the carrier layer's own O~_1 filter, ``CRSGParams.llm_threshold``)."""

    object_match_m: float = 0.3
    """A carried observation is a recorded carried object when their box centres lie within
    this (objects are at most 0.5 m wide; two of one kind stand at least a hand apart) ..."""

    object_min_sim: float = 0.6
    """... and their captions' SBERT similarity is at least this (on hand-made captions
    "a red ceramic cup" / "a blue ceramic cup" score about 0.8, a cup and a book about 0.4:
    a colour-confused view still matches its object, another kind does not) ..."""

    object_size_ratio: float = 3.0
    """... and their larger horizontal sides, each floored at ``object_size_floor_m``, differ by
    at most this factor (size) ..."""

    object_size_floor_m: float = 0.1
    """... (a partial view of a book from its edge is a few centimetres wide: on smoke-v0's
    scene_1 such views failed an unfloored ratio and re-entered the graph as new objects)."""

    guard_m: float = 0.3
    """Partial-view guard: a recorded carried object whose box centre is farther than this from
    the carrier points seen in this frame is not updated (that part of the carrier was not seen)."""

    occlusion_slack_m: float = 0.15
    """A recorded object counts as in view when the depth image at its centre's pixel is no
    nearer than its own depth minus this (nothing stands in front of it)."""

    update_range_m: float = 3.0
    """Only carriers whose seen points come this close to the robot are updated: beyond it the
    detector's misses and colour confusions are frequent (``perception.detector``) ..."""

    min_visible_px: float = 50.0
    """... and when its box would cover at least this many pixels in the frame (its larger
    horizontal side by its height or its foreshortened top, whichever is taller, at its depth):
    on smoke-v0's scene_1 at 160x120 a book lying on a bed 1.9 m away (about 15 px)
    went undetected in plain view, while a 12 cm cup at 1.4 m (about 70 px) is seen; the
    detector's area term (``perception.detector``) gives 50 px 55 % of full confidence ..."""

    misses_to_remove: int = 2
    """... after this many processed frames that should have shown it and did not (since it was
    last seen): the detector's confidence jitters per frame and its misses persist per view
    bin, so one frame's miss is weak evidence (on smoke-v0 a clock seen on a side table was
    dropped by the next frame's miss, and the goal failed) ..."""

    remove_range_m: float = 2.0
    """... and a recorded object is removed only when it is this close: small things fall below
    the detector's visibility at a few metres even in plain view (on smoke-v0's scene_1 a book
    on a bed 2.9 m away went undetected, and a false removal costs a goal its prior)."""


class PointBox:
    """Points with their axis-aligned box: what h() asks about an object (points, box, size, centre)."""

    def __init__(self, points: np.ndarray) -> None:
        self.set_points(points)

    def set_points(self, points: np.ndarray) -> None:
        self.points = points
        self.box_min = tuple(float(v) for v in points.min(axis=0))
        self.box_max = tuple(float(v) for v in points.max(axis=0))

    @property
    def center(self) -> tuple[float, float, float]:
        return tuple(0.5 * (a + b) for a, b in zip(self.box_min, self.box_max))  # type: ignore[return-value]

    @property
    def size(self) -> tuple[float, float, float]:
        return tuple(b - a for a, b in zip(self.box_min, self.box_max))  # type: ignore[return-value]


class LiveObject(PointBox):
    """A carried object of the working graph: captions with counts, T_F, points, the mean depth
    d~ of its latest observation, the RGB histogram of its latest mask, and its carrier."""

    def __init__(
        self,
        object_id: int,
        carrier: int,
        captions: Counter,
        feature_sum: np.ndarray,
        points: np.ndarray,
        depth: float,
        histogram: np.ndarray | None,
    ) -> None:
        super().__init__(points)
        self.id = object_id
        self.carrier = carrier
        self._captions = captions
        self.feature_sum = feature_sum.astype(np.float64)
        self.depth = float(depth)
        self.histogram = histogram
        self.misses = 0  # frames that should have shown it since it was last seen
        self.last_caption = self.caption  # what the latest observation called it

    @classmethod
    def from_instance(cls, inst: Instance, carrier: int) -> LiveObject:
        counts = Counter(dict(inst.captions))
        return cls(
            inst.id,
            carrier,
            counts,
            inst.text_feature * sum(counts.values()),
            inst.points,
            inst.mean_depth,
            inst.histogram,
        )

    @property
    def captions(self) -> tuple[tuple[str, int], ...]:
        """(caption, count), most frequent first (ties by text), as ``Instance.captions``."""
        return tuple(sorted(self._captions.items(), key=lambda kv: (-kv[1], kv[0])))

    @property
    def caption(self) -> str:
        return self.captions[0][0]

    @property
    def text_feature(self) -> np.ndarray:
        norm = float(np.linalg.norm(self.feature_sum))
        return (self.feature_sum / norm if norm > 0 else self.feature_sum).astype(np.float32)

    def refresh(self, obs: Observation, feature: np.ndarray, histogram: np.ndarray | None) -> None:
        """Seen again: one more caption vote, the latest points, depth and histogram."""
        self._captions[obs.caption] += 1
        self.feature_sum = self.feature_sum + feature
        self.misses = 0
        self.last_caption = obs.caption
        self.depth = float(obs.depth)
        if histogram is not None:
            self.histogram = histogram
        self.set_points(obs.points)


@dataclass
class CarrierView:
    """A matched carrier of one frame: its points seen, their nearest xy distance to the robot,
    and the share of the carrier's x-y box the seen points' x-y box covers."""

    carrier: int
    points: np.ndarray
    distance: float
    coverage: float


@dataclass
class FrameEvidence:
    """What one frame told the graph: matched carriers (``O^cr_match``), carried objects seen
    (object id -> its observation and histogram), and the ids added and removed."""

    carriers: dict[int, CarrierView] = field(default_factory=dict)
    seen: dict[int, tuple[Observation, np.ndarray | None]] = field(default_factory=dict)
    added: list[int] = field(default_factory=list)
    removed: list[int] = field(default_factory=list)


def in_heading_half_plane(pose: Pose2D, xy: np.ndarray) -> np.ndarray:
    """O-bar_sub's test per row of ``xy``: (x_yaw, y_yaw) . (x_i - x_r, y_i - y_r) >= 0."""
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    return (math.cos(pose.yaw) * (xy[:, 0] - pose.x) + math.sin(pose.yaw) * (xy[:, 1] - pose.y)) >= 0.0


class LiveCRSG:
    """The carrier layer and carried objects of a CRSG, adapted frame by frame."""

    def __init__(
        self,
        crsg: CRSG,
        floor_plan: Sequence[FloorPlanRoomLike],
        is_carrier: Callable[[str], float],
        params: AdaptParams = AdaptParams(),
        crsg_params: CRSGParams = CRSGParams(),
    ) -> None:
        """``is_carrier``: the language model's carrier probability of a label (cached here)."""
        self.params = params
        self._is_carrier = is_carrier
        self._carrier_labels: dict[str, bool] = {}
        self.crsg_params = crsg_params
        self.floor_plan = tuple(floor_plan)
        self.carriers: dict[int, Instance] = {c: crsg.instance(c) for c in crsg.carriers}
        self.objects: dict[int, LiveObject] = {
            o: LiveObject.from_instance(crsg.instance(o), c) for o, c in crsg.carried
        }
        self._ids = itertools.count(max((i.id for i in crsg.instances), default=-1) + 1)
        self._trees = {c: cKDTree(inst.points) for c, inst in self.carriers.items()}  # queried every frame
        self._centers = {c: np.array(inst.center) for c, inst in self.carriers.items()}
        self._slot = {c: k for k, c in enumerate(self.carriers)}  # a carrier's row in the arrays below
        self._box_lo = np.array([inst.box_min for inst in self.carriers.values()], np.float64).reshape(-1, 3)
        self._box_hi = np.array([inst.box_max for inst in self.carriers.values()], np.float64).reshape(-1, 3)

    # ---- queries -----------------------------------------------------------------------------

    def carried_by(self, carrier: int) -> list[int]:
        """C(O_j) now."""
        return [o.id for o in self.objects.values() if o.carrier == carrier]

    def room_of_point(self, x: float, y: float) -> str | None:
        k = room_index(self.floor_plan, x, y)
        return None if k is None else self.floor_plan[k].name

    def room_of(self, instance_id: int) -> str | None:
        """The room of a carrier or carried object (its box centre)."""
        thing = self.carriers.get(instance_id) or self.objects.get(instance_id)
        return None if thing is None else self.room_of_point(thing.center[0], thing.center[1])

    def carrier_label(self, carrier: int) -> str:
        return self.carriers[carrier].label

    # ---- adaptation --------------------------------------------------------------------------

    def adapt(
        self,
        frame: FrameLike,
        observations: Sequence[Observation],
        features: dict[str, np.ndarray],
        camera: CameraConfig,
        update: bool = True,
    ) -> FrameEvidence:
        """Match the frame's observations to carriers and (if ``update``) add / remove / keep
        their carried objects; returns what the frame showed."""
        pose = frame.pose
        evidence = FrameEvidence()
        ids = list(self.carriers)
        if not ids or not observations:
            return evidence
        sub = [
            c for c, ok in zip(ids, in_heading_half_plane(pose, np.array([self._centers[c][:2] for c in ids]))) if ok
        ]
        carried_obs: list[Observation] = []
        matched_points: dict[int, list[np.ndarray]] = {}
        for obs in observations:
            carrier = self._match_carrier(obs, sub, features)
            if carrier is None:
                carried_obs.append(obs)
            else:
                matched_points.setdefault(carrier, []).append(obs.points)
        for c, chunks in matched_points.items():
            points = np.concatenate(chunks)
            distance = float(np.hypot(points[:, 0] - pose.x, points[:, 1] - pose.y).min())
            evidence.carriers[c] = CarrierView(c, points, distance, self._coverage(c, points))
        on_carrier: dict[int, list[Observation]] = {}
        for obs in carried_obs:
            c = self._carrier_of_observation(obs, list(evidence.carriers))
            if c is not None:
                on_carrier.setdefault(c, []).append(obs)
        rgb, labels = np.asarray(frame.rgb), np.asarray(frame.detections.label_image)
        for c, view in evidence.carriers.items():
            if view.distance > self.params.update_range_m:
                continue
            self._update_carrier(c, view, on_carrier.get(c, []), features, frame, camera, rgb, labels, evidence, update)
        return evidence

    def is_carrier_label(self, label: str) -> bool:
        if label not in self._carrier_labels:
            self._carrier_labels[label] = float(self._is_carrier(label)) >= self.crsg_params.llm_threshold
        return self._carrier_labels[label]

    def _match_carrier(self, obs: Observation, sub: Sequence[int], features: dict[str, np.ndarray]) -> int | None:
        p = self.params
        if not self.is_carrier_label(obs.label):
            return None
        lo, hi = obs.points.min(axis=0), obs.points.max(axis=0)
        centre, extent = 0.5 * (lo + hi), float(max(hi[0] - lo[0], hi[1] - lo[1]))
        rows = np.array([self._slot[c] for c in sub], np.int64)
        cmin, cmax = self._box_lo[rows], self._box_hi[rows]
        outside = np.any(centre < cmin - p.carrier_center_pad_m, axis=1) | np.any(
            centre > cmax + p.carrier_center_pad_m, axis=1
        )
        too_big = extent > np.maximum(cmax[:, 0] - cmin[:, 0], cmax[:, 1] - cmin[:, 1]) + p.carrier_size_slack_m
        best, best_key = None, None
        for c, rejected in zip(sub, (outside | too_big).tolist()):
            if rejected:
                continue
            sim = float(cosines(self.carriers[c].text_feature, features[obs.caption]))
            if sim < p.carrier_min_sim:
                continue
            share = overlap_fraction(obs.points, self._trees[c], p.overlap_m)
            if share < p.carrier_overlap:
                continue
            key = (share + sim, -c)
            if best_key is None or key > best_key:
                best, best_key = c, key
        return best

    def _coverage(self, carrier: int, points: np.ndarray) -> float:
        row = self._slot[carrier]
        cmin, cmax = self._box_lo[row, :2], self._box_hi[row, :2]
        lo = np.maximum(points[:, :2].min(axis=0), cmin)
        hi = np.minimum(points[:, :2].max(axis=0), cmax)
        area = float(np.prod(np.clip(cmax - cmin, 1e-6, None)))
        return float(np.prod(np.clip(hi - lo, 0.0, None))) / area

    def _carrier_of_observation(self, obs: Observation, carriers: Sequence[int]) -> int | None:
        """The matched carrier that carries the observation by h() (smallest contact distance)."""
        blob = PointBox(obs.points)
        best = None
        for c in carriers:
            ev = carry_evidence(self.carriers[c], blob, self.crsg_params, self._trees[c])  # type: ignore[arg-type]
            if ev.carried and (best is None or (ev.contact_distance, c) < best):
                best = (ev.contact_distance, c)
        return None if best is None else best[1]

    def _update_carrier(
        self,
        c: int,
        view: CarrierView,
        observed: list[Observation],
        features: dict[str, np.ndarray],
        frame: FrameLike,
        camera: CameraConfig,
        rgb: np.ndarray,
        labels: np.ndarray,
        evidence: FrameEvidence,
        update: bool,
    ) -> None:
        p = self.params
        recorded = [self.objects[o] for o in self.carried_by(c)]
        taken: set[int] = set()
        for obs in observed:
            hist = rgb_histogram(rgb, labels == obs.index)
            match = self._match_object(obs, [r for r in recorded if r.id not in taken], features)
            if match is not None:
                taken.add(match.id)
                if update:
                    match.refresh(obs, features[obs.caption], hist)
                evidence.seen[match.id] = (obs, hist)
            elif update:
                new = LiveObject(
                    next(self._ids), c, Counter({obs.caption: 1}), features[obs.caption], obs.points, obs.depth, hist
                )
                self.objects[new.id] = new
                evidence.added.append(new.id)
                evidence.seen[new.id] = (obs, hist)
        if not update:
            return
        seen_tree = cKDTree(view.points)
        for r in recorded:
            if r.id in taken:
                continue
            near_seen = float(nearest_distances(np.array([r.center], np.float32), seen_tree)[0]) <= p.guard_m
            if near_seen and self._in_view(r, frame, camera):
                r.misses += 1
                if r.misses >= p.misses_to_remove:
                    del self.objects[r.id]
                    evidence.removed.append(r.id)

    def _match_object(
        self, obs: Observation, recorded: Sequence[LiveObject], features: dict[str, np.ndarray]
    ) -> LiveObject | None:
        p = self.params
        lo, hi = obs.points.min(axis=0), obs.points.max(axis=0)
        floor = p.object_size_floor_m
        centre, extent = 0.5 * (lo + hi), max(float(max(hi[0] - lo[0], hi[1] - lo[1])), floor)
        best, best_key = None, None
        for r in recorded:
            gap = float(np.linalg.norm(np.array(r.center) - centre))
            r_extent = max(max(r.size[0], r.size[1]), floor)
            sim = float(cosines(r.text_feature, features[obs.caption]))
            if (
                gap > p.object_match_m
                or sim < p.object_min_sim
                or max(extent, r_extent) / min(extent, r_extent) > p.object_size_ratio
            ):
                continue
            key = (sim - gap, -r.id)
            if best_key is None or key > best_key:
                best, best_key = r, key
        return best

    def _in_view(self, obj: LiveObject, frame: FrameLike, camera: CameraConfig) -> bool:
        """Whether the object's centre projects inside the image, unoccluded by the depth image,
        within ``remove_range_m``, large enough to be detected (``min_visible_px``)."""
        pose, point, size = frame.pose, obj.center, obj.size
        dx, dy = point[0] - pose.x, point[1] - pose.y
        forward = math.cos(pose.yaw) * dx + math.sin(pose.yaw) * dy
        right = math.sin(pose.yaw) * dx - math.cos(pose.yaw) * dy
        if forward <= 0.1 or math.hypot(dx, dy) > self.params.remove_range_m:
            return False
        f = camera.focal_px
        u = int(math.floor(camera.width / 2 + f * right / forward))
        v = int(math.floor(camera.height / 2 - f * (point[2] - camera.mount_height) / forward))
        if not (0 <= u < camera.width and 0 <= v < camera.height):
            return False
        down = max(camera.mount_height - point[2], 0.0) / math.hypot(dx, dy)  # the top seen foreshortened
        tall = max(size[2], min(size[0], size[1]) * down)
        if (max(size[0], size[1]) * f / forward) * (tall * f / forward) < self.params.min_visible_px:
            return False
        depth = float(np.asarray(frame.depth)[v, u])
        return depth <= 0 or depth >= forward - self.params.occlusion_slack_m
