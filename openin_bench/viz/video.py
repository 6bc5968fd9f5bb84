"""Episode videos: the robot's view with its detections, the goal, the agent's own picture of its
state (when it offers one) and the top-down truth with the trajectory and current goal.

Layout, fixed for a whole video (all frames one size, padded to multiples of 16 px):
``[view over goal | agent's state picture (if the agent has state_picture) | top-down truth]``,
every panel ``MAP_HEIGHT_PX`` high. A goal without an image shows its text on a neutral panel.
The agent's picture is the one it draws of its state after acting on the previous observation
(the frame shows the observation that action produced); it is letterboxed into a square panel.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import imageio.v2 as imageio
import matplotlib.pyplot as plt
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .topdown import draw_path, draw_robot, draw_scene

MAP_HEIGHT_PX = 480
NEUTRAL = (236, 236, 240)  # empty panels: the goal text, the picture before the agent's first act
TEXT = (40, 40, 48)
BOX_COLORS = ((255, 80, 80), (80, 200, 255), (255, 210, 60), (120, 255, 120), (255, 120, 255), (255, 160, 60))


class EpisodeVideo:
    """An ``on_step`` callback for ``run_episode`` that writes an MP4 (imageio-ffmpeg).

    ``agent``: the agent being run; when it has ``state_picture(observation)`` its picture gets
    a panel of its own (drawn once per frame, only while a video is recorded).
    """

    def __init__(self, path: Path, fps: int = 8, agent=None):
        path.parent.mkdir(parents=True, exist_ok=True)
        self.writer = imageio.get_writer(path, fps=fps, macro_block_size=16)
        self.fig = self.ax = None
        self._background = self._background_goal = None  # the static layer of the goal drawn last
        self.picture = getattr(agent, "state_picture", None)
        self._acted_on: dict | None = None  # the observation the agent's last action answered

    def __call__(self, env, observation: dict, info: dict) -> None:
        picture = self.picture(self._acted_on) if self.picture is not None and self._acted_on is not None else None
        self._acted_on = observation
        goal = env.goal
        text = goal.spec.instruction or "<image goal>"
        title = f"goal {goal.spec.index + 1}/{len(env.episode.goals)}: {text}"
        frame = compose_frame(
            observation, self._truth_map(env, info), picture if self.picture is not None else False, goal_text=title
        )
        self.writer.append_data(frame)

    def _truth_map(self, env, info: dict) -> np.ndarray:
        """The top-down truth: scene, the goal's success region, trajectory and robot.

        The scene and the region are drawn once per goal and kept as a background; each frame
        restores it and draws only the trajectory, the robot and the title on it (blitting).
        """
        goal = env.goal
        if self.fig is None:
            w, h = env.w.scene.extent
            self.fig, self.ax = plt.subplots(figsize=(6 * w / h, 6), dpi=MAP_HEIGHT_PX / 6)
            self.fig.subplots_adjust(0, 0, 1, 0.93)
        if self._background_goal != goal.spec.index:
            self._draw_background(env)
        fig, ax = self.fig, self.ax
        fig.canvas.restore_region(self._background)
        text = goal.spec.instruction or "<image goal>"
        title = f"goal {goal.spec.index + 1}/{len(env.episode.goals)}: {text}  (d={info['distance_to_goal']:.2f} m)"
        title_artist = fig.text(0.5, 0.965, title, ha="center", va="center", fontsize=9)
        moving = draw_path(ax, goal.trajectory) + draw_robot(ax, env.pose.x, env.pose.y, env.pose.yaw)
        for artist in moving:
            ax.draw_artist(artist)
        fig.draw_artist(title_artist)
        for artist in [*moving, title_artist]:
            artist.remove()
        return np.array(fig.canvas.buffer_rgba())[..., :3]

    def _draw_background(self, env) -> None:
        """Draw the goal's static layer (scene, target highlights, success region) and keep its pixels."""
        ax, goal = self.ax, env.goal
        ax.clear()
        draw_scene(ax, env.w.scene, env.episode.objects, labels=False, highlight=goal.spec.target_ids)
        region = np.ma.masked_where(~goal.region, goal.region.astype(float))
        extent = (0, goal.region.shape[1] * env.w.grid.resolution, 0, goal.region.shape[0] * env.w.grid.resolution)
        ax.imshow(region, origin="lower", extent=extent, cmap="spring", alpha=0.35, zorder=3)
        self.fig.canvas.draw()
        self._background = self.fig.canvas.copy_from_bbox(self.fig.bbox)
        self._background_goal = goal.spec.index

    def close(self) -> None:
        self.writer.close()
        if self.fig is not None:
            plt.close(self.fig)


