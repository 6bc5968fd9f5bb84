"""Back-projection of z-depth images to world-frame points (agent side: uses only observations).

Pinhole model of ``CameraConfig``: square pixels with focal ``camera.focal_px`` (from the
HFOV), principal point at the image centre, pixel (row v, column u) sampled at its centre
(u + 0.5, v + 0.5). The camera sits at ``(pose.x, pose.y, camera.mount_height)``, looks along
``pose.yaw`` tilted up by ``pitch``; image rows grow downwards, columns to the robot's right.
"""

from __future__ import annotations

import math

import numpy as np

from ..types import CameraConfig, Pose2D


def as_pose(pose: Pose2D | np.ndarray | tuple) -> Pose2D:
    """A Pose2D from a Pose2D or an observation's ``pose`` array (x, y, yaw)."""
    if isinstance(pose, Pose2D):
        return pose
    x, y, yaw = (float(v) for v in pose)
    return Pose2D(x, y, yaw)


def pixel_offsets(camera: CameraConfig) -> tuple[np.ndarray, np.ndarray]:
    """Per column the rightward, per row the upward offset of the pixel ray at unit forward depth."""
    f = camera.focal_px
    right = (np.arange(camera.width) + 0.5 - camera.width / 2) / f
    up = (camera.height / 2 - np.arange(camera.height) - 0.5) / f
    return right, up


def backproject(
    depth: np.ndarray,
    pose: Pose2D | np.ndarray,
    camera: CameraConfig,
    *,
    mask: np.ndarray | None = None,
    stride: int = 1,
    max_range: float | None = None,
    pitch: float = 0.0,
) -> np.ndarray:
    """(N, 3) float32 world points of the valid pixels: depth > 0 and <= ``max_range`` (default far).

    ``mask`` (H, W) selects pixels; ``stride`` keeps every stride-th row and column.
    """
    pose = as_pose(pose)
    if depth.shape != (camera.height, camera.width):
        raise ValueError(f"depth shape {depth.shape} does not match the camera ({camera.height}, {camera.width})")
    max_range = camera.far if max_range is None else max_range
    right_of_col, up_of_row = pixel_offsets(camera)
    d = depth[::stride, ::stride]
    keep = (d > 0) & (d <= max_range)
    if mask is not None:
        keep &= mask[::stride, ::stride]
    vi, ui = np.nonzero(keep)
    d = d[vi, ui].astype(np.float64)
    right = right_of_col[::stride][ui] * d  # camera frame: forward = d, right, up
    up = up_of_row[::stride][vi] * d
    cp, sp = math.cos(pitch), math.sin(pitch)
    forward_h = cp * d - sp * up  # horizontal distance along the heading
    height = sp * d + cp * up + camera.mount_height
    cy, sy = math.cos(pose.yaw), math.sin(pose.yaw)
    # the robot's left is (-sin yaw, cos yaw); right is its negative
    x = pose.x + cy * forward_h + sy * right
    y = pose.y + sy * forward_h - cy * right
    return np.stack([x, y, height], axis=1).astype(np.float32)
