"""Top-down maps of a home (matplotlib): rooms, walls, doors, furniture, small objects, paths.

One drawing function serves ``scenes show``, episode videos and the HTML report.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from ..scenes.assets import home_finishes  # noqa: E402
from ..scenes.colors import OBJECT_COLORS  # noqa: E402
from ..types import Scene, SmallObject, Vec2  # noqa: E402


def draw_scene(
    ax, scene: Scene, objects: Sequence[SmallObject] | None = None, labels: bool = True, highlight: Sequence[str] = ()
) -> None:
    """Draw ``scene`` (with ``objects`` instead of its own if given) on a matplotlib axis."""
    objects = scene.objects if objects is None else objects
    floors, _ = home_finishes(scene)
    for room in scene.rooms:
        x0, y0, x1, y1 = room.bounds
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color=floors[room.id][:3], alpha=0.35, lw=0))
        if labels:
            ax.text(x0 + 0.15, y1 - 0.15, room.name, fontsize=8, weight="bold", va="top", color="#333")
    for wall in scene.walls:
        x0, y0, x1, y1 = wall.bounds
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="#222", lw=0))
    for f in scene.furniture:
        x0, y0, x1, y1 = f.footprint
        face = "#c9a27a" if f.is_carrier else "#b5b5b5"
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor=face, edgecolor="#5a4632", lw=0.8))
        if labels:
            ax.text((x0 + x1) / 2, (y0 + y1) / 2, f.kind, fontsize=5.5, ha="center", va="center", color="#3b2a1a")
    for o in objects:
        x, y, _ = o.position
        edge = "#ff00ff" if o.id in highlight else "#111"
        ax.add_patch(
            Circle(
                (x, y),
                max(o.radius, 0.07),
                facecolor=OBJECT_COLORS[o.color][:3],
                edgecolor=edge,
                lw=1.6 if o.id in highlight else 0.6,
                zorder=5,
            )
        )
        if labels:
            ax.annotate(
                o.description, (x, y), xytext=(3, 3), textcoords="offset points", fontsize=5, color="#111", zorder=6
            )
    ax.set_xlim(-0.3, scene.extent[0] + 0.3)
    ax.set_ylim(-0.3, scene.extent[1] + 0.3)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def draw_path(ax, points: Sequence[Vec2], color: str = "#d62728", label: str | None = None) -> list:
    """A trajectory with its start (circle) and end (cross); returns the artists added."""
    if not points:
        return []
    xs, ys = zip(*points)
    return [
        *ax.plot(xs, ys, color=color, lw=1.4, label=label, zorder=7),
        *ax.plot(xs[0], ys[0], "o", color=color, ms=4, zorder=8),
        *ax.plot(xs[-1], ys[-1], "x", color=color, ms=6, mew=2, zorder=8),
    ]


def draw_robot(ax, x: float, y: float, yaw: float) -> list:
    """The robot as a disc with a heading arrow; returns the artists added."""
    disc = ax.add_patch(Circle((x, y), 0.18, facecolor="#1f77b4", edgecolor="white", lw=1, zorder=9))
    return [disc, ax.arrow(x, y, 0.35 * math.cos(yaw), 0.35 * math.sin(yaw), width=0.04, color="white", zorder=10)]


def scene_figure(scene: Scene, width_in: float = 10.0):
    """A figure sized to the home's aspect ratio, and its axis."""
    aspect = scene.extent[1] / scene.extent[0]
    fig, ax = plt.subplots(figsize=(width_in, width_in * aspect))
    fig.subplots_adjust(0.01, 0.01, 0.99, 0.99)
    return fig, ax


def save_scene_map(scene: Scene, path, title: str | None = None) -> None:
    """``scenes show``: the labelled top-down map as a PNG."""
    fig, ax = scene_figure(scene)
    draw_scene(ax, scene)
    if title:
        ax.set_title(title, fontsize=10)
    fig.savefig(path, dpi=160)
    plt.close(fig)
