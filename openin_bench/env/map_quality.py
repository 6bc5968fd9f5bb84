"""How good is a CRSG built from a survey? Scored against the scene (harness side).

The graph never sees the ``Scene``; this module does, to score it:
- **instances**: each fused instance is matched to the ground-truth piece (furniture or small
  object) whose 3D box it overlaps most (IoU of axis-aligned boxes, or its centre inside the
  piece's box grown by ``MATCH_MARGIN_M``), one to one, greedily by IoU. Recall per kind is
  the share of pieces matched; precision per kind the share of instances labelled as that
  kind (a small-object label or a furniture label) that matched a piece of that kind;
- **carriers**: the carrier layer O-bar against the furniture that has a support surface;
- **carried edges**: an edge (object, carrier) is right when its object matched a small object
  whose carrier is the piece its carrier matched; recall over every small object of the scene.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..maps.crsg import CRSG, crsg_from_survey
from ..perception.detector import DetectorNoise
from ..scenes.catalog import SMALL_OBJECTS
from ..types import CameraConfig, Scene
from .episodes import scene_by_id
from .survey import Survey, cached_survey

MATCH_MARGIN_M = 0.05
NOISELESS = DetectorNoise(
    object_bias_sigma=0.0,
    view_bias_sigma=0.0,
    frame_sigma=0.0,
    miss_prob=0.0,
    label_confusion_near=0.0,
    label_confusion_far=0.0,
    lookalike_prob=0.0,
    color_confusion_near=0.0,
    color_confusion_far=0.0,
    phantom_prob=0.0,
)


@dataclass(frozen=True)
class MapQuality:
    scene: str
    noise: str
    furniture_recall: float
    furniture_precision: float
    object_recall: float
    object_precision: float
    carrier_precision: float
    carrier_recall: float
    carried_precision: float
    carried_recall: float
    instances: int
    survey_s: float
    build_s: float


def gt_boxes(scene: Scene) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Axis-aligned 3D box (lo, hi) of every furniture piece and small object."""
    boxes = {}
    for f in scene.furniture:
        x0, y0, x1, y1 = f.footprint
        boxes[f.id] = (np.array([x0, y0, 0.0]), np.array([x1, y1, f.size[2]]))
    for o in scene.objects:
        x, y, z = o.position
        r = o.radius
        boxes[o.id] = (np.array([x - r, y - r, z]), np.array([x + r, y + r, z + o.size[2]]))
    return boxes


def _iou(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    inter = np.prod(np.clip(np.minimum(a[1], b[1]) - np.maximum(a[0], b[0]), 0, None))
    union = np.prod(a[1] - a[0]) + np.prod(b[1] - b[0]) - inter
    return float(inter / union) if union > 0 else 0.0


def match_instances(crsg: CRSG, scene: Scene) -> dict[int, str]:
    """Instance id -> scene id of the piece it shows (one to one, greedy by IoU)."""
    boxes = gt_boxes(scene)
    pairs = []
    for inst in crsg.instances:
        box = (np.asarray(inst.box_min, float), np.asarray(inst.box_max, float))
        centre = (box[0] + box[1]) / 2
        for sid, gt in boxes.items():
            iou = _iou(box, gt)
            inside = bool(np.all(centre >= gt[0] - MATCH_MARGIN_M) and np.all(centre <= gt[1] + MATCH_MARGIN_M))
            if iou > 0 or inside:
                pairs.append((iou + (1.0 if inside else 0.0), inst.id, sid))
    matched: dict[int, str] = {}
    taken: set[str] = set()
    for _, iid, sid in sorted(pairs, reverse=True):
        if iid not in matched and sid not in taken:
            matched[iid] = sid
            taken.add(sid)
    return matched


def _ratio(num: int, den: int) -> float:
    return num / den if den else float("nan")


def score(crsg: CRSG, scene: Scene) -> dict[str, float]:
    """The quality numbers of ``crsg`` against ``scene`` (see the module docstring)."""
    matched = match_instances(crsg, scene)
    furniture = {f.id for f in scene.furniture}
    objects = {o.id: o for o in scene.objects}
    small_label = {inst.id: inst.label in SMALL_OBJECTS for inst in crsg.instances}
    found_f = {s for s in matched.values() if s in furniture}
    found_o = {s for s in matched.values() if s in objects}
    labelled_f = [i for i, small in small_label.items() if not small]
    labelled_o = [i for i, small in small_label.items() if small]
    gt_carriers = {f.id for f in scene.furniture if f.is_carrier}
    carriers = [matched.get(c) for c in crsg.carriers]
    right_edges = sum(
        1
        for obj, car in crsg.carried
        if matched.get(obj) in objects and objects[matched[obj]].carrier_id == matched.get(car)
    )
    return {
        "furniture_recall": _ratio(len(found_f), len(furniture)),
        "furniture_precision": _ratio(sum(matched.get(i) in furniture for i in labelled_f), len(labelled_f)),
        "object_recall": _ratio(len(found_o), len(objects)),
        "object_precision": _ratio(sum(matched.get(i) in objects for i in labelled_o), len(labelled_o)),
        "carrier_precision": _ratio(sum(c in gt_carriers for c in carriers), len(carriers)),
        "carrier_recall": _ratio(len({c for c in carriers if c in gt_carriers}), len(gt_carriers)),
        "carried_precision": _ratio(right_edges, len(crsg.carried)),
        "carried_recall": _ratio(right_edges, len(objects)),
    }


def build_for_scene(
    scene: Scene, camera: CameraConfig, noise: DetectorNoise, llm, encoder=None
) -> tuple[CRSG, Survey, float, float]:
    """(CRSG, survey, survey seconds, build seconds) of a committed or generated scene."""
    t0 = time.perf_counter()
    survey = cached_survey(scene, camera, noise)
    t1 = time.perf_counter()
    crsg = crsg_from_survey(survey, llm, encoder)
    return crsg, survey, t1 - t0, time.perf_counter() - t1


def evaluate(
    scene_ids: tuple[str, ...], camera: CameraConfig, llm, encoder=None, noises: dict[str, DetectorNoise] | None = None
) -> list[MapQuality]:
    """Score the CRSG of every scene at every noise level (default: the suite noise and none)."""
    noises = noises or {"default": DetectorNoise(), "none": NOISELESS}
    rows = []
    for sid in scene_ids:
        scene = scene_by_id(sid)
        for label, noise in noises.items():
            crsg, _, survey_s, build_s = build_for_scene(scene, camera, noise, llm, encoder)
            rows.append(
                MapQuality(
                    sid,
                    label,
                    **score(crsg, scene),
                    instances=len(crsg.instances),
                    survey_s=round(survey_s, 2),
                    build_s=round(build_s, 2),
                )
            )
    return rows
