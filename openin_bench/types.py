"""Frozen data types shared by every part of the harness.

World frame: z up, x/y on the floor, metres, yaw in radians about +z (0 = facing +x).
Every collection is a tuple so that ``==`` compares whole scenes and episodes: equality is
the determinism test, JSON (``openin_bench.scenes.io``) is the storage.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

SCHEMA_VERSION = 1

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
Rect = tuple[float, float, float, float]  # x0, y0, x1, y1 with x0 < x1, y0 < y1


@dataclass(frozen=True)
class Pose2D:
    """Planar robot pose: position on the floor and heading."""

    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class Room:
    """An axis-aligned rectangular room; ``name`` is unique ("bedroom 2")."""

    id: str
    type: str
    name: str
    bounds: Rect

    @property
    def center(self) -> Vec2:
        x0, y0, x1, y1 = self.bounds
        return ((x0 + x1) / 2, (y0 + y1) / 2)

    def contains(self, x: float, y: float) -> bool:
        x0, y0, x1, y1 = self.bounds
        return x0 <= x <= x1 and y0 <= y <= y1


@dataclass(frozen=True)
class Door:
    """An opening of ``width`` in the wall between two rooms, centred at ``center``.

    ``axis`` is the direction the wall runs: "x" (wall along x, door crossed along y) or "y".
    """

    id: str
    rooms: tuple[str, str]
    center: Vec2
    width: float
    axis: str


@dataclass(frozen=True)
class Wall:
    """An axis-aligned wall slab from the floor to ``Scene.wall_height``; openings already cut."""

    bounds: Rect


@dataclass(frozen=True)
class Surface:
    """The support surface of a carrier, in world coordinates: where small objects stand."""

    z: float
    bounds: Rect

    @property
    def area(self) -> float:
        x0, y0, x1, y1 = self.bounds
        return (x1 - x0) * (y1 - y0)


@dataclass(frozen=True)
class Furniture:
    """A static furniture piece. ``size`` is (along x, along y, height) after ``yaw``.

    ``yaw`` is a multiple of pi/2: the mesh's front faces direction ``yaw``.
    Carriers have a ``surface``; other furniture (fridge, toilet, chair) has none.
    """

    id: str
    kind: str
    room_id: str
    center: Vec2
    yaw: float
    size: Vec3
    mesh: str
    surface: Surface | None = None

    @property
    def is_carrier(self) -> bool:
        return self.surface is not None

    @property
    def footprint(self) -> Rect:
        cx, cy = self.center
        hx, hy = self.size[0] / 2, self.size[1] / 2
        return (cx - hx, cy - hy, cx + hx, cy + hy)


@dataclass(frozen=True)
class SmallObject:
    """A movable everyday item standing on a carrier.

    ``position`` is the centre of the bottom face (on the carrier surface); ``size`` is the
    object's own (length, width, height) before ``yaw``.
    """

    id: str
    category: str
    color: str
    size: Vec3
    mesh: str
    carrier_id: str
    position: Vec3
    yaw: float

    @property
    def radius(self) -> float:
        """Radius of the bounding circle of the footprint (used for overlap tests)."""
        return 0.5 * math.hypot(self.size[0], self.size[1])

    @property
    def description(self) -> str:
        return f"{self.color} {self.category}"


@dataclass(frozen=True)
class Scene:
    """A whole home: structure, furniture and the small objects in their survey placement."""

    id: str
    seed: int
    extent: Vec2
    wall_height: float
    rooms: tuple[Room, ...]
    doors: tuple[Door, ...]
    walls: tuple[Wall, ...]
    furniture: tuple[Furniture, ...]
    objects: tuple[SmallObject, ...]
    schema_version: int = SCHEMA_VERSION

    def room(self, room_id: str) -> Room:
        return next(r for r in self.rooms if r.id == room_id)

    def furniture_by_id(self, furniture_id: str) -> Furniture:
        return next(f for f in self.furniture if f.id == furniture_id)

    @property
    def carriers(self) -> tuple[Furniture, ...]:
        return tuple(f for f in self.furniture if f.is_carrier)

    def room_at(self, x: float, y: float) -> Room | None:
        return next((r for r in self.rooms if r.contains(x, y)), None)

    def with_objects(self, objects: tuple[SmallObject, ...]) -> "Scene":
        from dataclasses import replace

        return replace(self, objects=tuple(objects))


@dataclass(frozen=True)
class CameraConfig:
    """The robot's RGB-D camera (Habitat ObjectNav defaults: 0.88 m high, HFOV 79 deg)."""

    width: int = 320
    height: int = 240
    hfov_deg: float = 79.0
    mount_height: float = 0.88
    near: float = 0.05
    far: float = 20.0

    @property
    def focal_px(self) -> float:
        return (self.width / 2) / math.tan(math.radians(self.hfov_deg) / 2)


@dataclass(frozen=True, eq=False)
class Frame:
    """One rendered view. Ground truth: only the harness (env, simulated detector) sees ``instance``.

    ``depth`` is z-depth along the optical axis in metres (0 where nothing was hit);
    ``instance`` holds, per pixel, an index into ``ids`` (scene ids of furniture "f*" and small
    objects "o*"), -1 for structure (floor, walls) and background.
    """

    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32
    instance: np.ndarray  # (H, W) int32
    ids: tuple[str, ...]
    pose: Pose2D


@dataclass(frozen=True)
class Goal:
    """One goal of a sequence. ``target_ids`` are every instance that satisfies it."""

    index: int
    kind: str  # "semantic" | "instance" | "demand"
    modality: str  # "text" | "image" | "both"
    instruction: str  # the text shown to the agent ("" for image-only goals)
    target_ids: tuple[str, ...]
    image_target_id: str | None = None  # the instance an image goal shows


@dataclass(frozen=True)
class Episode:
    """A long navigation sequence in one scene after one relocation of its small objects."""

    id: str
    suite: str
    scene_id: str
    sequence_index: int
    start: Pose2D
    objects: tuple[SmallObject, ...]  # placement after relocation (what the agent navigates in)
    goals: tuple[Goal, ...]


@dataclass(frozen=True)
class GoalRecord:
    """Raw facts of one goal as the env logged them; metrics are computed from these."""

    index: int
    kind: str
    modality: str
    success: bool
    stop_called: bool
    steps: int
    path_length: float
    shortest_length: float
    failure: str | None  # None | "wrong_instance" | "stopped_elsewhere" | "out_of_steps" | "never_seen"
    start: Pose2D
    end: Pose2D
    trajectory: tuple[Vec2, ...] = field(default=(), compare=True)


@dataclass(frozen=True)
class EpisodeRecord:
    """Everything the env observed of one episode run by one agent."""

    episode_id: str
    scene_id: str
    goals: tuple[GoalRecord, ...]
