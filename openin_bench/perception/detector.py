"""Simulated open-vocabulary detector + captioner: a STAND-IN for CropFormer + Tokenize Anything.

It reads the renderer's instance segmentation (ground truth) and emits what a real front end
would: per detection a mask (via a per-frame label image), a label, a caption and a confidence,
degraded by an explicit, seeded noise model (``DetectorNoise``, part of a suite's version).
No scene id and no ground-truth category leave this module: the item order is shuffled every
frame, so a label-image value means nothing across frames.

The noise behaves like a real detector's, so that it cannot be inverted:
- confidence is a calibrated score in logit space: a visibility term of distance and mask
  area, plus a persistent appearance bias per object, a bias per (object, view bin) and a
  small per-frame jitter. A confused label carries no confidence penalty of its own: right and
  wrong labels overlap, related only through what a view shows (far, small, look-alike);
- errors persist: misses, label and colour confusions are drawn per (object, view bin)
  (bearing from the object in 45 deg sectors, distance in octaves), so nearby views repeat
  them, and some objects are look-alikes of another label from every side;
- false positives ("phantoms") are silhouettes of the home's object categories at their
  metric size, standing on carrier tops, captioned with the same grammar, under the same
  confidence model and ``min_confidence`` cut, persistent per (carrier, view bin);
- confusions go only into labels that exist in the homes, colour confusions only into colours
  the object's category comes in; every caption is "<colour> <material> <label>".

False positives overlap every agent threshold, as a real open-vocabulary detector's do (a
tail above 0.55 and above 0.7), because a phantom's confidence is the same logit model as a
real detection's (visibility of its metric silhouette at its depth, plus biases drawn with the
same spread). Measured (noise version 2) on the scene_1 survey tour (``survey_poses``, 211
frames, the scene's own placement), detector seeds 0-4 each with ``default_rng(seed)`` for the
frame jitter, sources from ``detect_with_sources``; share of reported detections with
confidence >= 0.4 / 0.55 / 0.7:

===========================  =======  ====================  ====================
kind                         camera   n                     >= 0.4 / 0.55 / 0.7
===========================  =======  ====================  ====================
phantoms (false positives)   320x240  133 (0.13 per frame)  0.68 / 0.52 / 0.37
small objects, right label   320x240  1059                  0.81 / 0.67 / 0.48
small objects, wrong label   320x240  125                   0.68 / 0.51 / 0.33
furniture                    320x240  2791                  0.87 / 0.80 / 0.71
phantoms (false positives)   160x120  56 (0.05 per frame)   0.84 / 0.55 / 0.25
small objects, right label   160x120  628                   0.78 / 0.57 / 0.36
small objects, wrong label   160x120  68                    0.59 / 0.53 / 0.32
===========================  =======  ====================  ====================

so raising tau from 0.4 to 0.55 or 0.7 removes false positives and true detections at
similar rates; no threshold is free of false positives. (Version 1 drew them uniform on
(0.1, 0.45): only a 0.4 threshold ever saw one.) A hand-seeded reference setting pins this in
``tests/test_perception.py``: a coffee table filling the lower frame at 3.5 m, a 7 x 14 px
cup on it and ``phantom_prob=1`` with a 0.12 x 0.3 m silhouette, detector seeds 0-399: of
400 phantoms 0.87 / 0.645 / 0.28 reach 0.4 / 0.55 / 0.7, of 389 cup detections
0.84 / 0.55 / 0.22.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from statistics import NormalDist

import numpy as np

from openin_bench.perception.pixel_stats import boxes_and_middle_depths, pixel_counts, relabel, row_runs
from openin_bench.types import CameraConfig, Frame, Vec3

# Hues an observer confuses at range (the colour noise below).
NEIGHBOUR_COLORS: dict[str, tuple[str, ...]] = {
    "red": ("orange", "pink", "brown"),
    "orange": ("red", "yellow", "brown"),
    "yellow": ("orange", "white"),
    "green": ("blue", "grey"),
    "blue": ("purple", "green", "black"),
    "purple": ("blue", "pink"),
    "pink": ("red", "purple", "white"),
    "brown": ("red", "orange", "black"),
    "black": ("grey", "blue", "brown"),
    "white": ("grey", "yellow"),
    "grey": ("white", "black"),
}

NOISE_VERSION = 2  # bump on any change of the noise model that can move a number
PHANTOM_DEPTH_BAND_M = 0.3  # a phantom covers the carrier pixels within this depth of its anchor


@dataclass(frozen=True)
class ObjectFacts:
    """Ground truth the detector may describe about one scene id (furniture or small object).

    ``position`` (world centre) anchors the view bins; ``colors`` are the colours the category
    comes in (colour confusions stay inside them; empty: any neighbouring hue).
    """

    category: str
    color: str | None = None
    material: str | None = None
    is_carrier: bool = False
    position: Vec3 | None = None
    colors: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class PhantomView:
    """A category's silhouette seen from ``elevation_deg`` above the horizontal, at metric size."""

    elevation_deg: float
    size_m: tuple[float, float]  # width, height of the silhouette's box
    silhouette: np.ndarray  # (h, w) bool, row 0 at the top


