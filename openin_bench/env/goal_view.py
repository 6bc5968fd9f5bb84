"""Image goals: the harness renders a view of the target as it stands after relocation."""

from __future__ import annotations

import math

import numpy as np

from ..types import SmallObject
from .world import World

VIEW_DISTANCE = (0.7, 1.6)  # metres from the object's centre to the viewpoint
MIN_TARGET_FRACTION = 0.004  # of the image: below this the view does not show the target


def render_goal_image(world: World, objects: tuple[SmallObject, ...], target_id: str) -> np.ndarray:
    """RGB of the target from the navigable viewpoint (nearest 1.1 m first) that shows it best.

    The camera stands at robot height and pitches down to the object's centre. Candidates are
    tried in a fixed order, so the image is deterministic.
    """
    target = next(o for o in objects if o.id == target_id)
    grid, cam = world.grid, world.renderer.camera
    x, y, z = target.position
    cz = z + target.size[2] / 2
    iy, ix = np.nonzero(grid.largest_component())
    wx, wy = (ix + 0.5) * grid.resolution, (iy + 0.5) * grid.resolution
    dist = np.hypot(wx - x, wy - y)
    ok = (dist >= VIEW_DISTANCE[0]) & (dist <= VIEW_DISTANCE[1])
    order = np.lexsort((wy[ok], wx[ok], np.abs(dist[ok] - 1.1)))
    best, best_count = None, -1
    for k in order[:: max(1, len(order) // 24)][:24]:
        px, py, d = float(wx[ok][k]), float(wy[ok][k]), float(dist[ok][k])
        yaw = math.atan2(y - py, x - px)
        pitch = -math.atan2(cam.mount_height - cz, d)
        frame = world.renderer.render_at((px, py, cam.mount_height), yaw, pitch)
        index = frame.ids.index(target_id)
        count = int((frame.instance == index).sum())
        if count > best_count:
            best, best_count = frame.rgb, count
        if count >= MIN_TARGET_FRACTION * frame.instance.size:
            break
    return best
