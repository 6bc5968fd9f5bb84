"""Pictures of an agent's own state, the optional ``state_picture(observation)`` method.

An agent that offers ``state_picture(observation) -> np.ndarray | None`` returns an RGB uint8
image (H, W, 3) of what it believes after acting on ``observation``: the harness shows it in
episode videos and saves one per goal for the report (``runner.pictures``). Agents draw their
own state because only they know what it means; this module holds the shared drawing (on
matplotlib's Agg canvas, no pyplot state) and the pictures of the baselines (VLFM's value map,
OFM's semantic grid). Drawing reads the agent and never changes it: a picture cannot move a
record.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.patches import FancyArrow

from ..nav.mapping import OccupancyMap
from ..nav.pointcloud import as_pose

PICTURE_PX = 480  # height of a state picture
DPI = 80
EXPLORED_RGB = (0.93, 0.95, 0.97)
OBSTACLE_RGB = (0.45, 0.45, 0.47)
UNKNOWN_RGB = (1.0, 1.0, 1.0)
ROBOT_COLOR = "#1f3fbf"
ARTICLES = ("a", "an", "the")


def new_axes(bounds: Sequence[float], title: str = "", height_px: int = PICTURE_PX):
    """A figure ``height_px`` high whose one axes shows world ``bounds`` (x0, y0, x1, y1) at
    equal scale; width follows the aspect (within 0.75 - 1.8 of the height)."""
    x0, y0, x1, y1 = bounds
    aspect = min(1.8, max(0.75, (x1 - x0) / max(y1 - y0, 1e-6)))
    h_in = height_px / DPI
    fig = Figure(figsize=(h_in * aspect, h_in), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.01, 0.01, 0.98, 0.88 if title else 0.98))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_facecolor(UNKNOWN_RGB)
    if title:
        fig.suptitle(title, fontsize=8.5, y=0.985, va="top")
    return fig, ax


def figure_rgb(fig: Figure) -> np.ndarray:
    """The figure rendered to an (H, W, 3) uint8 array (a copy)."""
    fig.canvas.draw()
    return np.array(fig.canvas.buffer_rgba())[..., :3]


def known_bounds(occ: OccupancyMap, margin: float = 0.6, points: Iterable[Sequence[float]] = ()) -> tuple:
    """World (x0, y0, x1, y1) around the explored and obstacle cells and ``points``, plus ``margin``."""
    iy, ix = np.nonzero(occ.explored | occ.obstacle)
    xs, ys = [], []
    if iy.size:
        wx, wy = occ.cell_to_world(np.array([iy.min(), iy.max()]), np.array([ix.min(), ix.max()]))
        xs += [float(wx[0]), float(wx[1])]
        ys += [float(wy[0]), float(wy[1])]
    for p in points:
        xs.append(float(p[0]))
        ys.append(float(p[1]))
    if not xs:
        cx, cy = occ.cell_to_world(occ.shape[0] / 2, occ.shape[1] / 2)
        xs, ys = [float(cx)], [float(cy)]
    x0, x1, y0, y1 = min(xs) - margin, max(xs) + margin, min(ys) - margin, max(ys) + margin
    side = 3.0  # never zoom in beyond a 3 m square
    if x1 - x0 < side:
        x0, x1 = 0.5 * (x0 + x1) - side / 2, 0.5 * (x0 + x1) + side / 2
    if y1 - y0 < side:
        y0, y1 = 0.5 * (y0 + y1) - side / 2, 0.5 * (y0 + y1) + side / 2
    return x0, y0, x1, y1


def _window(occ: OccupancyMap, bounds: Sequence[float]) -> tuple[slice, slice, tuple[float, float, float, float]]:
    """The cell window of ``bounds`` (clipped to the map) and its world extent for ``imshow``."""
    x0, y0, x1, y1 = bounds
    (ly, hy), (lx, hx) = occ.world_to_cell(np.array([x0, x1]), np.array([y0, y1]))
    h, w = occ.shape
    ly, lx = int(np.clip(ly, 0, h)), int(np.clip(lx, 0, w))
    hy, hx = int(np.clip(hy + 1, ly, h)), int(np.clip(hx + 1, lx, w))
    r, (ox, oy) = occ.resolution, occ.origin
    return slice(ly, hy), slice(lx, hx), (ox + lx * r, ox + hx * r, oy + ly * r, oy + hy * r)


def draw_raster(ax, occ: OccupancyMap, rgba: np.ndarray, bounds: Sequence[float], zorder: float = 1) -> None:
    """An (h, w, 4) float image laid on the map's cells (only the window of ``bounds`` is drawn)."""
    sy, sx, extent = _window(occ, bounds)
    part = rgba[sy, sx]
    if part.size:
        ax.imshow(part, origin="lower", extent=extent, interpolation="nearest", zorder=zorder)


