"""What the maps read, as structural types: any object with these attributes fits.

The env's ``Survey`` / ``SurveyFrame`` / ``FloorPlanRoom`` and the detector's ``Detections`` /
``Detection`` satisfy these protocols, so the maps use survey data without importing
``openin_bench.env`` (maps sit below env in the import layering, DESIGN.md section 10.3).
Attributes are declared as read-only properties so frozen dataclasses match.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from openin_bench.types import CameraConfig, Pose2D, Rect


@runtime_checkable
class DetectionLike(Protocol):
    """One detected region: caption, label, confidence, pixel box (x0, y0, x1, y1), area."""

    @property
    def caption(self) -> str: ...
    @property
    def label(self) -> str: ...
    @property
    def confidence(self) -> float: ...
    @property
    def box(self) -> tuple[int, int, int, int]: ...
    @property
    def area_px(self) -> int: ...


@runtime_checkable
class DetectionsLike(Protocol):
    """A frame's detections: ``label_image`` (H, W) int, -1 background, else an index into ``items``."""

    @property
    def label_image(self) -> np.ndarray: ...
    @property
    def items(self) -> Sequence[DetectionLike]: ...


@runtime_checkable
class FrameLike(Protocol):
    """One RGB-D frame with its localised pose and detections (z-depth in metres, 0 = no hit)."""

    @property
    def pose(self) -> Pose2D: ...
    @property
    def rgb(self) -> np.ndarray: ...
    @property
    def depth(self) -> np.ndarray: ...
    @property
    def detections(self) -> DetectionsLike: ...


@runtime_checkable
class FloorPlanRoomLike(Protocol):
    """A room of the prior floor plan: name, type and axis-aligned bounds (x0, y0, x1, y1)."""

    @property
    def name(self) -> str: ...
    @property
    def type(self) -> str: ...
    @property
    def bounds(self) -> Rect: ...


@runtime_checkable
class SurveyLike(Protocol):
    """A pre-collected tour: the camera, frames and the floor plan (no objects).

    A name is optional: ``survey_name`` reads ``token`` (the env's opaque home name) or
    ``scene_id`` when the object has one.
    """

    @property
    def camera(self) -> CameraConfig: ...
    @property
    def frames(self) -> Sequence[FrameLike]: ...
    @property
    def floor_plan(self) -> Sequence[FloorPlanRoomLike]: ...


def survey_name(survey: object) -> str:
    """The survey's ``token`` or ``scene_id`` attribute, "" when it has neither."""
    for attr in ("token", "scene_id", "name"):
        value = getattr(survey, attr, None)
        if isinstance(value, str):
            return value
    return ""


# ----------------------------------------------------------------------------- an agent's own frames


class ObservedDetection:
    """One entry of an observation's ``detections`` as a ``DetectionLike`` (area from the label image)."""

    __slots__ = ("caption", "label", "confidence", "box", "area_px")

    def __init__(self, entry: dict, area_px: int) -> None:
        self.caption = str(entry["caption"])
        self.label = str(entry["label"])
        self.confidence = float(entry["confidence"])
        self.box = tuple(int(v) for v in entry["box"])
        self.area_px = int(area_px)


class ObservedDetections:
    """An observation's label image and detection list as a ``DetectionsLike``."""

    def __init__(self, label_image: np.ndarray, entries: Sequence[dict]) -> None:
        self.label_image = np.asarray(label_image)
        areas = np.bincount((self.label_image[self.label_image >= 0]).ravel(), minlength=len(entries))
        self.items = tuple(ObservedDetection(e, int(a)) for e, a in zip(entries, areas.tolist()))


class ObservedFrame:
    """An env observation (rgb, depth, pose, detections) as a ``FrameLike``: what lets the
    agent's own frames go through the same instance fusion as the survey's."""

    def __init__(self, observation: dict) -> None:
        x, y, yaw = (float(v) for v in observation["pose"])
        self.pose = Pose2D(x, y, yaw)
        self.rgb = observation["rgb"]
        self.depth = observation["depth"]
        self.detections = ObservedDetections(observation["detection_labels"], observation["detections"])
