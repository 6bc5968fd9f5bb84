"""Episode videos: the robot's RGB beside a top-down map with the trajectory and current goal."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import matplotlib.pyplot as plt
import numpy as np

from .topdown import draw_path, draw_robot, draw_scene

MAP_HEIGHT_PX = 480


class EpisodeVideo:
    """An ``on_step`` callback for ``run_episode`` that writes an MP4 (imageio-ffmpeg)."""

    def __init__(self, path: Path, fps: int = 8):
        path.parent.mkdir(parents=True, exist_ok=True)
        self.writer = imageio.get_writer(path, fps=fps, macro_block_size=16)
        self.fig = self.ax = None

    def __call__(self, env, observation: dict, info: dict) -> None:
        if self.fig is None:
            w, h = env.w.scene.extent
            self.fig, self.ax = plt.subplots(figsize=(6 * w / h, 6), dpi=MAP_HEIGHT_PX / 6)
            self.fig.subplots_adjust(0, 0, 1, 0.93)
        ax = self.ax
        ax.clear()
        goal = env.goal
        draw_scene(ax, env.w.scene, env.episode.objects, labels=False, highlight=goal.spec.target_ids)
        region = np.ma.masked_where(~goal.region, goal.region.astype(float))
        ax.imshow(region, origin="lower", extent=(0, goal.region.shape[1] * env.w.grid.resolution,
                                                  0, goal.region.shape[0] * env.w.grid.resolution),
                  cmap="spring", alpha=0.35, zorder=3)
        draw_path(ax, goal.trajectory)
        draw_robot(ax, env.pose.x, env.pose.y, env.pose.yaw)
        text = goal.spec.instruction or "<image goal>"
        ax.set_title(f"goal {goal.spec.index + 1}/{len(env.episode.goals)}: {text}  "
                     f"(d={info['distance_to_goal']:.2f} m)", fontsize=9)
        self.fig.canvas.draw()
        map_rgb = np.asarray(self.fig.canvas.buffer_rgba())[..., :3]
        self.writer.append_data(_side_by_side(observation, map_rgb))

    def close(self) -> None:
        self.writer.close()
        if self.fig is not None:
            plt.close(self.fig)


def _side_by_side(observation: dict, map_rgb: np.ndarray) -> np.ndarray:
    """Robot view above the goal image (black when none) left, map right, padded to 16 px.

    The layout is the same every frame: a movie's frames must all have one size.
    """
    h = map_rgb.shape[0]
    panels = [observation["rgb"], observation["goal_image"]]
    scale = max(1, (h // 2) // observation["rgb"].shape[0])
    left = np.concatenate([np.kron(p, np.ones((scale, scale, 1), np.uint8)) for p in panels], axis=0)
    left = np.pad(left, ((0, max(0, h - left.shape[0])), (0, 0), (0, 0)))[:h]
    frame = np.concatenate([left, map_rgb], axis=1)
    pad_h, pad_w = (-frame.shape[0]) % 16, (-frame.shape[1]) % 16
    return np.pad(frame, ((0, pad_h), (0, pad_w), (0, 0)))
