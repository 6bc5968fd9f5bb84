"""Object-centric goal images: one small object alone on a neutral background, in studio light.

An image goal shows *the object*, not its place: nothing of the room, the carrier or the floor
is in the picture (the paper describes the goal image with a VLM and compares its colour
histogram with the object's). The object stands at the origin in its own frame; the camera
looks at its centre from one of ``VIEWS`` (azimuth around the object in its own frame,
elevation above the horizontal), at the distance where its bounding sphere fills
``FILL`` of the vertical field of view. The light is the scene renderer's, so colours and
histograms match what the robot sees in the home.
"""

from __future__ import annotations

import math

import numpy as np
import sapien
from sapien import render as sr

from ..scenes.assets import small_object_parts
from ..types import CameraConfig, Frame, Pose2D, SmallObject
from .renderer import AMBIENT, LIGHTS, flat_shape, sapien_pose
from .shaders import minimal_shader_dir

# (azimuth, elevation) in degrees: eight sides, seen from slightly above as a person photographs
# an object on a table.
VIEWS = tuple((float(a), 25.0) for a in range(0, 360, 45))
FILL = 0.6  # of the vertical field of view spanned by the object's bounding sphere
BACKGROUND = (128, 128, 128)  # neutral grey sRGB behind the object


class ObjectStudio:
    """Renders small objects alone with the robot's camera intrinsics. Build once per process."""

    def __init__(self, camera: CameraConfig = CameraConfig()):
        sr.set_picture_format("Color", "r8g8b8a8unorm")
        self.camera = camera
        self._sapien = sapien.Scene([sr.RenderSystem()])
        self._sapien.set_ambient_light(list(AMBIENT))
        for direction, color in LIGHTS:
            self._sapien.add_directional_light(list(direction), list(color), shadow=False)
        self._camera_entity = sapien.Entity()
        self._camera = sr.RenderCameraComponent(camera.width, camera.height, minimal_shader_dir())
        self._camera.set_fovx(math.radians(camera.hfov_deg), compute_y=True)
        self._camera.near, self._camera.far = 0.01, 10.0
        self._camera_entity.add_component(self._camera)
        self._sapien.add_entity(self._camera_entity)
        self._object: sapien.Entity | None = None

    def shoot(self, obj: SmallObject, view: int) -> Frame:
        """The object alone from ``VIEWS[view]``: rgb on the grey background, depth, its mask
        (``instance`` 0 on the object, -1 elsewhere; ``ids`` = (obj.id,))."""
        if self._object is not None:
            self._sapien.remove_entity(self._object)
        entity, body = sapien.Entity(), sr.RenderBodyComponent()
        for part in small_object_parts(obj):
            body.attach(flat_shape(part))
        entity.add_component(body)
        self._sapien.add_entity(entity)
        self._object = entity

        azimuth, elevation = (math.radians(v) for v in VIEWS[view % len(VIEWS)])
        centre_z = obj.size[2] / 2
        radius = 0.5 * math.sqrt(sum(s * s for s in obj.size))
        vfov = 2 * math.atan(math.tan(math.radians(self.camera.hfov_deg) / 2) * self.camera.height / self.camera.width)
        dist = radius / math.tan(FILL * vfov / 2)
        eye = (
            dist * math.cos(elevation) * math.cos(azimuth),
            dist * math.cos(elevation) * math.sin(azimuth),
            centre_z + dist * math.sin(elevation),
        )
        self._camera_entity.set_pose(sapien_pose(eye, azimuth + math.pi, -elevation))
        self._sapien.update_render()
        self._camera.take_picture()
        rgb = self._camera.get_picture("Color")[..., :3].copy()
        position = self._camera.get_picture("PositionSegmentation")
        depth = np.multiply(position[..., 2], -0.001, dtype=np.float32)
        hit = position[..., 3] == entity.per_scene_id
        rgb[~hit] = BACKGROUND
        depth[~hit] = 0.0
        return Frame(
            rgb=rgb,
            depth=depth,
            instance=np.where(hit, 0, -1).astype(np.int32),
            ids=(obj.id,),
            pose=Pose2D(eye[0], eye[1], azimuth + math.pi),
        )
