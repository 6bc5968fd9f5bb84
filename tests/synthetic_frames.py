"""Hand-made survey data for the map tests: axis-aligned boxes ray-cast into z-depth frames
with the pinhole model of ``nav.pointcloud``, one detection per visible box (no floor, no
walls: depth 0 means no hit). The frames and surveys are plain dataclasses that fit the
maps' structural input types."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from openin_bench.maps.instances import Instance
from openin_bench.nav.pointcloud import pixel_offsets
from openin_bench.perception.detector import Detection, Detections
from openin_bench.types import CameraConfig, Pose2D

CAMERA = CameraConfig(width=160, height=120)


@dataclass(frozen=True, eq=False)
class Frame:
    pose: Pose2D
    rgb: np.ndarray
    depth: np.ndarray
    detections: Detections


@dataclass(frozen=True)
class PlanRoom:
    name: str
    type: str
    bounds: tuple[float, float, float, float]


@dataclass(frozen=True)
class Survey:
    scene_id: str
    camera: CameraConfig
    frames: tuple
    floor_plan: tuple


@dataclass(frozen=True)
class Box:
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    caption: str
    label: str
    color: tuple[int, int, int]

    @property
    def center(self) -> np.ndarray:
        return 0.5 * (np.array(self.lo) + np.array(self.hi))


def render(
    pose: Pose2D, boxes: list[Box], camera: CameraConfig = CAMERA, confidence: float = 0.8, background: int = 200
) -> Frame:
    """The frame seen from ``pose`` (pitch 0): z-depth of the nearest box per pixel, its colour, and
    one detection (caption, label, ``confidence``) per visible box."""
    right, up = pixel_offsets(camera)
    r, u = np.meshgrid(right, up)  # (H, W)
    cy, sy = math.cos(pose.yaw), math.sin(pose.yaw)
    # ray = forward + r * right_vec + u * up_vec, forward coefficient 1: the hit's t is the z-depth
    d = np.stack([cy + r * sy, sy - r * cy, u], axis=-1)
    origin = np.array([pose.x, pose.y, camera.mount_height])
    depth = np.zeros(r.shape, np.float32)
    which = np.full(r.shape, -1, np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        for k, box in enumerate(boxes):
            t0, t1 = (np.array(box.lo) - origin) / d, (np.array(box.hi) - origin) / d
            tmin, tmax = np.nanmax(np.minimum(t0, t1), axis=-1), np.nanmin(np.maximum(t0, t1), axis=-1)
            closer = (tmax >= tmin) & (tmin > 0) & ((which < 0) | (tmin < depth))
            depth[closer] = tmin[closer]
            which[closer] = k
    rgb = np.full(r.shape + (3,), background, np.uint8)
    items, label_image = [], np.full(r.shape, -1, np.int16)
    for k, box in enumerate(boxes):
        mask = which == k
        if not mask.any():
            continue
        rgb[mask] = box.color
        ys, xs = np.nonzero(mask)
        label_image[mask] = len(items)
        items.append(
            Detection(
                box.caption,
                box.label,
                confidence,
                (int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1),
                int(mask.sum()),
            )
        )
    return Frame(pose, rgb, depth, Detections(label_image, tuple(items)))


def box_points(lo, hi, step: float = 0.025) -> np.ndarray:
    """Points on the six faces of an axis-aligned box, about ``step`` apart."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    axes = [np.linspace(lo[k], hi[k], max(2, int(np.ceil((hi[k] - lo[k]) / step)) + 1)) for k in range(3)]
    faces = []
    for k in range(3):
        a, b = [axes[j] for j in range(3) if j != k]
        ga, gb = np.meshgrid(a, b, indexing="ij")
        for v in (lo[k], hi[k]):
            face = np.empty((ga.size, 3))
            face[:, [j for j in range(3) if j != k]] = np.stack([ga.ravel(), gb.ravel()], axis=1)
            face[:, k] = v
            faces.append(face)
    return np.unique(np.concatenate(faces).round(6), axis=0).astype(np.float32)


def box_instance(
    i: int,
    lo,
    hi,
    caption: str,
    label: str,
    feature: np.ndarray,
    n_views: int = 5,
    mean_depth: float = 2.0,
    points: np.ndarray | None = None,
) -> Instance:
    """A fused instance whose points are the faces of the box ``lo``-``hi`` (or ``points``, whose box
    it then has), seen in ``n_views`` frames."""
    points = box_points(lo, hi) if points is None else points
    return Instance(
        id=i,
        captions=((caption, n_views),),
        labels=((label, n_views),),
        text_feature=np.asarray(feature, np.float32).copy(),
        histogram=np.full(24, 1 / 24, np.float32),
        crop=np.zeros((3, 4, 3), np.uint8),
        best_view=(0, 12),
        points=points,
        box_min=tuple(float(v) for v in points.min(0)),
        box_max=tuple(float(v) for v in points.max(0)),
        n_views=n_views,
        mean_confidence=0.8,
        mean_depth=mean_depth,
        frames=tuple(range(n_views)),
    )
