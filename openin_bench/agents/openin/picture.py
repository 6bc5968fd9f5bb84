"""The OpenIN agent's picture of its state: the live CRSG over the survey's floor plan.

Rooms (outlines and names), the agent's occupancy map (light), carriers as boxes (CR_t, the
unexplored ones, in orange; explored ones grey), carried objects as dots with short captions,
CT_t's candidates ringed with their P_R at the last decision, the chosen action's target
circled with its view point, the robot as an arrow, a found target as a star. Reads the agent,
never changes it.
"""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Circle, Rectangle

from ..pictures import draw_occupancy, draw_robot, figure_rgb, known_bounds, new_axes, short_caption

CR_COLOR = "#f58231"  # unexplored carrier (in CR_t)
EXPLORED_COLOR = "#9a9a9a"
OBJECT_COLOR = "#3060c0"
CANDIDATE_COLOR = "#d0208a"
ACTION_COLOR = "#e6194b"


def draw_openin(agent, pose) -> np.ndarray | None:
    """The picture (an (H, W, 3) uint8 RGB array) of ``agent``'s state with the robot at ``pose``
    ((x, y, yaw)); None before ``prepare`` and the first ``act``."""
    graph, state, occ = getattr(agent, "graph", None), getattr(agent, "state", None), getattr(agent, "occ", None)
    if graph is None or state is None or occ is None:
        return None
    pose = np.asarray(pose, dtype=np.float64)
    plan = tuple(getattr(agent, "floor_plan", ()) or ())
    if plan:
        xs = [v for r in plan for v in (r.bounds[0], r.bounds[2])] + [pose[0]]
        ys = [v for r in plan for v in (r.bounds[1], r.bounds[3])] + [pose[1]]
        bounds = (min(xs) - 0.3, min(ys) - 0.3, max(xs) + 0.3, max(ys) + 0.3)
    else:
        bounds = known_bounds(occ, points=[pose[:2]])
    decision = getattr(agent, "last_decision", None) or {}
    action = decision.get("action")
    ratings = getattr(agent, "last_ratings", None) or {}
    found = getattr(agent, "found", None)
    doing = (
        "none yet" if action is None else (action.kind if action.target is None else f"{action.kind} #{action.target}")
    )
    target = getattr(getattr(agent, "target", None), "texts", ())
    title = (
        f"openin: CRSG, goal {getattr(agent, 'goal_index', -1) + 1}: {short_caption(target[0], 28) if target else '?'}"
        f"\nCR_t {len(state.CR)}/{len(graph.carriers)} unexplored, CT_t {len(state.CT)}, action {doing}"
        f"{', FOUND' if found is not None else ''}"
    )
    fig, ax = new_axes(bounds, title)
    draw_occupancy(ax, occ, bounds, alpha=0.55)
    for room in plan:
        x0, y0, x1, y1 = room.bounds
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="#404040", lw=1.2, zorder=2))
        ax.text(
            x0 + 0.1, y1 - 0.1, room.name, fontsize=7.5, style="italic", color="#404040", va="top", ha="left", zorder=2
        )
    for cid, inst in graph.carriers.items():
        unexplored = cid in state.CR
        color = CR_COLOR if unexplored else EXPLORED_COLOR
        (x0, y0), (x1, y1) = inst.box_min[:2], inst.box_max[:2]
        ax.add_patch(
            Rectangle(
                (x0, y0), x1 - x0, y1 - y0, fc=color, ec=color, alpha=0.35 if unexplored else 0.25, lw=1.0, zorder=4
            )
        )
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec=color, lw=1.0, zorder=4))
        ax.text(
            0.5 * (x0 + x1),
            y0,
            inst.label,
            fontsize=5.5,
            color="#7a3a00" if unexplored else "#606060",
            ha="center",
            va="top",
            zorder=5,
        )
    for oid, o in graph.objects.items():
        ax.plot(o.center[0], o.center[1], "o", ms=3.5, color=OBJECT_COLOR, zorder=6)
        if oid not in state.CT:
            ax.annotate(
                short_caption(o.caption),
                o.center[:2],
                xytext=(2, 2),
                textcoords="offset points",
                fontsize=5.5,
                color="#203060",
                zorder=6,
            )
    for cid, ct in state.CT.items():
        ax.plot(ct.xy[0], ct.xy[1], "o", ms=11, mfc="none", mec=CANDIDATE_COLOR, mew=1.8, zorder=8)
        caption = graph.objects[cid].caption if cid in graph.objects else f"#{cid}"
        rating = ratings.get(cid)
        value = f"P_R {rating:.2f}" if rating is not None else f"ss {ct.ss:.2f}"
        ax.annotate(
            f"{short_caption(caption)}\n{value}",
            ct.xy,
            xytext=(6, 4),
            textcoords="offset points",
            fontsize=7,
            color=CANDIDATE_COLOR,
            fontweight="bold",
            zorder=9,
            bbox={"fc": "white", "ec": "none", "alpha": 0.7, "pad": 0.5},
        )
    if action is not None and action.target is not None:
        thing = graph.carriers.get(action.target) if action.kind == "explore" else graph.objects.get(action.target)
        if thing is not None:
            cx, cy = thing.center[0], thing.center[1]
            ax.add_patch(Circle((cx, cy), 0.35, fill=False, ec=ACTION_COLOR, lw=2.2, zorder=10))
            view = decision.get("view")
            if view is not None:
                ax.plot([view[0], cx], [view[1], cy], "--", color=ACTION_COLOR, lw=1, zorder=10)
                ax.plot(*view, "x", color=ACTION_COLOR, ms=8, mew=2, zorder=10)
    if found is not None:
        ax.plot(found[0], found[1], "*", color="gold", ms=18, mec="k", mew=0.8, zorder=12)
    draw_robot(ax, pose)
    ax.text(
        0.99,
        0.01,
        "orange: CR_t   grey: explored   ring: CT_t   red: action, x view point",
        transform=ax.transAxes,
        fontsize=6.5,
        ha="right",
        va="bottom",
        zorder=30,
        bbox={"fc": "white", "ec": "none", "alpha": 0.75, "pad": 1},
    )
    return figure_rgb(fig)
