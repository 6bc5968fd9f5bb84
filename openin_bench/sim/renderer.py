"""A SAPIEN scene of one ``Scene``: built once, small objects moved by pose, RGB-D + instances.

Rendering uses SAPIEN's "minimal" rasteriser shader (without its BRDF lookup table, see
``shaders``): one forward pass that writes colour and a
``PositionSegmentation`` picture (camera-space position in mm + entity id), so a frame is two
picture reads. Colour is read as uint8 (``set_picture_format``, a process-wide SAPIEN setting
this module owns). Lavapipe's thread count (``LP_NUM_THREADS``) is left to the caller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sapien
from sapien import render as sr

from ..scenes.assets import MeshPart, furniture_parts, small_object_parts, structure_parts
from ..types import CameraConfig, Frame, Pose2D, Scene, SmallObject, Vec3
from .shaders import minimal_shader_dir

PICTURES = ("Color", "PositionSegmentation")
AMBIENT = (0.2, 0.2, 0.2)
LIGHTS = (
    ((0.5, 0.7, -1.0), (2.0, 1.95, 1.85)),
    ((-0.7, -0.3, -0.4), (0.9, 0.92, 1.0)),
)  # emission / pi is the diffuse gain


def flat_shape(part: MeshPart) -> sr.RenderShapeTriangleMesh:
    """A flat-shaded render shape of one part: every triangle gets its own vertices and face normal."""
    corners = part.vertices[part.faces]  # (M, 3, 3)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(length > 1e-12, normals / np.maximum(length, 1e-12), np.float32((0, 0, 1)))
    vertices = corners.reshape(-1, 3)
    faces = np.arange(len(vertices), dtype=np.uint32).reshape(-1, 3)
    material = sr.RenderMaterial(base_color=list(part.rgba), roughness=0.9, specular=0.2)
    return sr.RenderShapeTriangleMesh(
        vertices,
        faces,
        np.repeat(normals, 3, axis=0).astype(np.float32),
        np.zeros((len(vertices), 2), np.float32),
        material,
    )


def sapien_pose(position: Vec3, yaw: float, pitch: float = 0.0) -> sapien.Pose:
    """Pose turning +x to heading ``yaw`` (about z) tilted up by ``pitch`` (SAPIEN's camera looks along +x)."""
    cz, sz = math.cos(yaw / 2), math.sin(yaw / 2)
    cy, sy = math.cos(-pitch / 2), math.sin(-pitch / 2)
    return sapien.Pose(list(position), [cz * cy, -sz * sy, cz * sy, sz * cy])


@dataclass
class _Placed:
    """A small object's render body and the (mesh, size, colour) it was built with."""

    body: sr.RenderBodyComponent
    key: tuple


class SceneRenderer:
    """Renders one Scene from robot poses. Build once per scene; ``set_objects`` is cheap.

    Not thread-safe: one renderer is driven by one thread (SAPIEN's device is per process).
    """

    def __init__(self, scene: Scene, camera: CameraConfig = CameraConfig()):
        sr.set_picture_format("Color", "r8g8b8a8unorm")
        self.scene = scene
        self.camera = camera
        self._sapien = sapien.Scene([sr.RenderSystem()])
        self._sapien.set_ambient_light(list(AMBIENT))
        for direction, color in LIGHTS:
            self._sapien.add_directional_light(list(direction), list(color), shadow=False)
        self._add_body("structure", structure_parts(scene), (0.0, 0.0, 0.0), 0.0)
        self._furniture = [
            self._add_body(f.id, furniture_parts(f), (*f.center, 0.0), 0.0).entity for f in scene.furniture
        ]
        self._objects: dict[str, _Placed] = {}
        self.objects: tuple[SmallObject, ...] = ()
        self._camera_entity = sapien.Entity()
        self._camera = sr.RenderCameraComponent(camera.width, camera.height, minimal_shader_dir())
        self._camera.set_fovx(math.radians(camera.hfov_deg), compute_y=True)
        self._camera.near, self._camera.far = camera.near, camera.far
        self._camera_entity.add_component(self._camera)
        self._sapien.add_entity(self._camera_entity)
        self.set_objects(scene.objects)

    def _add_body(self, name: str, parts: list[MeshPart], position: Vec3, yaw: float) -> sr.RenderBodyComponent:
        entity = sapien.Entity()
        entity.name = name
        body = sr.RenderBodyComponent()
        for part in parts:
            body.attach(flat_shape(part))
        entity.add_component(body)
        entity.set_pose(sapien_pose(position, yaw))
        self._sapien.add_entity(entity)
        return body

    def set_objects(self, objects: tuple[SmallObject, ...]) -> None:
        """Make the rendered small objects exactly ``objects``: move, show, hide or create them."""
        wanted = {o.id: o for o in objects}
        for oid, placed in self._objects.items():
            if oid not in wanted and placed.body.is_enabled:
                placed.body.disable()
        for o in objects:
            key = (o.mesh, tuple(o.size), o.color)
            placed = self._objects.get(o.id)
            if placed is not None and placed.key != key:
                self._sapien.remove_entity(placed.body.entity)
                placed = None
            if placed is None:
                self._objects[o.id] = _Placed(self._add_body(o.id, small_object_parts(o), o.position, o.yaw), key)
            else:
                placed.body.entity.set_pose(sapien_pose(o.position, o.yaw))
                if not placed.body.is_enabled:
                    placed.body.enable()
        self.objects = tuple(objects)
        self.ids = tuple(f.id for f in self.scene.furniture) + tuple(wanted)
        entities = self._furniture + [self._objects[oid].body.entity for oid in wanted]
        # every entity id of the scene indexes the lookup (structure, hidden objects: -1)
        self._lookup = np.full(max(e.per_scene_id for e in self._sapien.entities) + 1, -1, np.int32)
        self._lookup[[e.per_scene_id for e in entities]] = np.arange(len(entities), dtype=np.int32)

    @property
    def entity_count(self) -> int:
        """Entities in the SAPIEN scene (structure, furniture, objects, camera)."""
        return len(self._sapien.entities)

    def render(self, pose: Pose2D, pitch: float = 0.0) -> Frame:
        """The robot camera's view at ``pose`` (mount height from the CameraConfig), tilted up by ``pitch``."""
        return self.render_at((pose.x, pose.y, self.camera.mount_height), pose.yaw, pitch)

    def render_at(self, position: Vec3, yaw: float, pitch: float = 0.0) -> Frame:
        """The view from any camera position looking along ``yaw``, tilted up by ``pitch`` (radians).

        ``rgb`` is a view into SAPIEN's RGBA picture (no copy); ``depth`` is 0 where nothing was hit.
        """
        self._camera_entity.set_pose(sapien_pose(position, yaw, pitch))
        self._sapien.update_render()
        self._camera.take_picture()
        color = self._camera.get_picture("Color")
        position_segmentation = self._camera.get_picture("PositionSegmentation")
        depth = np.multiply(position_segmentation[..., 2], -0.001, dtype=np.float32)
        instance = np.take(self._lookup, position_segmentation[..., 3])
        return Frame(
            rgb=color[..., :3],
            depth=depth,
            instance=instance,
            ids=self.ids,
            pose=Pose2D(float(position[0]), float(position[1]), float(yaw)),
        )


def build(scene: Scene, camera: CameraConfig = CameraConfig()) -> SceneRenderer:
    """Build the renderer of ``scene`` (the expensive step: meshes and, on first use, shaders)."""
    return SceneRenderer(scene, camera)