@dataclass(frozen=True, eq=False)
class Phantom:
    """What a false positive looks like: a category of the home, seen from several sides."""

    label: str
    colors: tuple[str, ...]
    material: str | None
    views: tuple[PhantomView, ...]


@dataclass(frozen=True, eq=False)
class FrontEnd:
    """What the harness tells the simulated detector: facts per scene id, the camera, phantoms."""

    facts: Mapping[str, ObjectFacts]
    camera: CameraConfig
    phantoms: tuple[Phantom, ...] = ()


@dataclass(frozen=True)
class DetectorNoise:
    """Every parameter of the noise model. Distances are median mask depths in metres.

    The visibility term and the confusion ramps are the noise model of version 1; the
    persistence, bias and phantom parameters were chosen on scene_1 survey frames so that the
    per-frame recall, confusion and false-positive rates stay near version 1's (the leak
    probes of ``openin-bench bench leaks`` were run on scene_1 only).
    """

    seed: int = 0  # the detector's identity: which objects and views it gets wrong
    min_area_px: int = 20  # smaller visible regions are never detected
    conf_max: float = 0.95
    conf_mid_m: float = 4.5  # the distance term is a logistic falling around here ...
    conf_scale_m: float = 0.75
    conf_far_floor: float = 0.3  # ... down to this fraction (large far things stay detectable)
    area_half_px: float = 40.0  # area term area / (area + area_half_px)
    object_bias_sigma: float = 0.6  # logit sd of an object's persistent appearance bias
    view_bias_sigma: float = 0.4  # logit sd of the bias per (object, view bin)
    frame_sigma: float = 0.15  # logit sd of the per-frame jitter
    min_confidence: float = 0.15  # detections below are missed (phantoms too)
    miss_prob: float = 0.03  # extra misses, per (object, view bin)
    view_bin_deg: float = 45.0  # bearing sectors around an object
    ramp_near_m: float = 1.0  # label / colour confusion ramps linearly between these distances
    ramp_far_m: float = 6.0
    label_confusion_near: float = 0.02
    label_confusion_far: float = 0.35
    lookalike_prob: float = 0.1  # objects that resemble another label of their group ...
    lookalike_rate: float = 0.5  # ... and are called by it in this share of their view bins
    color_confusion_near: float = 0.02
    color_confusion_far: float = 0.4
    phantom_prob: float = 0.06  # per (visible carrier, view bin): a phantom stands on its top
    phantom_bias: float = 0.0  # logit shift of a phantom's confidence: none, the same model as real ones
    label_groups: tuple[tuple[str, ...], ...] = (
        ("cup", "mug", "bowl"),
        ("bottle", "vase"),
        ("remote", "phone"),
        ("book", "laptop"),
    )
    carrier_label_groups: tuple[tuple[str, ...], ...] = (
        ("side table", "nightstand", "coffee table"),
        ("desk", "dining table"),
        ("sofa", "armchair"),
        ("shelf", "tv stand"),
        ("dresser", "bathroom cabinet"),
        ("counter", "kitchen island"),
    )


