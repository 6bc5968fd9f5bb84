"""Frame rate of ``SceneRenderer.render`` against a bare SAPIEN loop on the same scene.

Both loops drive the same SAPIEN scene and camera through the same poses and read the same
pictures; the bare loop skips everything the harness adds (pose conversion, depth and
instance decoding, the Frame). They alternate in short blocks (ABBA order) so a noisy machine
slows both alike, and each loop's frame time is the median over its blocks, so a burst of
load elsewhere does not decide the result. The ratio sim/bare says how much of a frame is
harness overhead.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..types import CameraConfig, Pose2D, Scene
from .renderer import PICTURES, SceneRenderer, sapien_pose

BLOCK = 10  # frames per timed block


def bench_poses(scene: Scene, n: int) -> list[Pose2D]:
    """``n`` deterministic robot poses spread over the rooms, turning 30 degrees each."""
    poses = []
    for i in range(n):
        room = scene.rooms[i % len(scene.rooms)]
        x0, y0, x1, y1 = room.bounds
        a = (i * 0.618034) % 1.0
        b = (i * 0.414214) % 1.0
        poses.append(Pose2D(x0 + (0.2 + 0.6 * a) * (x1 - x0), y0 + (0.2 + 0.6 * b) * (y1 - y0), i * math.pi / 6))
    return poses


def bench_render(scene: Scene, camera: CameraConfig = CameraConfig(), n_frames: int = 200, warmup: int = 10) -> dict:
    """Frames per second of ``SceneRenderer.render`` and of the bare loop (median block), and their ratio."""
    renderer = SceneRenderer(scene, camera)
    poses = bench_poses(scene, n_frames)
    sapien_poses = [sapien_pose((p.x, p.y, camera.mount_height), p.yaw) for p in poses]
    sapien_scene, cam, cam_entity = renderer._sapien, renderer._camera, renderer._camera_entity

    def sim(i: int) -> None:
        renderer.render(poses[i])

    def bare(i: int) -> None:
        cam_entity.set_pose(sapien_poses[i])
        sapien_scene.update_render()
        cam.take_picture()
        for name in PICTURES:
            cam.get_picture(name)

    for i in range(warmup):
        sim(i % n_frames)
        bare(i % n_frames)
    per_frame: dict = {sim: [], bare: []}
    for block, start in enumerate(range(0, n_frames, BLOCK)):
        frames = range(start, min(start + BLOCK, n_frames))
        for loop in (sim, bare) if block % 4 in (0, 3) else (bare, sim):
            t0 = time.perf_counter()
            for i in frames:
                loop(i)
            per_frame[loop].append((time.perf_counter() - t0) / len(frames))
    fps_sim, fps_bare = 1 / float(np.median(per_frame[sim])), 1 / float(np.median(per_frame[bare]))
    return {
        "width": camera.width,
        "height": camera.height,
        "frames": n_frames,
        "fps_sim": fps_sim,
        "fps_bare": fps_bare,
        "ratio": fps_sim / fps_bare,
        "ms_sim": 1000 / fps_sim,
        "ms_bare": 1000 / fps_bare,
    }
