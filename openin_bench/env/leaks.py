"""``bench leaks``: probes that try to read ground truth out of what an agent is given.

Each probe plays an agent that knows this code (the noise model's formulas, the caption
grammar) and tries a shortcut a real robot with a real detector would not have. It is
scored against the truth (evaluation code may read the scene) beside its chance level:
a benchmark that hides what it should shows every probe at chance or near it.

- ``goal image -> room``: predict the room type a goal image's object stands in from the
  image's background colour (nearest centroid, leave one object out);
- ``floor -> room``: predict a room's type from its floor colour, trained on the other homes;
- ``confidence residual -> confusion``: the confidence minus the noise-free formula of its
  distance and area, as a score for "this label is wrong" (AUC);
- ``shape -> phantom``: mask fill of its box, and metric height, as scores for "this
  detection is a false positive" (AUC against real small objects);
- ``caption form -> kind``: the caption with its label removed (which words are left) as a
  predictor of small object / furniture / phantom;
- ``voting over views``: label accuracy of one view against the majority label of all views.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from dataclasses import dataclass, replace

import numpy as np

from ..datadirs import shipped_dir
from ..perception.detector import DetectorNoise, visibility_logit, detect_with_sources
from ..scenes.assets import home_finishes
from ..scenes.io import load_scene
from ..sim.studio import VIEWS
from ..types import CameraConfig, Scene
from ..vocab import COLOR_NAMES
from .episodes import scene_by_id
from .front_end import front_end
from .survey import survey_poses
from .world import World


@dataclass(frozen=True)
class Probe:
    name: str
    measure: str  # "accuracy" or "AUC"
    value: float
    chance: float
    samples: int


@dataclass(frozen=True)
class _Seen:
    """One detection with its truth."""

    kind: str  # "object" | "furniture" | "phantom"
    true_label: str | None
    label: str
    caption: str
    confidence: float
    area: int
    box: tuple[int, int, int, int]
    depth: float
    source: str | None


def run_probes(
    scene_ids: tuple[str, ...] = ("scene_1",),
    camera: CameraConfig = CameraConfig(),
    noise: DetectorNoise = DetectorNoise(),
    seeds: int = 5,
) -> list[Probe]:
    """Every probe on the survey tours of ``scene_ids`` (seen by ``seeds`` detector identities,
    pooled for samples) and on studio images of their objects."""
    scenes = [scene_by_id(sid) for sid in scene_ids]
    seen: list[_Seen] = []
    image_probe: list[tuple[np.ndarray, str]] = []
    for scene in scenes:
        world = World.build(scene, camera)
        seen += _survey_detections(world, camera, noise, seeds)
        image_probe += _goal_image_backgrounds(world)
    all_scenes = [load_scene(p) for p in sorted(shipped_dir("scenes").glob("scene_*.json"))]
    return [
        _goal_image_room(image_probe),
        _floor_room(all_scenes),
        *_confidence_probes(seen, noise),
        *_shape_probes(seen, camera),
        _caption_form(seen),
        _voting(seen),
    ]


def _survey_detections(world: World, camera: CameraConfig, noise: DetectorNoise, seeds: int) -> list[_Seen]:
    """Every survey frame's detections by ``seeds`` detectors (noise seeds 0.. seeds-1), with truth."""
    scene = world.scene
    world.renderer.set_objects(scene.objects)
    front = front_end(scene, scene.objects, camera)
    frames = [world.renderer.render(pose) for pose in survey_poses(world)]
    out = []
    for seed in range(seeds):
        detector, rng = replace(noise, seed=seed), np.random.default_rng(seed)
        for frame in frames:
            dets, sources = detect_with_sources(frame, front, rng, detector)
            for k, (det, sid) in enumerate(zip(dets.items, sources)):
                facts = front.facts.get(sid) if sid else None
                kind = "phantom" if sid is None else ("object" if sid.startswith("o") else "furniture")
                depth = float(np.median(frame.depth[dets.label_image == k]))
                out.append(
                    _Seen(
                        kind,
                        facts.category if facts else None,
                        det.label,
                        det.caption,
                        det.confidence,
                        det.area_px,
                        det.box,
                        depth,
                        None if sid is None else f"{seed}:{sid}",
                    )
                )
    return out


def _goal_image_backgrounds(world: World) -> list[tuple[np.ndarray, str]]:
    """(mean background colour, room type) of a studio image of every object of the home."""
    out = []
    for k, obj in enumerate(world.scene.objects):
        frame = world.studio.shoot(obj, k % len(VIEWS))
        background = frame.instance < 0
        carrier = world.scene.furniture_by_id(obj.carrier_id)
        out.append((frame.rgb[background].mean(0), world.scene.room(carrier.room_id).type))
    return out


def _nearest_centroid_accuracy(features: np.ndarray, labels: list[str], groups: list) -> tuple[float, float]:
    """Leave-one-group-out nearest-centroid accuracy and the majority-class rate (chance)."""
    labels_arr, groups_arr = np.array(labels), np.array(groups)
    correct = 0
    for g in np.unique(groups_arr):
        train, test = groups_arr != g, groups_arr == g
        classes = sorted(set(labels_arr[train]))
        centroids = np.array([features[train & (labels_arr == c)].mean(0) for c in classes])
        d = ((features[test][:, None] - centroids[None]) ** 2).sum(-1)
        correct += int((np.array(classes)[np.argmin(d, axis=1)] == labels_arr[test]).sum())
    majority = Counter(labels).most_common(1)[0][1] / len(labels)
    return correct / len(labels), majority