@dataclass(frozen=True)
class Detection:
    """One detected region. ``box`` is (x0, y0, x1, y1) in pixels, x1/y1 exclusive."""

    caption: str
    label: str
    confidence: float
    box: tuple[int, int, int, int]
    area_px: int


@dataclass(frozen=True, eq=False)
class Detections:
    """A frame's detections: ``label_image`` (H, W) int16, -1 background, else an index into ``items``."""

    label_image: np.ndarray
    items: tuple[Detection, ...]


def detection_masks(detections: Detections) -> list[np.ndarray]:
    """Boolean (H, W) mask of each item, in ``items`` order."""
    return [detections.label_image == k for k in range(len(detections.items))]


def caption(label: str, color: str | None, material: str | None) -> str:
    """Caption of a region, e.g. "a black ceramic mug", "a brown wooden coffee table"."""
    words = " ".join(w for w in (color, material, label) if w)
    return ("an " if words[0] in "aeiou" else "a ") + words


def detect(
    frame: Frame,
    front: FrontEnd,
    rng: np.random.Generator,
    noise: DetectorNoise = DetectorNoise(),
    runs: np.ndarray | None = None,
) -> Detections:
    """Detect and caption the instances visible in ``frame`` under ``noise``; jitter from ``rng``.
    ``runs``: the frame's ``pixel_stats.row_runs`` if the caller has them (read here otherwise)."""
    return detect_with_sources(frame, front, rng, noise, runs)[0]


def detect_with_sources(
    frame: Frame,
    front: FrontEnd,
    rng: np.random.Generator,
    noise: DetectorNoise = DetectorNoise(),
    runs: np.ndarray | None = None,
) -> tuple[Detections, tuple[str | None, ...]]:
    """``detect`` plus, per item, the scene id it shows (None for a phantom): for evaluation only."""
    camera_xy = (frame.pose.x, frame.pose.y)
    runs = row_runs(frame.instance) if runs is None else runs
    counts = pixel_counts(runs, len(frame.ids))  # [0]: background; a fresh array
    instance, counts, phantom_of = _with_phantoms(frame, front, noise, camera_xy, counts)
    if instance is not frame.instance:  # phantoms drawn on a copy
        runs = row_runs(instance)
    stats = _instance_stats(runs, frame.depth, noise.min_area_px, counts)
    jitter = rng.normal(0.0, noise.frame_sigma, len(stats["index"]))

    found: list[tuple[Detection, int, str | None]] = []  # (detection, index in the map, scene id)
    columns = zip(stats["index"].tolist(), stats["depth"].tolist(), stats["area"].tolist(), stats["box"].tolist())
    for j, (index, dist, area, box) in enumerate(columns):
        box = tuple(box)
        if index < len(frame.ids):
            sid = frame.ids[index]
            described = _describe(front.facts[sid], sid, dist, camera_xy, noise)
            if described is None:
                continue
            label, color, material, bias = described
        else:
            sid = None
            label, color, material, bias = phantom_of[index]
        conf = _confidence(visibility_logit(dist, area, noise) + bias + jitter[j])
        if conf < noise.min_confidence:
            continue
        found.append((Detection(caption(label, color, material), label, conf, box, area), int(index), sid))

    order = rng.permutation(len(found))
    lut = np.full(len(counts), -1, np.int16)  # map index -> item index; the last entry (-1) for background
    for k, j in enumerate(order):
        lut[found[j][1]] = k
    items = tuple(found[j][0] for j in order)
    return Detections(relabel(runs, lut, *instance.shape), items), tuple(found[j][2] for j in order)


# ---------------------------------------------------------------- the noise model


