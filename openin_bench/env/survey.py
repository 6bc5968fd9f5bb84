"""The survey: a pre-collected RGB-D tour of a scene before relocation (the paper's offline data).

At the navigable cell nearest each room's centre (and each door) the robot turns 360 deg in
30 deg steps, and it takes one view of every carrier's top from about 1.2 m; every frame
keeps its pose, RGB, depth and simulated detections. The floor plan
(room names and rectangles, no objects) comes with it: the paper's prior-based room partition.
Cached on disk per (scene, camera, detector noise) under ``$OPENIN_CACHE`` (default
``~/.cache/openin-bench``), so a worker collects each scene's survey once. A cache file holds
a sha256 of its content (meta and arrays), checked on every load; a truncated, corrupt or
mismatching file is collected again and replaced atomically (temporary file, fsync, rename),
with a warning, so a damaged entry heals on the next request instead of failing every run.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..codec import decode, encode
from ..datadirs import cache_dir
from ..fsutil import DamagedFileError, unusable_path
from ..perception.detector import NOISE_VERSION, Detection, DetectorNoise, Detections, detect
from ..scenes.io import scene_to_json
from ..types import CameraConfig, Pose2D, Rect, Scene
from .front_end import front_end
from .tokens import opaque
from .world import World

TURNS = 12
SURVEY_FORMAT = 4  # 2: per-home floors and walls, detector noise v2; 3: a view of every carrier's top;
# 4: the cache file carries a sha256 of its content (same frames as 3)
_ARRAYS = ("rgb", "depth", "labels")
CARRIER_VIEW_M = 1.2  # metres from a carrier's top centre to its survey view, within ...
CARRIER_VIEW_MAX_M = 2.0  # ... this distance of the top (the 'within about 2 m')


@dataclass(frozen=True, eq=False)
class SurveyFrame:
    pose: Pose2D
    rgb: np.ndarray
    depth: np.ndarray
    detections: Detections


@dataclass(frozen=True)
class FloorPlanRoom:
    name: str
    type: str
    bounds: Rect


@dataclass(frozen=True, eq=False)
class Survey:
    """The tour an agent is handed. ``token`` names the home opaquely (``env.tokens``)."""

    token: str
    camera: CameraConfig
    frames: tuple[SurveyFrame, ...]
    floor_plan: tuple[FloorPlanRoom, ...]


def survey_poses(world: World) -> list[Pose2D]:
    """Viewpoints: a 360 deg spin (12 headings) at the reachable cell nearest each room centre and
    each door, then one view of every carrier's top, as the person collecting the offline data
    would take it: from the reachable cell about ``CARRIER_VIEW_M`` from the top's centre that
    sees it past walls, facing it."""
    grid, scene = world.grid, world.scene
    main = grid.largest_component()
    iy, ix = np.nonzero(main)
    xs, ys = (ix + 0.5) * grid.resolution, (iy + 0.5) * grid.resolution
    spots = [r.center for r in scene.rooms] + [d.center for d in scene.doors]
    poses = []
    for sx, sy in spots:
        k = int(np.argmin(np.hypot(xs - sx, ys - sy)))
        poses += [
            Pose2D(round(float(xs[k]), 3), round(float(ys[k]), 3), round(t * 2 * math.pi / TURNS, 6))
            for t in range(TURNS)
        ]
    for carrier in scene.carriers:
        seen = grid.goal_region([carrier.surface.bounds], CARRIER_VIEW_MAX_M) & main
        if not seen.any():
            continue
        cy, cx = np.nonzero(seen)
        px, py = (cx + 0.5) * grid.resolution, (cy + 0.5) * grid.resolution
        tx, ty = carrier.center
        k = int(np.lexsort((py, px, np.abs(np.hypot(px - tx, py - ty) - CARRIER_VIEW_M)))[0])
        poses.append(
            Pose2D(
                round(float(px[k]), 3),
                round(float(py[k]), 3),
                round(math.atan2(ty - py[k], tx - px[k]) % (2 * math.pi), 6),
            )
        )
    return poses


def collect_survey(world: World, noise: DetectorNoise, seed: int = 0) -> Survey:
    """Render the tour with the scene's own (pre-relocation) object placement."""
    scene = world.scene
    world.renderer.set_objects(scene.objects)
    front = front_end(scene, scene.objects, world.renderer.camera)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5EED]))
    frames = []
    for pose in survey_poses(world):
        frame = world.renderer.render(pose)
        frames.append(SurveyFrame(pose, frame.rgb.copy(), frame.depth.copy(), detect(frame, front, rng, noise)))
    plan = tuple(FloorPlanRoom(r.name, r.type, r.bounds) for r in scene.rooms)
    return Survey(opaque(scene.id), world.renderer.camera, tuple(frames), plan)


