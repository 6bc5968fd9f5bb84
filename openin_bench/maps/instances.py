"""The agent-side 3D instance map: detections of RGB-D frames fused into object instances.

Follows ConceptGraphs (Gu et al. 2024; github.com/concept-graphs/concept-graphs, read at
commit 5c4da70), re-written for this harness:

- per detection, the mask's pixels are back-projected to world points (``nav.pointcloud``),
  voxel down-sampled and cleaned by DBSCAN keeping the largest cluster
  (``conceptgraph/slam/utils.py``: ``create_object_pcd``, ``process_pcd``, ``pcd_denoise_dbscan``);
- association, frame by frame: the spatial similarity of a detection to an instance is the
  fraction of the detection's points within ``overlap_distance_m`` of the instance's points
  (KD-tree nearest distances; ``utils.py: compute_overlap_matrix_2set``), the visual
  similarity is the SBERT cosine of the detection's caption to the instance's text feature
  (ConceptGraphs uses CLIP image features here: ``mapping.py: compute_visual_similarities``;
  the paper's instances carry SBERT caption features, and our front end has no CLIP). They
  are summed (``mapping.py: aggregate_similarities``, ``match_method=sim_sum``), pairs below
  ``sim_threshold`` are dropped, and each detection merges into its best instance or starts a
  new one (``mapping.py: merge_detections_to_objects``, ``utils.py: merge_obj2_into_obj1``);
- afterwards: DBSCAN denoising of every instance (``utils.py: denoise_objects``), removal of
  instances seen too few times (``filter_objects``) and merging of instances that overlap
  strongly and have similar captions (``compute_overlap_matrix``, ``merge_overlap_objects``);
  a second merge rule of ours (not in ConceptGraphs) joins instances whose boxes nest and
  whose captions agree: furniture seen from two sides shares few points but one box.

Boxes are axis-aligned (min / max of the points, what Open3D's ``AxisAlignedBoundingBox``
gives); nearest distances come from Open3D's KD-tree (``compute_point_cloud_distance``).

Every instance keeps the paper's caption list ``cap_i`` (with counts) and SBERT text feature
``T_F_i`` (caption features averaged with their counts as weights, L2-normalised), the RGB
histogram and crop of its best view (largest mask), its voxelised world points and box.

Thresholds were chosen on the survey of ``scene_1`` (smoke-v0, 160x120) and on hand-made
cases only, never on the other committed scenes; each parameter's docstring says how.
Inputs are structural (``maps.inputs``): the ground-truth scene is never seen.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree

from openin_bench.maps.inputs import FrameLike, SurveyLike
from openin_bench.nav.pointcloud import backproject
from openin_bench.perception.histogram import rgb_histogram
from openin_bench.perception.sbert import TextEncoder, cosines, get_encoder
from openin_bench.types import CameraConfig

o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class FusionParams:
    """Every threshold of the instance fusion. Lengths in metres."""

    reference_width_px: int = 160
    """Images wider than this are subsampled with pixel stride ``width // reference_width_px``
    before back-projection (unless ``pixel_stride`` is set), so a 320x240 survey costs about
    what a 160x120 one does; 160 px wide still gives a few dozen points on a cup at 2 m."""

    pixel_stride: int | None = None
    """Explicit pixel stride (every n-th row and column); ``None``: from ``reference_width_px``."""

    max_depth_m: float = 7.0
    """Pixels farther than this are ignored: beyond it a 160 px wide image samples surfaces
    more sparsely than 7 cm per pixel, and the survey sees every room from inside it. On
    scene_1, 5, 7, 10 and 20 m fuse the same 43 objects (5 m: one false-positive instance
    fewer)."""

    voxel_size_m: float = 0.025
    """Voxel down-sampling size of detection and instance clouds (ConceptGraphs'
    ``downsample_voxel_size``, 2.5 cm); below the size of the smallest detectable objects."""

    detection_dbscan_eps_m: float = 0.25
    """DBSCAN radius for one detection's cloud (keep the largest cluster). Generous because
    the camera (0.88 m high) sees carrier tops at grazing angles, their pixel rows tens of cm
    apart: on scene_1 a 10 cm radius (ConceptGraphs' README ``dbscan_eps``) cut over 30 % of
    the points of 50 of the 309 detections with >= 200 voxels, 25 cm of 11 (and two fewer
    split instances); it still cuts masks spanning a depth jump."""

    dbscan_eps_m: float = 0.15
    """DBSCAN radius for the final denoising of a fused instance (denser than one view than
    a single detection; 0.1 and 0.15 give the same map on scene_1)."""

    dbscan_min_points: int = 3
    """DBSCAN core-point count, in pooled cells (``DBSCAN_CELLS_PER_EPS``): a core needs two
    occupied cells beside its own within eps."""

    min_detection_points: int = 5
    """Detections with fewer (voxelised) points are dropped (ConceptGraphs' base.yaml
    ``min_points_threshold``: 16 at full resolution). On scene_1 at 160x120, 3-10 give the
    same map, 16 loses a phone."""

    overlap_distance_m: float = 0.05
    """A detection point overlaps an instance when an instance point is within this distance
    (ConceptGraphs: one voxel). Two voxels here: at 160x120 the source pixels lie 3 cm apart
    per metre of depth, so the same surface seen from two spots rarely coincides to 2.5 cm.
    On scene_1, 2.5 cm gives the same map, 10 cm one false-positive instance more."""

    phys_bias: float = 0.0
    """ConceptGraphs' weighting: sim = (1 + b) * spatial + (1 - b) * visual; 0 = plain sum."""

    sim_threshold: float = 1.2
    """Association threshold on the summed similarity (ConceptGraphs' README value with
    ``spatial_sim_type=overlap, match_method=sim_sum``). With identical captions (visual 1.0)
    20 % point overlap suffices; a caption of another object (SBERT ~0.1-0.5 on scene_1)
    needs 70-90 %. On scene_1, 1.3 gives the same map, 1.1 one false-positive instance more."""

    merge_overlap: float = 0.7
    """Post-pass: merge instance i into j when this fraction of i's points lies near j's
    (ConceptGraphs' ``merge_overlap_thresh``) ..."""

    merge_text_sim: float = 0.7
    """... and their text features have more than this cosine similarity
    (ConceptGraphs' ``merge_text_sim_thresh``)."""

    merge_box_containment: float = 0.9
    """Post-pass, second rule: also merge two instances when the intersection of their boxes
    is at least this fraction of the smaller box ... On scene_1 the point-overlap rule left
    five pieces of furniture split in two (a fridge, a toilet, a counter, an armchair and a
    coffee table seen from different sides share few points within 5 cm), each pair with
    box containment >= 0.98."""

    merge_box_text_sim: float = 0.5
    """... and their text features have more than this cosine similarity. Objects standing
    inside a carrier's box (books on a bed below its headboard) have containment 1.0 but text
    similarity <= 0.31 to it on scene_1; the split pairs above 0.64 (label and colour
    confusion: "a red wooden side table" / "a brown wooden coffee table"). 0.5 is mid-gap."""

    min_views: int = 2
    """Instances merged from fewer detections are dropped (ConceptGraphs'
    ``obj_min_detections`` is 3). The survey turns in 30 deg steps with a 79 deg HFOV, so
    anything seen from a spot is in 2-3 frames; a false positive mostly lands in one. On
    scene_1: 1 keeps 6 false-positive instances (2 at 2), 3 loses 3 of the 22 small objects."""

    min_points: int = 5
    """Instances with fewer points after denoising are dropped."""

    max_points: int = 5000
    """Cap on an instance's stored points (an evenly spaced subset beyond it). Uncapped, the
    largest scene_1 instances (beds, fridge) reach 5500-6500 voxels, 68k points in all; the
    cap bounds association cost and the JSON size and leaves the scene_1 map unchanged."""

    histogram_bins: int = 8
    """K of the paper's RGB histogram (bins per channel) of the best view."""

    def stride(self, camera: CameraConfig) -> int:
        if self.pixel_stride is not None:
            return max(1, int(self.pixel_stride))
        return max(1, camera.width // self.reference_width_px)


@dataclass(frozen=True, eq=False)
class Instance:
    """One fused object instance O_i of the map (paper: caption list cap_i, text feature T_F_i).

    ``captions`` / ``labels``: (text, count) pairs, most frequent first (ties by text).
    ``best_view``: (frame index, mask area in pixels) of the largest mask; ``histogram`` and
    ``crop`` come from it. ``points``: (N, 3) float32 world points, voxelised and capped.
    ``frames``: indices of the frames that contributed detections.
    """

    id: int
    captions: tuple[tuple[str, int], ...]
    labels: tuple[tuple[str, int], ...]
    text_feature: np.ndarray
    histogram: np.ndarray
    crop: np.ndarray
    best_view: tuple[int, int]
    points: np.ndarray
    box_min: Vec3
    box_max: Vec3
    n_views: int
    mean_confidence: float
    mean_depth: float
    frames: tuple[int, ...]

    @property
    def caption(self) -> str:
        """The most frequent caption."""
        return self.captions[0][0]

    @property
    def label(self) -> str:
        """The most frequent label."""
        return self.labels[0][0]

    def top_captions(self, k: int = 3) -> tuple[str, ...]:
        """The ``k`` most frequent captions (the paper gives the LLM the three most frequent)."""
        return tuple(c for c, _ in self.captions[:k])

    @property
    def center(self) -> Vec3:
        return tuple(0.5 * (a + b) for a, b in zip(self.box_min, self.box_max))  # type: ignore[return-value]

    @property
    def size(self) -> Vec3:
        return tuple(b - a for a, b in zip(self.box_min, self.box_max))  # type: ignore[return-value]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Instance):
            return NotImplemented
        for name in self.__dataclass_fields__:
            a, b = getattr(self, name), getattr(other, name)
            if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
                if not (
                    isinstance(a, np.ndarray)
                    and isinstance(b, np.ndarray)
                    and a.dtype == b.dtype
                    and np.array_equal(a, b)
                ):
                    return False
            elif a != b:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]


# ----------------------------------------------------------------------------- point clouds


def as_cloud(points: np.ndarray) -> o3d.geometry.PointCloud:
    """An Open3D cloud of (N, 3) points."""
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, np.float64).reshape(-1, 3)))