def draw_occupancy(ax, occ: OccupancyMap, bounds: Sequence[float], alpha: float = 1.0, zorder: float = 1) -> None:
    """Explored cells light, obstacle cells grey, unknown transparent."""
    sy, sx, extent = _window(occ, bounds)
    explored, obstacle = occ.explored[sy, sx], occ.obstacle[sy, sx]
    if not explored.size:
        return
    img = np.zeros(explored.shape + (4,), np.float32)
    img[explored] = (*EXPLORED_RGB, alpha)
    img[obstacle] = (*OBSTACLE_RGB, alpha)
    ax.imshow(img, origin="lower", extent=extent, interpolation="nearest", zorder=zorder)


def draw_robot(ax, pose, color: str = ROBOT_COLOR, length: float = 0.45) -> None:
    """The robot as an arrow along its heading, from a dot at its position."""
    pose = as_pose(pose)
    dx, dy = length * math.cos(pose.yaw), length * math.sin(pose.yaw)
    ax.add_patch(
        FancyArrow(
            pose.x,
            pose.y,
            dx,
            dy,
            width=0.07,
            head_width=0.26,
            head_length=0.2,
            length_includes_head=True,
            color=color,
            zorder=20,
        )
    )
    ax.plot([pose.x], [pose.y], "o", color=color, ms=5, zorder=21)


def short_caption(caption: str, limit: int = 16) -> str:
    """A caption short enough to label a dot: no article; the first and last word when too long."""
    words = str(caption).split()
    if words and words[0].lower() in ARTICLES:
        words = words[1:]
    text = " ".join(words)
    if len(text) > limit and len(words) > 2:
        text = f"{words[0]} {words[-1]}"
    return text if len(text) <= limit else text[: limit - 1] + "…"


def label_color(label: str, palette: str = "tab20") -> tuple[float, float, float]:
    """A stable colour per label (a hash of the text into a qualitative palette)."""
    from matplotlib import colormaps

    cmap = colormaps[palette]
    h = sum((i + 1) * ord(c) for i, c in enumerate(label))
    return tuple(float(v) for v in cmap(h % cmap.N)[:3])


# ---- VLFM ----------------------------------------------------------------------------------------


def draw_vlfm(agent, observation: dict) -> np.ndarray | None:
    """VLFM's value map (colour: value, opacity: confidence) over its occupancy map, its frontiers
    (the one pursued ringed, its approach point crossed), the object map's points and target."""
    occ = getattr(agent, "occ", None)
    if occ is None:
        return None
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    pose = as_pose(observation["pose"])
    frontiers = agent.frontier_points()
    points = [(pose.x, pose.y)] + [p for _, p in frontiers]
    bounds = known_bounds(occ, points=points)
    cats = ", ".join(agent.categories) or "(no category: explore)"
    vmax = max(0.05, float(agent.value.max()))
    title = (
        f"vlfm: value map for {cats}\nmax value {float(agent.value.max()):.2f}, "
        f"{len(frontiers)} frontiers, step {agent.steps}"
    )
    fig, ax = new_axes(bounds, title)
    draw_occupancy(ax, occ, bounds)
    rgba = colormaps["plasma"](np.clip(agent.value / vmax, 0.0, 1.0)).astype(np.float32)
    rgba[..., 3] = np.clip(agent.confidence, 0.0, 1.0) * 0.85
    draw_raster(ax, occ, rgba, bounds, zorder=2)
    sy, sx, extent = _window(occ, bounds)
    obstacle = np.zeros(occ.obstacle[sy, sx].shape + (4,), np.float32)
    obstacle[occ.obstacle[sy, sx]] = (*OBSTACLE_RGB, 1.0)
    if obstacle.size:
        ax.imshow(obstacle, origin="lower", extent=extent, interpolation="nearest", zorder=3)
    for f, p in frontiers:
        ax.plot(*p, "D", color="#00a0a0", ms=5, mec="k", mew=0.5, zorder=8)
        ax.annotate(
            f"{agent.value_near(*p):.2f}",
            p,
            xytext=(3, 3),
            textcoords="offset points",
            fontsize=6.5,
            color="#006060",
            zorder=9,
        )
    if agent.last_frontier is not None:
        ax.plot(*agent.last_frontier, "o", ms=14, mfc="none", mec="#00d0d0", mew=2, zorder=9)
    if agent.frontier_goal is not None:
        ax.plot(*agent.frontier_goal, "x", color="#007070", ms=8, mew=2, zorder=9)
    for k, (centroid, xy, seen) in enumerate(agent.objects):
        ax.plot(xy[:, 0], xy[:, 1], ".", color="#d02020" if k == agent.target else "#e08080", ms=2, zorder=10)
        ax.annotate(f"seen {seen}", centroid, xytext=(4, -8), textcoords="offset points", fontsize=6.5, zorder=11)
    if agent.target_point is not None:
        ax.plot(*agent.target_point, "*", color="gold", ms=16, mec="k", mew=0.8, zorder=12)
    draw_robot(ax, pose)
    cax = ax.inset_axes((0.955, 0.03, 0.02, 0.3))
    bar = fig.colorbar(ScalarMappable(Normalize(0.0, vmax), colormaps["plasma"]), cax=cax)
    bar.ax.tick_params(labelsize=6, left=True, labelleft=True, right=False, labelright=False)
    return figure_rgb(fig)