def _describe(facts: ObjectFacts, sid: str, dist: float, camera_xy, noise: DetectorNoise):
    """(label, colour, material, logit bias) of a real instance, or None when this view misses it."""
    appearance, lookalike_u, lookalike_pick = _object_draws(noise.seed, sid)
    view = _view_draws(noise.seed, sid, _view_bin(facts.position, camera_xy, noise))
    if view[1] < noise.miss_prob:
        return None
    label = facts.category
    groups = noise.carrier_label_groups if facts.is_carrier else noise.label_groups
    others = [g for g in next((g for g in groups if label in g), ()) if g != label]
    if others:
        if lookalike_u < noise.lookalike_prob and view[2] < noise.lookalike_rate:
            label = others[int(lookalike_pick * len(others))]
        elif view[3] < _ramp(dist, noise.label_confusion_near, noise.label_confusion_far, noise):
            label = others[int(view[4] * len(others))]
    color = facts.color
    hues = [c for c in NEIGHBOUR_COLORS.get(color, ()) if not facts.colors or c in facts.colors]
    if hues and view[5] < _ramp(dist, noise.color_confusion_near, noise.color_confusion_far, noise):
        color = hues[int(view[6] * len(hues))]
    bias = noise.object_bias_sigma * appearance + noise.view_bias_sigma * view[0]
    return label, color, facts.material, bias


def _with_phantoms(frame: Frame, front: FrontEnd, noise: DetectorNoise, camera_xy, counts: np.ndarray):
    """The instance map with phantoms drawn on carrier tops (indices from len(ids) on), its pixel
    counts per index + 1 (``counts``: the frame's, [0] the background), and per phantom index its
    (label, colour, material, logit bias)."""
    instance = frame.instance
    described: dict[int, tuple] = {}
    if not front.phantoms or noise.phantom_prob <= 0:
        return instance, counts, described
    focal = front.camera.focal_px
    new_counts = []
    for index in np.flatnonzero(counts[1:] >= noise.min_area_px):
        sid = frame.ids[index]
        facts = front.facts[sid]
        if not facts.is_carrier:
            continue
        draw = _view_draws(noise.seed, "phantom:" + sid, _view_bin(facts.position, camera_xy, noise))
        if draw[1] >= noise.phantom_prob:
            continue
        phantom = front.phantoms[int(draw[2] * len(front.phantoms))]
        mask = _phantom_mask(instance, frame.depth, int(index), phantom, focal, draw[3], draw[6], draw[4])
        if mask is None:
            continue
        if instance is frame.instance:
            instance = instance.copy()
        new = len(frame.ids) + len(described)
        instance[mask] = new
        covered = int(np.count_nonzero(mask))
        counts[index + 1] -= covered  # the phantom's pixels were the carrier's
        new_counts.append(covered)
        color = phantom.colors[int(draw[7] * len(phantom.colors))] if phantom.colors else None
        spread = math.hypot(noise.object_bias_sigma, noise.view_bias_sigma)  # as a real object's two biases
        bias = spread * NormalDist().inv_cdf(min(max(draw[5], 1e-9), 1 - 1e-9)) + noise.phantom_bias
        described[new] = (phantom.label, color, phantom.material, bias)
    if new_counts:
        counts = np.concatenate([counts, np.array(new_counts, counts.dtype)])
    return instance, counts, described