def _goal_image_room(samples: list[tuple[np.ndarray, str]]) -> Probe:
    features = np.array([f for f, _ in samples])
    labels = [room for _, room in samples]
    accuracy, chance = _nearest_centroid_accuracy(features, labels, list(range(len(samples))))
    return Probe("goal image background -> room type", "accuracy", accuracy, chance, len(samples))


def _floor_room(scenes: list[Scene]) -> Probe:
    features, labels, groups = [], [], []
    for scene in scenes:
        floors, _ = home_finishes(scene)
        for room in scene.rooms:
            features.append(floors[room.id][:3])
            labels.append(room.type)
            groups.append(scene.id)
    accuracy, chance = _nearest_centroid_accuracy(np.array(features), labels, groups)
    return Probe("floor colour -> room type (other homes)", "accuracy", accuracy, chance, len(labels))


def auc(negatives, positives) -> float:
    """P(a positive scores above a negative), ties half: 0.5 is chance."""
    neg, pos = np.asarray(negatives, float), np.asarray(positives, float)
    if len(neg) == 0 or len(pos) == 0:
        return float("nan")
    order = np.argsort(np.concatenate([neg, pos]), kind="stable")
    ranks = np.empty(len(order))
    values = np.concatenate([neg, pos])[order]
    ranks[order] = _tied_ranks(values)
    return float((ranks[len(neg) :].sum() - len(pos) * (len(pos) + 1) / 2) / (len(neg) * len(pos)))


def _tied_ranks(sorted_values: np.ndarray) -> np.ndarray:
    ranks = np.arange(1, len(sorted_values) + 1, dtype=float)
    _, start, counts = np.unique(sorted_values, return_index=True, return_counts=True)
    for s, c in zip(start, counts):
        ranks[s : s + c] = ranks[s : s + c].mean()
    return ranks


def _residual(s: _Seen, noise: DetectorNoise) -> float:
    c = min(max(s.confidence, 1e-3), 1 - 1e-3)
    return math.log(c / (1 - c)) - visibility_logit(s.depth, s.area, noise)


def _confidence_probes(seen: list[_Seen], noise: DetectorNoise) -> list[Probe]:
    real = [s for s in seen if s.kind != "phantom"]
    right = [-_residual(s, noise) for s in real if s.label == s.true_label]
    wrong = [-_residual(s, noise) for s in real if s.label != s.true_label]
    objects = [-_residual(s, noise) for s in seen if s.kind == "object"]
    phantoms = [-_residual(s, noise) for s in seen if s.kind == "phantom"]
    return [
        Probe("confidence residual -> confused label", "AUC", auc(right, wrong), 0.5, len(wrong)),
        Probe("confidence residual -> false positive", "AUC", auc(objects, phantoms), 0.5, len(phantoms)),
    ]


def _shape_probes(seen: list[_Seen], camera: CameraConfig) -> list[Probe]:
    def fill(s: _Seen) -> float:
        x0, y0, x1, y1 = s.box
        return s.area / max(1, (x1 - x0) * (y1 - y0))

    def height_m(s: _Seen) -> float:
        return (s.box[3] - s.box[1]) * s.depth / camera.focal_px

    objects = [s for s in seen if s.kind == "object"]
    phantoms = [s for s in seen if s.kind == "phantom"]
    return [
        Probe(
            "mask fill of box -> false positive",
            "AUC",
            auc([fill(s) for s in objects], [fill(s) for s in phantoms]),
            0.5,
            len(phantoms),
        ),
        Probe(
            "metric height -> false positive",
            "AUC",
            auc([height_m(s) for s in objects], [height_m(s) for s in phantoms]),
            0.5,
            len(phantoms),
        ),
    ]


def _caption_form(seen: list[_Seen]) -> Probe:
    """Predict the kind from the caption's words other than the label (majority per form)."""

    def form(s: _Seen) -> tuple:
        words = s.caption.split()[1:]
        rest = words[: len(words) - len(s.label.split())]
        return (len(rest), any(w in COLOR_NAMES for w in rest))

    by_form: dict[tuple, Counter] = defaultdict(Counter)
    for s in seen:
        by_form[form(s)][s.kind] += 1
    correct = sum(c.most_common(1)[0][1] for c in by_form.values())
    majority = Counter(s.kind for s in seen).most_common(1)[0][1]
    return Probe(
        "caption form -> object / furniture / phantom", "accuracy", correct / len(seen), majority / len(seen), len(seen)
    )


def _voting(seen: list[_Seen]) -> Probe:
    """Label accuracy of the majority over an object's views (chance: one view's accuracy)."""
    views: dict[str, list[_Seen]] = defaultdict(list)
    for s in seen:
        if s.kind == "object":
            views[s.source].append(s)
    many = {sid: v for sid, v in views.items() if len(v) >= 3}
    single = np.mean([s.label == s.true_label for v in many.values() for s in v]) if many else float("nan")
    voted = (
        np.mean([Counter(s.label for s in v).most_common(1)[0][0] == v[0].true_label for v in many.values()])
        if many
        else float("nan")
    )
    return Probe("majority label over views (vs one view)", "accuracy", float(voted), float(single), len(many))
