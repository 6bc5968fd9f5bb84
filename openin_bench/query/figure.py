"""``queries.png``: representative queries on top-down maps, one column per map (paper, Fig. 4).

Rows: one query per kind of question, semantic, instance named by carrier, instance named by
colour, instance shown by image, demand, each the first in file order whose outcome differs
between the maps (else the first of its kind). A panel shows the scene (``viz.topdown``: rooms,
furniture footprints, small objects), zoomed on the targets and the answers; the targets are
circled, the map's answer is a marker (filled circle: success, cross: failure).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ..types import Scene
from ..viz.topdown import draw_scene, plt
from .generate import BenchQuery

ROWS = (
    ("semantic", lambda q: q.kind == "semantic"),
    ("instance: carrier", lambda q: q.form == "carrier"),
    ("instance: colour", lambda q: q.form == "color"),
    ("instance: image", lambda q: q.modality in ("image", "both")),
    ("demand", lambda q: q.kind == "demand"),
)
MAP_COLORS = ("#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#17becf")
MIN_WINDOW = 3.5  # metres: the smallest zoom window side
MARGIN = 0.8


def pick_queries(queries: Sequence[BenchQuery], answers: Sequence[dict]) -> list[tuple[str, BenchQuery]]:
    outcomes: dict[str, set[bool]] = {}
    for a in answers:
        outcomes.setdefault(a["query_id"], set()).add(bool(a["success"]))
    picked, used = [], set()
    for label, wanted in ROWS:
        pool = [q for q in queries if wanted(q) and q.id not in used]
        if not pool:
            continue
        q = next((q for q in pool if len(outcomes.get(q.id, ())) > 1), pool[0])
        used.add(q.id)
        picked.append((label, q))
    return picked


def _window(scene: Scene, points: list[tuple[float, float]]) -> tuple[float, float, float, float]:
    """A square around ``points`` (at least ``MIN_WINDOW``), shifted inside the home where it fits."""
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    x0, x1, y0, y1 = min(xs) - MARGIN, max(xs) + MARGIN, min(ys) - MARGIN, max(ys) + MARGIN
    side = max(x1 - x0, y1 - y0, MIN_WINDOW)
    lo_x, hi_x = _fit((x0 + x1) / 2, side, -0.3, scene.extent[0] + 0.3)
    lo_y, hi_y = _fit((y0 + y1) / 2, side, -0.3, scene.extent[1] + 0.3)
    return lo_x, hi_x, lo_y, hi_y


def _fit(centre: float, side: float, lo: float, hi: float) -> tuple[float, float]:
    if side >= hi - lo:
        return lo, hi
    a = min(max(centre - side / 2, lo), hi - side)
    return a, a + side


def _describe(q: BenchQuery, scene: Scene) -> str:
    if q.modality == "text":
        return q.text
    shown = next(o for o in scene.objects if o.id == q.image_target_id)
    image = f"[image of the {shown.description}]"
    return image if q.modality == "image" else f"{q.text} + {image}"


def save_query_figure(
    queries: Sequence[BenchQuery], answers: Sequence[dict], scenes: dict[str, Scene], maps: Sequence[str], path: Path
) -> Path:
    picked = pick_queries(queries, answers)
    by_key = {(a["map"], a["query_id"]): a for a in answers}
    rows, cols = max(len(picked), 1), max(len(maps), 1)
    fig, axes = plt.subplots(
        rows, cols, figsize=(3.4 * cols + 1.2, 3.4 * rows + 0.4), squeeze=False, layout="constrained"
    )
    for r, (label, q) in enumerate(picked):
        scene = scenes[q.scene_id]
        targets = [o for o in scene.objects if o.id in q.target_ids]
        points = [o.position[:2] for o in targets]
        for m in maps:
            a = by_key.get((m, q.id))
            if a and all(v is not None for v in a["position"]):
                x, y = a["position"][:2]
                if -1 <= x <= scene.extent[0] + 1 and -1 <= y <= scene.extent[1] + 1:
                    points.append((x, y))
        x0, x1, y0, y1 = _window(scene, points)
        for c, m in enumerate(maps):
            ax = axes[r][c]
            draw_scene(ax, scene, labels=True, highlight=q.target_ids)
            for o in targets:
                ax.add_patch(
                    plt.Circle(
                        o.position[:2], max(o.radius, 0.07) + 0.12, fill=False, edgecolor="#00a000", lw=2.0, zorder=8
                    )
                )
            a = by_key.get((m, q.id))
            status = "no answer"
            if a and all(v is not None for v in a["position"]):
                x, y = a["position"][:2]
                color = MAP_COLORS[c % len(MAP_COLORS)]
                if a["success"]:
                    ax.plot(x, y, "o", ms=9, mfc=color, mec="white", mew=1.5, zorder=11)
                else:
                    ax.plot(x, y, "X", ms=10, mfc="#d62728", mec="white", mew=1.2, zorder=11)
                near = a["nearest_id"]
                nd = a["nearest_distance"]
                status = ("success" if a["success"] else "fail") + (
                    f" (nearest {near}, {nd:.2f} m)" if near is not None and nd is not None else ""
                )
            ax.set_xlim(x0, x1)
            ax.set_ylim(y0, y1)
            for t in ax.texts:  # labels outside the zoom window stay out of the neighbours
                t.set_clip_on(True)
            ax.set_title(f"{m}: {status}", fontsize=7)
            if c == 0:
                text = _describe(q, scene)
                ax.set_ylabel(f"{label}\n{q.id}\n{_wrap(text)}", fontsize=7)
    for ax in axes.ravel()[len(picked) * cols :]:
        ax.axis("off")
    fig.suptitle(
        "Query results on the offline maps (targets circled green; answer: dot = success, cross = failure)", fontsize=9
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def _wrap(text: str, width: int = 34) -> str:
    words, lines, line = text.split(), [], ""
    for w in words:
        if line and len(line) + 1 + len(w) > width:
            lines.append(line)
            line = w
        else:
            line = f"{line} {w}".strip()
    if line:
        lines.append(line)
    return "\n".join(lines)