def cache_dir_problem() -> str | None:
    """Why the survey cache cannot live in ``cache_dir()`` (one line naming ``$OPENIN_CACHE``), or None."""
    problem = unusable_path(cache_dir(), directory=True)
    source = "OPENIN_CACHE" if "OPENIN_CACHE" in os.environ else "the survey cache (~/.cache/openin-bench)"
    return None if problem is None else f"{source}: {problem}"


def survey_key(scene: Scene, camera: CameraConfig, noise: DetectorNoise) -> str:
    blob = json.dumps([SURVEY_FORMAT, NOISE_VERSION, scene_to_json(scene), encode(camera), encode(noise)])
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _checksum(meta: str, arrays: dict[str, np.ndarray]) -> str:
    digest = hashlib.sha256(meta.encode())
    for name in _ARRAYS:
        digest.update(np.ascontiguousarray(arrays[name]))
    return digest.hexdigest()


def save_survey(survey: Survey, path: Path, scene_id: str) -> None:
    """Write the cache file with its checksum via a temporary file, fsync and rename."""
    meta = json.dumps(
        {
            "format": SURVEY_FORMAT,
            "scene_id": scene_id,
            "camera": encode(survey.camera),
            "poses": [encode(f.pose) for f in survey.frames],
            "detections": [[encode(d) for d in f.detections.items] for f in survey.frames],
            "floor_plan": [encode(r) for r in survey.floor_plan],
        }
    )
    arrays = {
        "rgb": np.stack([f.rgb for f in survey.frames]),
        "depth": np.stack([f.depth for f in survey.frames]),
        "labels": np.stack([f.detections.label_image for f in survey.frames]),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}.npz")
    with open(tmp, "wb") as f:
        np.savez_compressed(f, meta=np.array(meta), sha256=np.array(_checksum(meta, arrays)), **arrays)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def load_survey(path: Path) -> Survey:
    """A cached survey; ``DamagedFileError`` when the file is truncated, corrupt or fails its checksum."""
    try:
        with np.load(path) as data:
            text, digest = str(data["meta"]), str(data["sha256"])
            arrays = {name: data[name] for name in _ARRAYS}
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zlib.error) as e:
        raise DamagedFileError(f"{type(e).__name__}: {e}") from None
    if _checksum(text, arrays) != digest:
        raise DamagedFileError("content does not match its sha256")
    meta = json.loads(text)
    rgb, depth, labels = arrays["rgb"], arrays["depth"], arrays["labels"]
    frames = tuple(
        SurveyFrame(
            decode(Pose2D, p), rgb[i], depth[i], Detections(labels[i], tuple(decode(Detection, d) for d in dets))
        )
        for i, (p, dets) in enumerate(zip(meta["poses"], meta["detections"]))
    )
    plan = tuple(decode(FloorPlanRoom, r) for r in meta["floor_plan"])
    return Survey(opaque(meta["scene_id"]), decode(CameraConfig, meta["camera"]), frames, plan)


def cached_survey(
    scene: Scene, camera: CameraConfig, noise: DetectorNoise, world: World | None = None, restore: tuple | None = None
) -> Survey:
    """The survey of ``scene``: from the disk cache, or collected with ``world`` (built for it
    alone when not given: a warm cache builds no renderer) and cached.

    Collecting moves the renderer's objects to the survey placement; ``restore`` (objects)
    puts them back afterwards.
    """
    path = cache_dir() / "survey" / f"{scene.id}-{survey_key(scene, camera, noise)}.npz"
    if path.exists():
        try:
            return load_survey(path)
        except DamagedFileError as e:
            warnings.warn(f"{path}: damaged survey cache ({e}); collecting it again", RuntimeWarning, stacklevel=2)
    world = world or World.build(scene, camera)
    survey = collect_survey(world, noise)
    if restore is not None:
        world.renderer.set_objects(restore)
    save_survey(survey, path, scene.id)
    return survey


def survey_for(env) -> Survey:
    """The survey of the env's current scene (cached); the episode's placement is kept."""
    return cached_survey(env.w.scene, env.camera, env.noise, world=env.w, restore=env.episode.objects)