def voxel_down(points: np.ndarray, voxel: float) -> np.ndarray:
    """Open3D voxel down-sampling (one point, the mean, per occupied voxel); float32."""
    if len(points) == 0:
        return np.zeros((0, 3), np.float32)
    return np.asarray(as_cloud(points).voxel_down_sample(voxel).points, np.float32)


DBSCAN_CELLS_PER_EPS = 3
"""DBSCAN runs on the points pooled into cells of eps / 3: Open3D's DBSCAN cost grows with
the neighbours within eps, ~300 per point for a 25 cm radius over 2.5 cm voxels, ~30 after
pooling; a cell's points share its cluster (the cell is far smaller than the radius)."""


def cell_means(points: np.ndarray, cell: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """(len(counts), 3) float64 means of the points in each cell (``cell``: each point's cell, ``counts``: the
    points per cell), summed in point order as ``np.add.at`` would (bincount is its fast equal)."""
    sums = np.stack([np.bincount(cell, weights=points[:, k], minlength=len(counts)) for k in range(3)], axis=1)
    return sums / counts[:, None]


def largest_cluster(points: np.ndarray, eps: float, min_points: int) -> np.ndarray:
    """The largest DBSCAN cluster of ``points`` (ConceptGraphs' ``pcd_denoise_dbscan``).

    Clustered on cell means (cells of ``eps / DBSCAN_CELLS_PER_EPS``), a point keeps its
    cell's label; ``min_points`` counts cells. Without any cluster, or if the largest has
    fewer than 5 points, the input is returned (an object of one or two cells is kept whole).
    """
    if len(points) < 5:
        return points
    cell = eps / DBSCAN_CELLS_PER_EPS
    keys = np.floor(points / cell).astype(np.int64)
    keys -= keys.min(axis=0)
    dims = keys.max(axis=0) + 1
    flat = (keys[:, 0] * dims[1] + keys[:, 1]) * dims[2] + keys[:, 2]  # one int per cell: a fast 1-D unique
    _, inverse, counts = np.unique(flat, return_inverse=True, return_counts=True)
    centres = cell_means(points, inverse.reshape(-1), counts)
    labels = np.asarray(as_cloud(centres).cluster_dbscan(eps=eps, min_points=min_points))[inverse]
    clustered = labels[labels >= 0]
    if len(clustered) == 0:
        return points
    sizes = np.bincount(clustered)
    best = int(np.argmax(sizes))  # lowest label on ties: deterministic
    if sizes[best] < 5:
        return points
    return points[labels == best]


def nearest_distances(query: np.ndarray, target: np.ndarray | o3d.geometry.PointCloud | cKDTree) -> np.ndarray:
    """Per query point, the distance to the nearest target point (Open3D KD-tree; a prebuilt
    SciPy ``cKDTree`` of the target is queried as it is, for targets queried many times)."""
    if isinstance(target, cKDTree):
        return target.query(np.asarray(query, np.float64).reshape(-1, 3))[0] if len(query) else np.zeros(0)
    target_cloud = target if isinstance(target, o3d.geometry.PointCloud) else as_cloud(target)
    if len(query) == 0:
        return np.zeros(0)
    if len(target_cloud.points) == 0:
        return np.full(len(query), np.inf)
    return np.asarray(as_cloud(query).compute_point_cloud_distance(target_cloud))


def cap_points(points: np.ndarray, limit: int) -> np.ndarray:
    """At most ``limit`` points: an evenly spaced subset (deterministic)."""
    if len(points) <= limit:
        return points
    return points[np.linspace(0, len(points) - 1, limit).astype(np.int64)]


# ----------------------------------------------------------------------------- fusion state


@dataclass
class Observation:
    """One detection's cleaned world-point cloud and what the detector said about it."""

    frame: int
    index: int  # index into the frame's detection items / label-image value
    points: np.ndarray
    caption: str
    label: str
    confidence: float
    depth: float  # mean z-depth of its pixels
    area: int


class _Track:
    """A mutable instance during fusion (ConceptGraphs' map object dict)."""

    def __init__(self, obs: Observation, features: dict[str, np.ndarray]) -> None:
        self.features = features
        self.points = obs.points
        self._cloud: o3d.geometry.PointCloud | None = None
        self.captions: Counter[str] = Counter({obs.caption: 1})
        self.labels: Counter[str] = Counter({obs.label: 1})
        self.feature_sum = features[obs.caption].astype(np.float64)
        self.n_views = 1
        self.confidence_sum = obs.confidence
        self.depth_sum = obs.depth
        self.best = (obs.area, -obs.frame, -obs.index)  # max wins: largest area, then earliest
        self.frames = {obs.frame}
        self._update_box()

    def _update_box(self) -> None:
        self.lo, self.hi = self.points.min(axis=0), self.points.max(axis=0)
        self._cloud = None

    @property
    def cloud(self) -> o3d.geometry.PointCloud:
        if self._cloud is None:
            self._cloud = as_cloud(self.points)
        return self._cloud

    @property
    def text_feature(self) -> np.ndarray:
        norm = float(np.linalg.norm(self.feature_sum))
        return (self.feature_sum / norm if norm > 0 else self.feature_sum).astype(np.float32)

    def set_points(self, points: np.ndarray, params: FusionParams) -> None:
        self.points = cap_points(points, params.max_points)
        self._update_box()

    def add(self, obs: Observation, params: FusionParams) -> None:
        """Merge a detection (``merge_obj2_into_obj1`` with ``run_dbscan=False``)."""
        self.set_points(voxel_down(np.concatenate([self.points, obs.points]), params.voxel_size_m), params)
        self.captions[obs.caption] += 1
        self.labels[obs.label] += 1
        self.feature_sum += self.features[obs.caption]
        self.n_views += 1
        self.confidence_sum += obs.confidence
        self.depth_sum += obs.depth
        self.best = max(self.best, (obs.area, -obs.frame, -obs.index))
        self.frames.add(obs.frame)

    def absorb(self, other: _Track, params: FusionParams) -> None:
        """Merge another instance into this one (post-pass, with DBSCAN, as ConceptGraphs)."""
        merged = voxel_down(np.concatenate([self.points, other.points]), params.voxel_size_m)
        self.set_points(largest_cluster(merged, params.dbscan_eps_m, params.dbscan_min_points), params)
        self.captions.update(other.captions)
        self.labels.update(other.labels)
        self.feature_sum = self.feature_sum + other.feature_sum
        self.n_views += other.n_views
        self.confidence_sum += other.confidence_sum
        self.depth_sum += other.depth_sum
        self.best = max(self.best, other.best)
        self.frames |= other.frames


# ----------------------------------------------------------------------------- steps


def frame_observations(
    frame: FrameLike, frame_index: int, camera: CameraConfig, params: FusionParams = FusionParams()
) -> list[Observation]:
    """The cleaned world-point cloud of every detection of one frame, one back-projection.

    Pixels are subsampled by the stride first; each detection's points are voxel
    down-sampled and reduced to their largest DBSCAN cluster; too small ones are dropped.
    """
    detections = frame.detections
    items = detections.items
    if len(items) == 0:
        return []
    stride = params.stride(camera)
    label_image = np.asarray(detections.label_image)
    foreground = label_image >= 0
    max_range = min(params.max_depth_m, camera.far)
    points = backproject(frame.depth, frame.pose, camera, mask=foreground, stride=stride, max_range=max_range)
    depth = np.asarray(frame.depth)[::stride, ::stride]
    keep = (depth > 0) & (depth <= max_range) & foreground[::stride, ::stride]  # backproject's selection
    labels, depths = label_image[::stride, ::stride][keep], depth[keep]
    if len(labels) != len(points):  # pragma: no cover - guards a change of backproject's selection
        raise RuntimeError("backproject selected other pixels than expected")
    order = np.argsort(labels, kind="stable")
    labels, depths, points = labels[order], depths[order], points[order]
    values, starts, counts = np.unique(labels, return_index=True, return_counts=True)
    found = []
    for k, start, count in zip(values.tolist(), starts.tolist(), counts.tolist()):
        if count < params.min_detection_points or k >= len(items):
            continue
        cloud = voxel_down(points[start : start + count], params.voxel_size_m)
        cloud = largest_cluster(cloud, params.detection_dbscan_eps_m, params.dbscan_min_points)
        if len(cloud) < params.min_detection_points:
            continue
        item = items[k]
        found.append(
            Observation(
                frame_index,
                k,
                cloud,
                item.caption,
                item.label,
                float(item.confidence),
                float(depths[start : start + count].mean()),
                int(item.area_px),
            )
        )
    return found


def _boxes_near(lo: np.ndarray, hi: np.ndarray, los: np.ndarray, his: np.ndarray, pad: float) -> np.ndarray:
    """Which boxes (los, his: (N, 3)) intersect the box (lo, hi) grown by ``pad``."""
    return np.all((los <= hi + pad) & (his >= lo - pad), axis=1)


def overlap_fraction(
    query: np.ndarray, target: np.ndarray | o3d.geometry.PointCloud | cKDTree, distance: float
) -> float:
    """Fraction of ``query`` points with a ``target`` point within ``distance`` (KD-tree)."""
    if len(query) == 0:
        return 0.0
    if isinstance(target, cKDTree):  # searches pruned at ``distance``: a farther neighbour comes back inf, uncounted
        pruned = target.query(np.asarray(query, np.float64).reshape(-1, 3), distance_upper_bound=distance)[0]
        return float(np.mean(pruned < distance))
    return float(np.mean(nearest_distances(query, target) < distance))


def _associate(
    tracks: list[_Track], observations: list[Observation], features: dict[str, np.ndarray], params: FusionParams
) -> None:
    """Merge one frame's observations into the tracks (or start new ones), in place."""
    if not observations:
        return
    targets: list[int | None] = []
    if tracks:
        los = np.stack([t.lo for t in tracks])
        his = np.stack([t.hi for t in tracks])
        feats = np.stack([t.text_feature for t in tracks])
        for obs in observations:
            lo, hi = obs.points.min(axis=0), obs.points.max(axis=0)
            near = np.flatnonzero(_boxes_near(lo, hi, los, his, params.overlap_distance_m))
            best, best_sim = None, -np.inf
            if len(near):
                visual = cosines(feats[near], features[obs.caption])
                for n, vis in zip(near.tolist(), visual.tolist()):
                    spatial = overlap_fraction(obs.points, tracks[n].cloud, params.overlap_distance_m)
                    if spatial <= 0.0:
                        continue
                    sim = (1 + params.phys_bias) * spatial + (1 - params.phys_bias) * vis
                    if sim >= params.sim_threshold and sim > best_sim:
                        best, best_sim = n, sim
            targets.append(best)
    else:
        targets = [None] * len(observations)
    for obs, target in zip(observations, targets):  # similarities against the map before this frame
        if target is None:
            tracks.append(_Track(obs, features))
        else:
            tracks[target].add(obs, params)


def box_containment(lo_a: np.ndarray, hi_a: np.ndarray, lo_b: np.ndarray, hi_b: np.ndarray) -> float:
    """Volume of the intersection of two axis-aligned boxes over the smaller box's volume."""
    inter = float(np.prod(np.clip(np.minimum(hi_a, hi_b) - np.maximum(lo_a, lo_b), 0.0, None)))
    smaller = min(float(np.prod(hi_a - lo_a)), float(np.prod(hi_b - lo_b)))
    return inter / max(smaller, 1e-9)


def _merge_pass(tracks: list[_Track], params: FusionParams) -> tuple[list[_Track], int]:
    """One pass of ConceptGraphs' ``merge_overlap_objects`` (pairs by decreasing score), plus
    the box-containment rule; returns the kept tracks and the number of merges."""
    n = len(tracks)
    los = np.stack([t.lo for t in tracks])
    his = np.stack([t.hi for t in tracks])
    feats = np.stack([t.text_feature for t in tracks])
    pairs = []  # (-score, absorbed, absorber)
    for i in range(n):
        for j in np.flatnonzero(_boxes_near(los[i], his[i], los, his, params.overlap_distance_m)).tolist():
            if i == j:
                continue
            text = float(cosines(feats[i], feats[j]))
            if text > params.merge_text_sim:
                ratio = overlap_fraction(tracks[i].points, tracks[j].cloud, params.overlap_distance_m)
                if ratio > params.merge_overlap:  # i is (mostly) contained in j
                    pairs.append((-ratio, i, j))
                    continue
            if i < j and text > params.merge_box_text_sim:
                contained = box_containment(los[i], his[i], los[j], his[j])
                if contained >= params.merge_box_containment:
                    small, big = (i, j) if len(tracks[i].points) <= len(tracks[j].points) else (j, i)
                    pairs.append((-contained, small, big))
    kept = [True] * n
    merges = 0
    for _, i, j in sorted(pairs):
        if kept[i] and kept[j]:
            tracks[j].absorb(tracks[i], params)
            kept[i] = False
            merges += 1
    return [t for t, k in zip(tracks, kept) if k], merges


def _merge_overlapping(tracks: list[_Track], params: FusionParams, max_passes: int = 4) -> list[_Track]:
    """Merge passes until nothing merges (a merged instance's new box may contain another)."""
    for _ in range(max_passes):
        if len(tracks) < 2:
            break
        tracks, merges = _merge_pass(tracks, params)
        if merges == 0:
            break
    return tracks


def _sorted_counts(counter: Counter[str]) -> tuple[tuple[str, int], ...]:
    return tuple(sorted(counter.items(), key=lambda kv: (-kv[1], kv[0])))


def _finish(track: _Track, instance_id: int, frames: Sequence[FrameLike], params: FusionParams) -> Instance:
    area, neg_frame, neg_index = track.best
    frame = frames[-neg_frame]
    mask = np.asarray(frame.detections.label_image) == -neg_index
    x0, y0, x1, y1 = frame.detections.items[-neg_index].box
    rgb = np.asarray(frame.rgb)
    return Instance(
        id=instance_id,
        captions=_sorted_counts(track.captions),
        labels=_sorted_counts(track.labels),
        text_feature=track.text_feature,
        histogram=rgb_histogram(rgb, mask, bins=params.histogram_bins),
        crop=np.ascontiguousarray(rgb[y0:y1, x0:x1, :3]),
        best_view=(-neg_frame, int(area)),
        points=np.ascontiguousarray(track.points, np.float32),
        box_min=tuple(float(v) for v in track.lo),  # type: ignore[arg-type]
        box_max=tuple(float(v) for v in track.hi),  # type: ignore[arg-type]
        n_views=track.n_views,
        mean_confidence=track.confidence_sum / track.n_views,
        mean_depth=track.depth_sum / track.n_views,
        frames=tuple(sorted(track.frames)),
    )


def fuse_instances(
    frames: Sequence[FrameLike],
    camera: CameraConfig,
    encoder: TextEncoder | None = None,
    params: FusionParams = FusionParams(),
) -> tuple[Instance, ...]:
    """The instance map of ``frames`` (in order): association, denoising, filtering, merging.

    All captions are SBERT-encoded in one batch up front. Instance ids are 0..n-1 in order
    of first detection; the result is deterministic.
    """
    encoder = encoder or get_encoder()
    captions = sorted({item.caption for frame in frames for item in frame.detections.items})
    features = dict(zip(captions, encoder.encode(captions)))
    tracks: list[_Track] = []
    for index, frame in enumerate(frames):
        _associate(tracks, frame_observations(frame, index, camera, params), features, params)
    for track in tracks:  # denoise_objects
        cleaned = largest_cluster(track.points, params.dbscan_eps_m, params.dbscan_min_points)
        if len(cleaned) >= 4:
            track.set_points(cleaned, params)
    tracks = [t for t in tracks if t.n_views >= params.min_views and len(t.points) >= params.min_points]
    tracks = _merge_overlapping(tracks, params)
    return tuple(_finish(t, i, frames, params) for i, t in enumerate(tracks))


def fuse_survey(
    survey: SurveyLike, encoder: TextEncoder | None = None, params: FusionParams = FusionParams()
) -> tuple[Instance, ...]:
    """``fuse_instances`` over a survey's frames with its camera."""
    return fuse_instances(survey.frames, survey.camera, encoder, params)
