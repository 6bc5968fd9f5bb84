"""Per-scene harness state a worker builds once: the scene, its GT nav grid, its renderer, a studio.

Building the renderer is the expensive part (meshes, shaders); relocating objects between
episodes only moves poses (``SceneRenderer.set_objects``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..nav.navgrid import NavGrid
from ..perception.detector import Detections
from ..sim import SceneRenderer
from ..sim.studio import ObjectStudio
from ..types import CameraConfig, Frame, Scene
from .goal_state import GoalRegions


@dataclass
class World:
    scene: Scene
    grid: NavGrid
    renderer: SceneRenderer
    # image goals per (episode id, target id): the studio frame and its detections, the same for
    # every agent run on an episode (the detections depend on the env's noise, fixed per env)
    goal_images: dict[tuple[str, str], tuple[Frame, Detections]] = field(default_factory=dict)
    # goal regions and Dijkstra fields per (episode id, goal index): the same for every agent run on it
    goal_regions: dict[tuple[str, int], GoalRegions] = field(default_factory=dict)
    _studio: ObjectStudio | None = None

    @classmethod
    def build(cls, scene: Scene, camera: CameraConfig) -> "World":
        return cls(scene, NavGrid.from_scene(scene), SceneRenderer(scene, camera))

    @property
    def studio(self) -> ObjectStudio:
        """The object studio for image goals, built on first use."""
        if self._studio is None:
            self._studio = ObjectStudio(self.renderer.camera)
        return self._studio
