"""Image goals: the target alone, rendered in the object studio (``sim.studio``).

The picture shows the object's mesh and colour on a neutral background from one of the
studio's documented views, picked per (episode, target) by a fixed hash, so every agent run
of an episode sees the same image and nothing in it tells where the object stands.
"""

from __future__ import annotations

import zlib

from ..sim.studio import VIEWS
from ..types import Frame, SmallObject
from .world import World


def goal_view_index(episode_id: str, target_id: str) -> int:
    """The studio view an image goal uses (deterministic, independent of the placement)."""
    return zlib.crc32(f"{episode_id}/{target_id}".encode()) % len(VIEWS)


def render_goal_image(world: World, objects: tuple[SmallObject, ...], episode_id: str, target_id: str) -> Frame:
    """The studio frame of the target (its rgb is the goal image)."""
    target = next(o for o in objects if o.id == target_id)
    return world.studio.shoot(target, goal_view_index(episode_id, target_id))
