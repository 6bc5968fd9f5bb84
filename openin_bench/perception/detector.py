"""Simulated open-vocabulary detector + captioner: a STAND-IN for CropFormer + Tokenize Anything.

It reads the renderer's instance segmentation (ground truth) and emits what a real front end
would: per detection a mask (via a per-frame label image), a label, a caption and a confidence,
degraded by an explicit, seeded noise model (`DetectorNoise`, part of a suite's version).
No scene id and no ground-truth category leave this module: the item order is shuffled every
frame, so a label-image value means nothing across frames.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from openin_bench.scenes.colors import NEIGHBOUR_COLORS
from openin_bench.types import Frame


@dataclass(frozen=True)
class ObjectFacts:
    """Ground truth the detector may describe: category (or furniture kind), colour, material."""

    category: str
    color: str | None = None
    material: str | None = None
    is_carrier: bool = False


@dataclass(frozen=True)
class DetectorNoise:
    """Every parameter of the noise model. Distances are median mask depths in metres."""

    min_area_px: int = 20  # smaller visible regions are never detected
    conf_max: float = 0.95
    conf_mid_m: float = 4.5  # the distance term is a logistic falling around here ...
    conf_scale_m: float = 0.75
    conf_far_floor: float = 0.3  # ... down to this fraction (large far things stay detectable)
    area_half_px: float = 40.0  # area term area / (area + area_half_px)
    conf_sigma: float = 0.05  # Gaussian jitter on the confidence
    min_confidence: float = 0.15  # detections below are missed
    miss_prob: float = 0.03  # extra random misses
    ramp_near_m: float = 1.0  # label / colour confusion ramps linearly between these distances
    ramp_far_m: float = 6.0
    label_confusion_near: float = 0.02
    label_confusion_far: float = 0.35
    color_confusion_near: float = 0.02
    color_confusion_far: float = 0.4
    confused_conf_factor: float = 0.75  # a confused label comes with lower confidence
    fp_rate: float = 0.2  # mean false positives per frame (Poisson)
    fp_size_px: tuple[int, int] = (12, 48)  # side of a false positive's box
    fp_confidence: tuple[float, float] = (0.1, 0.45)
    fp_labels: tuple[str, ...] = ("cup", "mug", "bottle", "vase", "book", "remote", "phone", "clock")
    label_groups: tuple[tuple[str, ...], ...] = (
        ("cup", "mug", "bowl"), ("bottle", "vase"), ("book", "box"), ("remote", "phone"),
    )
    carrier_label_groups: tuple[tuple[str, ...], ...] = (
        ("side table", "nightstand", "coffee table"), ("desk", "dining table"), ("sofa", "armchair"),
        ("shelf", "tv stand"), ("dresser", "bathroom cabinet"), ("counter", "kitchen island"),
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
    """Caption of a region, e.g. "a black ceramic mug", "an orange cup", "a coffee table"."""
    words = " ".join(w for w in (color, material, label) if w)
    return ("an " if words[0] in "aeiou" else "a ") + words


def detect(
    frame: Frame,
    describe: Callable[[str], ObjectFacts],
    rng: np.random.Generator,
    noise: DetectorNoise = DetectorNoise(),
) -> Detections:
    """Detect and caption the instances visible in ``frame`` under ``noise``, drawing from ``rng``."""
    stats = _instance_stats(frame.instance, frame.depth, noise.min_area_px)
    n = len(stats["index"])
    u = rng.random((n, 5))  # miss, label confusion, label pick, colour confusion, colour pick
    jitter = rng.normal(0.0, noise.conf_sigma, n)

    found: list[tuple[Detection, int | np.ndarray]] = []  # (detection, instance index or FP mask)
    for j in range(n):
        facts = describe(frame.ids[stats["index"][j]])
        dist, area = float(stats["depth"][j]), int(stats["area"][j])
        conf = _base_confidence(dist, area, noise)
        label = facts.category
        groups = noise.carrier_label_groups if facts.is_carrier else noise.label_groups
        group = next((g for g in groups if label in g), ())
        if len(group) > 1 and u[j, 1] < _ramp(dist, noise.label_confusion_near, noise.label_confusion_far, noise):
            others = [g for g in group if g != label]
            label = others[int(u[j, 2] * len(others))]
            conf *= noise.confused_conf_factor
        color = facts.color
        if color in NEIGHBOUR_COLORS and u[j, 3] < _ramp(dist, noise.color_confusion_near, noise.color_confusion_far, noise):
            hues = NEIGHBOUR_COLORS[color]
            color = hues[int(u[j, 4] * len(hues))]
        conf = float(np.clip(conf + jitter[j], 0.01, 0.99))
        if conf < noise.min_confidence or u[j, 0] < noise.miss_prob:
            continue
        box = tuple(int(v) for v in stats["box"][j])
        found.append((Detection(caption(label, color, facts.material), label, round(conf, 4), box, area),
                      int(stats["index"][j])))

    background = (frame.instance < 0) & (frame.depth > 0)
    found.extend(_false_positives(background, rng, noise))

    order = rng.permutation(len(found))
    lut = np.full(len(frame.ids) + 1, -1, np.int16)  # instance index + 1 -> item index
    fp_masks = []
    for k, j in enumerate(order):
        source = found[j][1]
        if isinstance(source, np.ndarray):
            fp_masks.append((k, source))
        else:
            lut[source + 1] = k
    label_image = lut[frame.instance + 1]
    for k, mask in fp_masks:
        label_image[mask] = k
    return Detections(label_image, tuple(found[j][0] for j in order))


def _instance_stats(instance: np.ndarray, depth: np.ndarray, min_area: int) -> dict[str, np.ndarray]:
    """Per visible instance (>= min_area pixels): index, pixel count, median depth, box; one sort."""
    flat = instance.ravel()
    pixels = np.flatnonzero(flat >= 0)
    inst, d = flat[pixels], depth.ravel()[pixels]
    order = np.lexsort((d, inst))  # by instance, then by depth within it
    inst, d, pixels = inst[order], d[order], pixels[order]
    index, starts, counts = np.unique(inst, return_index=True, return_counts=True)
    ys, xs = np.divmod(pixels, instance.shape[1])
    median = 0.5 * (d[starts + (counts - 1) // 2] + d[starts + counts // 2])
    box = np.stack([np.minimum.reduceat(xs, starts), np.minimum.reduceat(ys, starts),
                    np.maximum.reduceat(xs, starts) + 1, np.maximum.reduceat(ys, starts) + 1], axis=1)
    keep = counts >= min_area
    return {"index": index[keep], "area": counts[keep], "depth": median[keep], "box": box[keep]}


def _base_confidence(dist: float, area: int, noise: DetectorNoise) -> float:
    """Noise-free confidence: falls with distance (logistic to a floor) and with small area."""
    far = 1.0 / (1.0 + np.exp((dist - noise.conf_mid_m) / noise.conf_scale_m))
    by_distance = noise.conf_far_floor + (1.0 - noise.conf_far_floor) * far
    return noise.conf_max * by_distance * area / (area + noise.area_half_px)


def _ramp(dist: float, near: float, far: float, noise: DetectorNoise) -> float:
    t = np.clip((dist - noise.ramp_near_m) / (noise.ramp_far_m - noise.ramp_near_m), 0.0, 1.0)
    return near + (far - near) * float(t)


def _false_positives(background: np.ndarray, rng: np.random.Generator, noise: DetectorNoise):
    """Low-confidence boxes of plausible labels on structure / background pixels."""
    h, w = background.shape
    for _ in range(rng.poisson(noise.fp_rate)):
        ys, xs = np.nonzero(background)
        if len(ys) == 0:
            return
        p = rng.integers(len(ys))
        side = rng.integers(noise.fp_size_px[0], noise.fp_size_px[1] + 1, size=2)
        x0, y0 = max(0, xs[p] - side[0] // 2), max(0, ys[p] - side[1] // 2)
        mask = np.zeros((h, w), bool)
        mask[y0:y0 + side[1], x0:x0 + side[0]] = True
        mask &= background
        area = int(mask.sum())
        label = noise.fp_labels[rng.integers(len(noise.fp_labels))]
        color = list(NEIGHBOUR_COLORS)[rng.integers(len(NEIGHBOUR_COLORS))]
        conf = round(float(rng.uniform(*noise.fp_confidence)), 4)
        if area < noise.min_area_px:
            continue
        mys, mxs = np.nonzero(mask)
        box = (int(mxs.min()), int(mys.min()), int(mxs.max()) + 1, int(mys.max()) + 1)
        background = background & ~mask  # false positives do not overlap
        yield Detection(caption(label, color, None), label, conf, box, area), mask