def compose_frame(
    observation: dict, map_rgb: np.ndarray, picture: np.ndarray | None | bool = False, goal_text: str = ""
) -> np.ndarray:
    """One video frame: the view (with its detections) over the goal image or text, the agent's
    picture panel (``False``: no panel; ``None``: an empty one), the map; padded to 16 px.

    Panel sizes depend only on the RGB size and the map's height, so every frame of an episode
    has the same size.
    """
    h = map_rgb.shape[0]
    rgb = np.asarray(observation["rgb"])[..., :3]
    scale = max(1, (h // 2) // rgb.shape[0])
    view = draw_detections(_upscale(rgb, scale), observation.get("detections", ()), scale)
    if int(observation.get("has_goal_image", 1)) and np.asarray(observation["goal_image"]).any():
        goal = _upscale(np.asarray(observation["goal_image"])[..., :3], scale)
    else:
        goal = text_panel(view.shape[1], view.shape[0], goal_text or str(observation.get("instruction") or ""))
    left = np.concatenate([view, goal], axis=0)
    left = np.pad(left, ((0, max(0, h - left.shape[0])), (0, 0), (0, 0)), constant_values=NEUTRAL[0])[:h]
    panels = [left]
    if picture is not False:
        panels.append(fit_panel(picture, h, h))
    panels.append(map_rgb)
    frame = np.concatenate(panels, axis=1)
    pad_h, pad_w = (-frame.shape[0]) % 16, (-frame.shape[1]) % 16
    return np.pad(frame, ((0, pad_h), (0, pad_w), (0, 0)), constant_values=255)


def _upscale(image: np.ndarray, scale: int) -> np.ndarray:
    return np.kron(image, np.ones((scale, scale, 1), np.uint8)) if scale > 1 else image.copy()


def _font(size: int):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow without FreeType sizes
        return ImageFont.load_default()


def draw_detections(image: np.ndarray, detections, scale: int = 1) -> np.ndarray:
    """``image`` with each detection's box (``box`` = x0, y0, x1, y1 pixels of the unscaled frame,
    x1 / y1 exclusive) outlined and labelled "caption 0.87"."""
    if not detections:
        return image
    canvas = Image.fromarray(np.ascontiguousarray(image))
    draw = ImageDraw.Draw(canvas)
    font = _font(11)
    for k, d in enumerate(detections):
        x0, y0, x1, y1 = (int(v) * scale for v in np.asarray(d["box"]).tolist())
        color = BOX_COLORS[k % len(BOX_COLORS)]
        draw.rectangle((x0, y0, max(x0, x1 - 1), max(y0, y1 - 1)), outline=color, width=2)
        words = str(d.get("caption") or d.get("label") or "").split()
        label = " ".join(words[1:] if words and words[0] in ("a", "an", "the") else words)[:24]
        text = f"{label} {float(d['confidence']):.2f}"
        tx, ty = x0 + 2, max(0, y0 - 13) if y0 >= 13 else y0 + 2
        left, top, right, bottom = draw.textbbox((tx, ty), text, font=font)
        draw.rectangle((left - 1, top - 1, right + 1, bottom + 1), fill=(0, 0, 0))
        draw.text((tx, ty), text, fill=color, font=font)
    return np.asarray(canvas)


def text_panel(width: int, height: int, text: str) -> np.ndarray:
    """The goal's text, wrapped, on a neutral panel (a goal without an image)."""
    canvas = Image.new("RGB", (width, height), NEUTRAL)
    draw = ImageDraw.Draw(canvas)
    font = _font(max(12, height // 14))
    chars = max(12, int(width / (0.55 * max(12, height // 14))))
    lines = textwrap.wrap(text, chars)[:8] or ["(no goal text)"]
    draw.text((10, 8), "goal (text only)", fill=(120, 120, 130), font=_font(max(10, height // 20)))
    y = 8 + height // 10
    for line in lines:
        draw.text((10, y), line, fill=TEXT, font=font)
        y += int(1.3 * max(12, height // 14))
    return np.asarray(canvas)


def fit_panel(picture: np.ndarray | None, height: int, width: int) -> np.ndarray:
    """``picture`` scaled to fit (aspect kept) and centred on a neutral ``height`` x ``width``
    panel; an empty panel when there is no picture yet."""
    panel = np.empty((height, width, 3), np.uint8)
    panel[:] = NEUTRAL
    if picture is None:
        return panel
    picture = np.asarray(picture)[..., :3].astype(np.uint8)
    ph, pw = picture.shape[:2]
    k = min(height / ph, width / pw)
    nh, nw = max(1, min(height, round(ph * k))), max(1, min(width, round(pw * k)))
    if (nh, nw) != (ph, pw):
        picture = np.asarray(Image.fromarray(picture).resize((nw, nh), Image.BILINEAR))
    y0, x0 = (height - nh) // 2, (width - nw) // 2
    panel[y0 : y0 + nh, x0 : x0 + nw] = picture
    return panel
