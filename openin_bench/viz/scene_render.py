"""``scenes render``: RGB, depth and segmentation images from viewpoints in every room."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib import cm
from PIL import Image

from ..nav.navgrid import NavGrid
from ..sim import SceneRenderer
from ..types import CameraConfig, Pose2D, Scene


def segmentation_colors(instance: np.ndarray) -> np.ndarray:
    """A fixed pseudo-random colour per instance index, black for structure/background."""
    palette = (np.random.default_rng(0).integers(40, 256, (1024, 3))).astype(np.uint8)
    out = palette[np.clip(instance, 0, 1023)]
    out[instance < 0] = 0
    return out


def depth_image(depth: np.ndarray, far: float = 8.0) -> np.ndarray:
    """Depth as a turbo colour map (near warm, far cold), black where nothing was hit."""
    rgb = (cm.turbo_r(np.clip(depth / far, 0, 1))[..., :3] * 255).astype(np.uint8)
    rgb[depth <= 0] = 0
    return rgb


def render_scene_views(scene: Scene, out: Path, width: int, height: int, views: int) -> int:
    """Views from the reachable cell nearest each room's centre; returns the number written."""
    out.mkdir(parents=True, exist_ok=True)
    renderer = SceneRenderer(scene, CameraConfig(width=width, height=height))
    grid = NavGrid.from_scene(scene)
    iy, ix = np.nonzero(grid.largest_component())
    xs, ys = (ix + 0.5) * grid.resolution, (iy + 0.5) * grid.resolution
    written = 0
    for room in scene.rooms:
        cx, cy = room.center
        k = int(np.argmin(np.hypot(xs - cx, ys - cy)))
        for v in range(views):
            pose = Pose2D(float(xs[k]), float(ys[k]), v * 2 * math.pi / views)
            frame = renderer.render(pose)
            stem = f"{room.name.replace(' ', '_')}_{v:02d}"
            Image.fromarray(np.ascontiguousarray(frame.rgb)).save(out / f"{stem}_rgb.png")
            Image.fromarray(depth_image(frame.depth)).save(out / f"{stem}_depth.png")
            Image.fromarray(segmentation_colors(frame.instance)).save(out / f"{stem}_seg.png")
            written += 1
    return written
