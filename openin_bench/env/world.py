"""Per-scene harness state a worker builds once: the scene, its GT nav grid, its renderer.

Building the renderer is the expensive part (meshes, shaders); relocating objects between
episodes only moves poses (``SceneRenderer.set_objects``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..nav.navgrid import NavGrid
from ..perception.detector import ObjectFacts
from ..scenes.catalog import FURNITURE
from ..sim import SceneRenderer
from ..types import CameraConfig, Scene, SmallObject

MATERIALS = {"cup": "ceramic", "mug": "ceramic", "bowl": "ceramic", "vase": "ceramic", "bottle": "glass",
             "book": "paper", "clock": "plastic", "remote": "plastic", "laptop": "metal", "plant": None,
             "phone": "plastic", "keys": "metal"}


@dataclass
class World:
    scene: Scene
    grid: NavGrid
    renderer: SceneRenderer
    # image goals per (episode id, target id): every agent run on an episode sees the same view
    goal_images: dict[tuple[str, str], np.ndarray] = field(default_factory=dict)

    @classmethod
    def build(cls, scene: Scene, camera: CameraConfig) -> "World":
        return cls(scene, NavGrid.from_scene(scene), SceneRenderer(scene, camera))


def object_facts(scene: Scene, objects: tuple[SmallObject, ...]) -> dict[str, ObjectFacts]:
    """What the simulated detector may say about each scene id (furniture and small objects)."""
    facts = {f.id: ObjectFacts(category=f.kind, material="wooden" if FURNITURE[f.kind].carrier else None,
                               is_carrier=f.is_carrier) for f in scene.furniture}
    facts.update({o.id: ObjectFacts(category=o.category, color=o.color, material=MATERIALS.get(o.category))
                  for o in objects})
    return facts