def _phantom_mask(
    instance: np.ndarray,
    depth: np.ndarray,
    index: int,
    phantom: Phantom,
    focal: float,
    column_u: float,
    view_u: float,
    row_u: float,
) -> np.ndarray | None:
    """The phantom's pixels: a silhouette at its metric size for the depth where it appears,
    seen from that ray's elevation, on the carrier's surface (a pattern a detector mistakes
    for an object: every pixel lies on the carrier, at the carrier's depth)."""
    carrier = instance == index
    columns = np.flatnonzero(carrier.any(axis=0))
    col = int(columns[min(int(column_u * len(columns)), len(columns) - 1)])
    column = np.flatnonzero(carrier[:, col])  # the carrier's rows in that column, top first
    row = int(column[0] + row_u * 0.5 * (column[-1] - column[0]))  # the upper half: the top and its front
    d = float(depth[row, col])
    if d <= 0:
        return None
    elevation = math.degrees(math.atan(max(0.0, (row + 0.5 - instance.shape[0] / 2) / focal)))
    nearest = min(abs(v.elevation_deg - elevation) for v in phantom.views)
    views = [v for v in phantom.views if abs(v.elevation_deg - elevation) == nearest]
    view = views[min(int(view_u * len(views)), len(views) - 1)]
    w_px = max(3, int(round(view.size_m[0] * focal / d)))
    h_px = max(3, int(round(view.size_m[1] * focal / d)))
    sil = view.silhouette
    rows = ((np.arange(h_px) + 0.5) * sil.shape[0] / h_px).astype(int)  # sample at pixel centres,
    cols = ((np.arange(w_px) + 0.5) * sil.shape[1] / w_px).astype(int)  # as a rasteriser does
    shape = sil[rows[:, None], cols[None, :]]
    top, left = max(row - h_px // 2, int(rows.min())), col - w_px // 2  # not above the carrier's edge
    y0, x0 = max(top, 0), max(left, 0)
    y1, x1 = min(top + h_px, instance.shape[0]), min(left + w_px, instance.shape[1])
    mask = np.zeros(instance.shape, bool)
    window = (slice(y0, y1), slice(x0, x1))  # outside it the mask stays empty
    mask[window] = shape[y0 - top : y1 - top, x0 - left : x1 - left] & carrier[window]
    mask[window] &= np.abs(depth[window] - d) < PHANTOM_DEPTH_BAND_M
    return mask


def _view_bin(position: Vec3 | None, camera_xy, noise: DetectorNoise) -> tuple[int, int]:
    """(bearing sector from the object to the camera, distance octave)."""
    if position is None:
        return (0, 0)
    dx, dy = camera_xy[0] - position[0], camera_xy[1] - position[1]
    sector = int(math.floor((math.atan2(dy, dx) % (2 * math.pi)) / math.radians(noise.view_bin_deg)))
    octave = int(math.floor(math.log2(max(math.hypot(dx, dy), 0.5) / 0.5)))
    return sector, octave


@lru_cache(maxsize=65536)
def _object_draws(seed: int, sid: str) -> tuple[float, float, float]:
    """Per object: appearance bias (standard normal), look-alike draw, look-alike pick."""
    g = np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(sid.encode()), 0]))
    return float(g.normal()), float(g.random()), float(g.random())


@lru_cache(maxsize=262144)
def _view_draws(seed: int, sid: str, view_bin: tuple[int, int]) -> tuple[float, ...]:
    """Per (object, view bin): bias (standard normal), then eight uniforms."""
    sector, octave = view_bin
    g = np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(sid.encode()), 1, sector, octave + 8]))
    return (float(g.normal()), *(float(u) for u in g.random(8)))


def visibility_logit(dist: float, area: int, noise: DetectorNoise) -> float:
    """Logit of the noise-free confidence: falls with distance (logistic to a floor) and small area."""
    far = 1.0 / (1.0 + math.exp((dist - noise.conf_mid_m) / noise.conf_scale_m))
    by_distance = noise.conf_far_floor + (1.0 - noise.conf_far_floor) * far
    q = min(max(noise.conf_max * by_distance * area / (area + noise.area_half_px), 1e-3), 1 - 1e-3)
    return math.log(q / (1.0 - q))


def _confidence(logit: float) -> float:
    return round(min(max(1.0 / (1.0 + math.exp(-logit)), 0.01), 0.99), 4)


def _ramp(dist: float, near: float, far: float, noise: DetectorNoise) -> float:
    t = min(max((dist - noise.ramp_near_m) / (noise.ramp_far_m - noise.ramp_near_m), 0.0), 1.0)
    return near + (far - near) * t


def _instance_stats(runs: np.ndarray, depth: np.ndarray, min_area: int, counts: np.ndarray) -> dict[str, np.ndarray]:
    """Per visible instance (>= min_area pixels; ``counts`` per index + 1): index, pixel count,
    median depth, box; one compiled pass over the map's runs (``pixel_stats``)."""
    index = np.flatnonzero(counts[1:] >= min_area)
    box, low, high = boxes_and_middle_depths(runs, depth, counts, index)
    return {"index": index.astype(runs.dtype), "area": counts[1:][index], "depth": 0.5 * (low + high), "box": box}