# ---- OFM -----------------------------------------------------------------------------------------

TARGET_RGB = to_rgb("#e6194b")


def draw_ofm(agent, observation: dict) -> np.ndarray | None:
    """OFM's semantic grid over its occupancy map: one colour per label channel, the goal's
    target labels in red; the goal point (star) or the chosen frontier (ringed)."""
    occ = getattr(agent, "occ", None)
    if occ is None:
        return None
    pose = as_pose(observation["pose"])
    targets = tuple(getattr(agent, "targets", ()))
    goal = getattr(agent, "_goal_point", None)
    frontier = getattr(agent, "_frontier_point", None)
    marks = [p for p in (goal, frontier) if p is not None]
    bounds = known_bounds(occ, points=[(pose.x, pose.y), *marks])
    what = ", ".join(targets) or "(image only: explore)"
    title = (
        f"ofm (tau {agent.threshold:.2f}): semantic grid, target {what}\n"
        f"{len(agent.semantic)} labels, {agent.mapped_cells()} cells, step {agent.steps}"
    )
    fig, ax = new_axes(bounds, title)
    draw_occupancy(ax, occ, bounds)
    sy, sx, extent = _window(occ, bounds)
    rgba = np.zeros(occ.obstacle[sy, sx].shape + (4,), np.float32)
    order = sorted(agent.semantic, key=lambda lab: (lab in targets, len(agent.semantic[lab].cells), lab))
    h0, w0 = sy.start, sx.start
    legend = []
    for label in order:  # the targets last, on top
        ch = agent.semantic[label]
        if not len(ch.cells):
            continue
        iy, ix = np.divmod(ch.cells, occ.shape[1])
        iy, ix = iy - h0, ix - w0
        ok = (iy >= 0) & (iy < rgba.shape[0]) & (ix >= 0) & (ix < rgba.shape[1])
        color = TARGET_RGB if label in targets else label_color(label)
        rgba[iy[ok], ix[ok]] = (*color, 1.0 if label in targets else 0.8)
        legend.append((label, color, len(ch.cells)))
    if rgba.size:
        ax.imshow(rgba, origin="lower", extent=extent, interpolation="nearest", zorder=3)
    shown = sorted(legend, key=lambda t: (t[0] not in targets, -t[2], t[0]))[:10]
    for k, (label, color, n) in enumerate(shown):
        ax.text(
            0.01,
            0.99 - k * 0.045,
            f"■ {label} ({n})",
            transform=ax.transAxes,
            fontsize=7,
            color=color,
            va="top",
            ha="left",
            zorder=30,
            fontweight="bold" if label in targets else "normal",
            bbox={"fc": "white", "ec": "none", "alpha": 0.6, "pad": 0.5},
        )
    if frontier is not None:
        ax.plot(*frontier, "o", ms=14, mfc="none", mec="#00a0a0", mew=2, zorder=12)
        ax.annotate("frontier", frontier, xytext=(6, 6), textcoords="offset points", fontsize=7, color="#006060")
    if goal is not None:
        ax.plot(*goal, "*", color="gold", ms=16, mec="k", mew=0.8, zorder=13)
        ax.annotate("goal", goal, xytext=(6, 6), textcoords="offset points", fontsize=7)
    draw_robot(ax, pose)
    return figure_rgb(fig)
