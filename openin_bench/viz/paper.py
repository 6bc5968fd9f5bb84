"""The paper's result tables and figures (OpenIN, Sec. V "Experimental Results") computed from a run.

- Table II: SR(i) and Tasks_SR(i) (%) per scene for Vlfm, Ofm-0.4/0.55/0.7 and Ours, best per scene and
  row in pink, second in yellow.
- Fig. 3: SPL per goal index per method, one panel per scene plus all scenes.
- Table III: SR / Tasks_SR(i) with different goal-determination criteria (w/o GPT-4o, w/o text, w/o RGB).
- Table IV: SPL of the navigation strategies (only-carriers_Random, only-carriers_LLM, Ours).
- Fig. 5: SPL per goal index of Ours and Ours-w/o-update, with a shaded range.

Our agent labels (``baselines/*.yaml``) stand for the paper's methods (``METHODS``); agents missing from
a run are left out. Where the paper prints numbers (Tables II-IV) they are copied below
(``PAPER_TABLE_II`` ...) and shown beside ours. Our committed homes ``scene_N`` stand in for the paper's
Gibson scene N (``tasks/paper-v0.yaml`` mirrors Table II's scenes 2-5 and sequence counts).
"""

from __future__ import annotations

import csv
import html
import math
import os
import re
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .. import metrics  # noqa: E402
from ..runner.results import AgentRun  # noqa: E402
from .plots import PALETTE, STYLE  # noqa: E402

METHODS = {
    "vlfm": "Vlfm",
    "ofm-0.4": "Ofm-0.4",
    "ofm-0.55": "Ofm-0.55",
    "ofm-0.7": "Ofm-0.7",
    "openin": "Ours",
    "openin-no-vlm": "w/o GPT-4o",
    "openin-no-text": "w/o text",
    "openin-no-rgb": "w/o RGB",
    "openin-strategy-random": "only-carriers_Random",
    "openin-strategy-llm": "only-carriers_LLM",
    "openin-no-update": "Ours-w/o-update",
}
TABLE_II_AGENTS = ("vlfm", "ofm-0.4", "ofm-0.55", "ofm-0.7", "openin")
TABLE_III_AGENTS = ("openin-no-vlm", "openin-no-text", "openin-no-rgb", "openin")
TABLE_IV_AGENTS = ("openin-strategy-random", "openin-strategy-llm", "openin")
FIG5_AGENTS = ("openin", "openin-no-update")
ALL = "all"  # the pooled "scene" of Table II and Fig. 3
PINK, YELLOW = "#ffbfbf", "#fff101"  # the paper's tableone (255,191,191) and tabletwo (255,241,1)
MARKERS = ("o", "s", "^", "D", "*", "v", "P")
FILES = {
    "table_ii": "paper_table_ii.csv",
    "table_iii": "paper_table_iii.csv",
    "table_iv": "paper_table_iv.csv",
    "fig3": "paper_fig3_spl.png",
    "fig5": "paper_fig5_update.png",
    "html": "paper_tables.html",
}

# Paper, Table II (\label{exp-2}): percent, rows i = 1..5, columns in TABLE_II_AGENTS order, per paper
# scene. Copied as printed, including Ofm-0.7's Tasks_SR(1) = 0.0 beside its SR(1) = 20.0 in scene 2.
PAPER_TABLE_II: dict[str, dict[int, tuple[tuple[float, ...], ...]]] = {
    "SR": {
        2: (
            (40.0, 40.0, 20.0, 20.0, 85.7),
            (40.0, 0.0, 40.0, 20.0, 85.7),
            (20.0, 20.0, 20.0, 40.0, 57.1),
            (20.0, 20.0, 40.0, 40.0, 85.7),
            (0.0, 33.3, 33.3, 33.3, 75.0),
        ),
        3: (
            (20.0, 0.0, 20.0, 60.0, 80.0),
            (0.0, 0.0, 100.0, 40.0, 40.0),
            (40.0, 0.0, 0.0, 20.0, 100.0),
            (40.0, 60.0, 40.0, 40.0, 80.0),
            (0.0, 66.7, 33.3, 33.3, 100.0),
        ),
        4: (
            (0.0, 0.0, 0.0, 40.0, 83.3),
            (20.0, 20.0, 0.0, 0.0, 83.3),
            (0.0, 40.0, 20.0, 0.0, 66.7),
            (0.0, 20.0, 20.0, 0.0, 83.3),
            (0.0, 25.0, 25.0, 0.0, 75.0),
        ),
        5: (
            (0.0, 20.0, 20.0, 40.0, 40.0),
            (0.0, 40.0, 60.0, 80.0, 80.0),
            (0.0, 80.0, 60.0, 60.0, 100.0),
            (20.0, 20.0, 60.0, 40.0, 40.0),
            (0.0, 33.3, 33.3, 0.0, 66.7),
        ),
    },
    "Tasks_SR": {
        2: (
            (40.0, 40.0, 20.0, 0.0, 85.7),
            (0.0, 0.0, 20.0, 0.0, 71.4),
            (0.0, 0.0, 0.0, 0.0, 57.1),
            (0.0, 0.0, 0.0, 0.0, 42.9),
            (0.0, 0.0, 0.0, 0.0, 50.0),
        ),
        3: (
            (20.0, 0.0, 20.0, 60.0, 80.0),
            (0.0, 0.0, 20.0, 20.0, 20.0),
            (0.0, 0.0, 0.0, 0.0, 20.0),
            (0.0, 0.0, 0.0, 0.0, 0.0),
            (0.0, 0.0, 0.0, 0.0, 0.0),
        ),
        4: (
            (0.0, 0.0, 0.0, 40.0, 83.3),
            (0.0, 0.0, 0.0, 0.0, 83.3),
            (0.0, 0.0, 0.0, 0.0, 66.7),
            (0.0, 0.0, 0.0, 0.0, 66.7),
            (0.0, 0.0, 0.0, 0.0, 50.0),
        ),
        5: (
            (0.0, 20.0, 20.0, 40.0, 40.0),
            (0.0, 0.0, 0.0, 20.0, 40.0),
            (0.0, 0.0, 0.0, 20.0, 40.0),
            (0.0, 0.0, 0.0, 20.0, 20.0),
            (0.0, 0.0, 0.0, 0.0, 0.0),
        ),
    },
}
# Paper, Table III (\label{goal-criteria-ablation}): scene 4 only; (SR(i), Tasks_SR(i)) percent per object i.
PAPER_TABLE_III_SCENE = 4
PAPER_TABLE_III: dict[int, dict[str, tuple[float, float]]] = {
    1: {
        "openin-no-vlm": (66.7, 66.7),
        "openin-no-text": (83.3, 83.3),
        "openin-no-rgb": (83.3, 83.3),
        "openin": (83.3, 83.3),
    },
    2: {
        "openin-no-vlm": (66.7, 66.7),
        "openin-no-text": (50.0, 50.0),
        "openin-no-rgb": (50.0, 50.0),
        "openin": (83.3, 83.3),
    },
    3: {
        "openin-no-vlm": (66.7, 50.0),
        "openin-no-text": (66.7, 33.3),
        "openin-no-rgb": (66.7, 33.3),
        "openin": (66.7, 66.7),
    },
    4: {
        "openin-no-vlm": (83.3, 50.0),
        "openin-no-text": (50.0, 33.3),
        "openin-no-rgb": (50.0, 33.3),
        "openin": (83.3, 66.7),
    },
    5: {
        "openin-no-vlm": (50.0, 0.0),
        "openin-no-text": (25.0, 25.0),
        "openin-no-rgb": (25.0, 25.0),
        "openin": (75.0, 50.0),
    },
}
# Paper, Table IV (\label{nav-strategy-ablation}): SPL of single-instance navigation in three scenes.
PAPER_TABLE_IV = {"openin-strategy-random": 0.205, "openin-strategy-llm": 0.309, "openin": 0.342}

CSS = f"""
.paper td.best{{background:{PINK}}} .paper td.second{{background:{YELLOW}}}
.paper .pv{{display:block;color:#777;font-size:11px}} .paper th.group{{text-align:center;border-left:2px solid #ccc}}
.paper td.first{{border-left:2px solid #ccc}} .paper td.metric{{text-align:left;font-weight:600}}
.paper b{{font-weight:700}} .caption{{color:#444;max-width:1100px}}
"""


# ---------------------------------------------------------------- helpers


def pick(runs: Sequence[AgentRun], labels: Iterable[str]) -> dict[str, AgentRun]:
    """label -> run, in ``labels`` order, for the labels with finished episodes (the first such run)."""
    out: dict[str, AgentRun] = {}
    for label in labels:
        run = next((r for r in runs if r.label == label and r.records), None)
        if run is not None:
            out[label] = run
    return out


def paper_scene(scene_id: str) -> int | None:
    """The paper scene a home stands in for: ``scene_N`` -> N."""
    m = re.fullmatch(r"scene_(\d+)", scene_id)
    return int(m.group(1)) if m else None


def ranks(values: dict, digits: int = 1) -> dict:
    """The paper's highlighting: 1 for the best value, 2 for the next-best distinct value, compared as
    printed (rounded to ``digits``); ties share a rank, zeros and undefined values get none."""
    shown = {k: round(v, digits) for k, v in values.items() if v is not None and not math.isnan(v)}
    levels = sorted({v for v in shown.values() if v > 0}, reverse=True)[:2]
    return {k: levels.index(v) + 1 for k, v in shown.items() if v in levels}


def _indices(records: Iterable) -> list[int]:
    return sorted({g.index + 1 for r in records for g in r.goals})


def _pct(x: float) -> float:
    return 100.0 * x


def _scenes(runs: dict[str, AgentRun]) -> list[str]:
    return sorted({s for run in runs.values() for s in run.by_scene()}, key=lambda s: (paper_scene(s) or 0, s))


def _paper_ii(metric: str, scene: str, index: int, agent: str) -> float | None:
    n = paper_scene(scene)
    table = PAPER_TABLE_II[metric].get(n) if n is not None else None
    if table is None or not 1 <= index <= len(table):
        return None
    return table[index - 1][TABLE_II_AGENTS.index(agent)]


def _sequences(records: Sequence, index: int) -> int:
    return sum(1 for r in records if any(g.index + 1 == index for g in r.goals))


def write_csv(rows: list[dict], path: Path) -> Path:
    """Rows as CSV (columns of the first row); NaN / None as empty, floats to 4 decimals."""
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = list(rows[0]) if rows else []
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({c: _fmt(row[c]) for c in columns})
    return path


def _fmt(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, float):
        return f"{value:.4f}"
    return str(value)


def _num(value: float | None, digits: int = 1) -> str:
    return "–" if value is None or math.isnan(value) else f"{value:.{digits}f}"


def _esc(text: str) -> str:
    return html.escape(str(text))


# ---------------------------------------------------------------- Table II


def table_ii(runs: Sequence[AgentRun]) -> list[dict]:
    """One row per (scene, metric, goal index, agent): our SR(i) / Tasks_SR(i) in percent, the paper's,
    and the highlight rank (1 pink, 2 yellow) within the scene and row. Scenes in order, then ``all``
    (pooled) when the run has more than one; agents in the paper's order, missing ones left out (and an
    agent from the scenes it has no episode in)."""
    chosen = pick(runs, TABLE_II_AGENTS)
    if not chosen:
        return []
    scenes = _scenes(chosen)
    groups = scenes + ([ALL] if len(scenes) > 1 else [])
    rows = []
    for scene in groups:
        records = {a: (run.records if scene == ALL else run.by_scene().get(scene, [])) for a, run in chosen.items()}
        values = {
            a: {"SR": metrics.sr_by_index(recs), "Tasks_SR": metrics.tasks_sr(recs)} for a, recs in records.items()
        }
        indices = _indices(r for recs in records.values() for r in recs)
        for metric in ("SR", "Tasks_SR"):
            for i in indices:
                ran = [a for a in chosen if records[a]]  # an agent without episodes here shows "–"
                ours = {a: _pct(values[a][metric].get(i, math.nan)) for a in ran}
                rank = ranks(ours)
                for a in ran:
                    rows.append(
                        {
                            "scene": scene,
                            "paper_scene": paper_scene(scene) if scene != ALL else None,
                            "metric": metric,
                            "index": i,
                            "agent": a,
                            "method": METHODS[a],
                            "sequences": _sequences(records[a], i),
                            "ours_pct": ours[a],
                            "paper_pct": _paper_ii(metric, scene, i, a) if scene != ALL else None,
                            "rank": rank.get(a),
                        }
                    )
    return rows


def table_ii_html(rows: list[dict]) -> str:
    """Table II's layout: scenes as column groups, methods as columns, SR rows then Tasks_SR rows."""
    if not rows:
        return ""
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    agents = list(dict.fromkeys(r["agent"] for r in rows))
    cell = {(r["scene"], r["metric"], r["index"], r["agent"]): r for r in rows}
    indices = sorted({r["index"] for r in rows})
    head1 = "".join(f"<th class=group colspan={len(agents)}>{_esc(_scene_title(s))}</th>" for s in scenes)
    head2 = "".join(
        f"<th{' class=group' if k == 0 else ''}>{_esc(METHODS[a])}</th>" for _ in scenes for k, a in enumerate(agents)
    )
    body = []
    for metric, title in (("SR", "SR (%)"), ("Tasks_SR", "Tasks_SR(i) (%)")):
        for n, i in enumerate(indices):
            first = f"<td class=metric rowspan={len(indices)}>{title}</td>" if n == 0 else ""
            cells = []
            for s in scenes:
                for k, a in enumerate(agents):
                    r = cell.get((s, metric, i, a))
                    classes = ["first"] if k == 0 else []
                    if r is None:
                        cells.append(f"<td class='{' '.join(classes)}'>–</td>")
                        continue
                    classes += {1: ["best"], 2: ["second"]}.get(r["rank"], [])
                    paper = "" if r["paper_pct"] is None else f"<span class=pv>({r['paper_pct']:.1f})</span>"
                    cells.append(f"<td class='{' '.join(classes)}'>{_num(r['ours_pct'])}{paper}</td>")
            body.append(f"<tr>{first}<td>{i}</td>{''.join(cells)}</tr>")
    return (
        f"<div class=wide><table class=paper id=paper-table-ii><thead><tr><th colspan=2>Scenes</th>{head1}</tr>"
        f"<tr><th colspan=2>Methods</th>{head2}</tr></thead><tbody>{''.join(body)}</tbody></table></div>"
    )


def _scene_title(scene: str) -> str:
    if scene == ALL:
        return "all scenes"
    n = paper_scene(scene)
    in_paper = n is not None and n in PAPER_TABLE_II["SR"]
    return f"{scene} (paper scene {n})" if in_paper else f"{scene} (not in the paper)"


TABLE_II_CAPTION = (
    "Table II: SR(i) and Tasks_SR(i) (%) per scene; ours, with the paper's value in brackets where the paper has "
    "that scene (its scenes 2-5; our scene_N stands in for its scene N). Tasks_SR(i): goals 1..i of a sequence all "
    "succeeded; row i counts the sequences with an i-th goal. Best per scene and row in pink, second best in "
    "yellow, as in the paper (ties share a colour; zeros are not marked). The paper's Tasks_SR(1) of Ofm-0.7 in "
    "scene 2 (0.0, beside its SR(1) of 20.0) is copied as printed."
)


# ---------------------------------------------------------------- Fig. 3


def fig3(runs: Sequence[AgentRun], path: Path) -> Path | None:
    """SPL per goal index per method (Table II's methods), a panel per scene and one for all scenes."""
    chosen = pick(runs, TABLE_II_AGENTS)
    if not chosen:
        return None
    scenes = _scenes(chosen)
    panels = scenes + ([ALL] if len(scenes) > 1 else [])
    cols = min(len(panels), 3)
    rows = math.ceil(len(panels) / cols)
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows + 0.6), squeeze=False, sharey=True)
        for ax, scene in zip(axes.flat, panels):
            for agent, run in chosen.items():
                k = TABLE_II_AGENTS.index(agent)  # a method keeps its colour and marker whoever else ran
                recs = run.records if scene == ALL else run.by_scene().get(scene, [])
                by_i = metrics.spl_by_index(recs)
                if not by_i:
                    continue
                xs = sorted(by_i)
                ours = agent == "openin"
                ax.plot(
                    xs,
                    [by_i[i] for i in xs],
                    "-",
                    marker=MARKERS[k % len(MARKERS)],
                    color=PALETTE[k % len(PALETTE)],
                    lw=2.4 if ours else 1.8,
                    ms=7 if ours else 5,
                    label=METHODS[agent],
                    zorder=3 if ours else 2,
                )
            ax.set_title("all scenes" if scene == ALL else scene)
            ax.set_xlabel("object number")
            ax.set_ylim(-0.02, 1.05)
            xs = _indices(
                r for run in chosen.values() for r in (run.records if scene == ALL else run.by_scene().get(scene, []))
            )
            ax.set_xticks(xs)
        for ax in axes[:, 0]:
            ax.set_ylabel("SPL")
        for ax in list(axes.flat)[len(panels) :]:
            ax.set_visible(False)
        handles, labels = axes.flat[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), bbox_to_anchor=(0.5, 0.0))
        fig.suptitle("Fig. 3: SPL of long-sequence object navigation per object number", fontweight="bold")
        fig.tight_layout(rect=(0, 0.07, 1, 1))
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=160)
        plt.close(fig)
    return path


FIG3_CAPTION = (
    "Fig. 3: SPL(i), the mean SPL of the i-th goal of a sequence, per method; one panel per scene and "
    "one pooling all scenes (the paper plots SPL against the object number)."
)


# ---------------------------------------------------------------- Table III


def table_iii(
    runs: Sequence[AgentRun], scenes: Sequence[str] | None = None, n_resamples: int = 1000, seed: int = 0
) -> list[dict]:
    """Per goal index and agent: SR(i) / Tasks_SR(i) (%) on ``scenes`` (default all) with 95 % bootstrap
    intervals over sequences, the paper's scene-4 values; then an ``overall`` SR row per agent."""
    chosen = pick(runs, TABLE_III_AGENTS)
    if not any(a != "openin" for a in chosen):
        return []
    wanted = set(scenes) if scenes else None
    label = ",".join(sorted(wanted)) if wanted else ALL
    records = {a: [r for r in run.records if wanted is None or r.scene_id in wanted] for a, run in chosen.items()}
    records = {a: recs for a, recs in records.items() if recs}
    if not records:
        return []
    stats = {
        a: (metrics.summarize(recs), metrics.bootstrap_summary(recs, n_resamples, seed)) for a, recs in records.items()
    }
    rows = []
    indices = _indices(r for recs in records.values() for r in recs)
    for i in indices:
        for a, recs in records.items():
            value, ci = stats[a]
            paper = PAPER_TABLE_III.get(i, {}).get(a, (None, None))
            rows.append(
                {
                    "scenes": label,
                    "index": i,
                    "agent": a,
                    "method": METHODS[a],
                    "sequences": _sequences(recs, i),
                    **_with_ci("SR", value[f"SR({i})"], ci[f"SR({i})"]),
                    **_with_ci("Tasks_SR", value[f"Tasks_SR({i})"], ci[f"Tasks_SR({i})"]),
                    "SR_paper_pct": paper[0],
                    "Tasks_SR_paper_pct": paper[1],
                }
            )
    for a, recs in records.items():
        value, ci = stats[a]
        rows.append(
            {
                "scenes": label,
                "index": "overall",
                "agent": a,
                "method": METHODS[a],
                "sequences": len(recs),
                **_with_ci("SR", value["SR"], ci["SR"]),
                **_with_ci("Tasks_SR", math.nan, (math.nan, math.nan)),
                "SR_paper_pct": None,
                "Tasks_SR_paper_pct": None,
            }
        )
    return rows


def _with_ci(metric: str, value: float, ci: tuple[float, float]) -> dict:
    return {f"{metric}_pct": _pct(value), f"{metric}_lo_pct": _pct(ci[0]), f"{metric}_hi_pct": _pct(ci[1])}


def table_iii_html(rows: list[dict]) -> str:
    """Table III's layout: object index rows, one column per criterion, cells "SR / Tasks_SR" with the
    paper's (scene 4) below; the best per row in bold as in the paper; an overall SR row with its interval."""
    if not rows:
        return ""
    agents = list(dict.fromkeys(r["agent"] for r in rows))
    cell = {(r["index"], r["agent"]): r for r in rows}
    head = "".join(f"<th>{_esc(METHODS[a])}</th>" for a in agents)
    body = []
    for i in list(dict.fromkeys(r["index"] for r in rows)):
        here = [cell[(i, a)] for a in agents if (i, a) in cell]
        if i == "overall":
            cells = "".join(
                f"<td>{_num(r['SR_pct'])}<span class=ci>{_num(r['SR_lo_pct'])} – {_num(r['SR_hi_pct'])}</span></td>"
                for r in here
            )
            body.append(f"<tr><td>overall SR (95 % CI)</td>{cells}</tr>")
            continue
        best = {
            m: max((round(r[f"{m}_pct"], 1) for r in here if not math.isnan(r[f"{m}_pct"])), default=0.0)
            for m in ("SR", "Tasks_SR")
        }
        cells = []
        for a in agents:
            r = cell.get((i, a))
            if r is None:
                cells.append("<td>–</td>")
                continue
            parts = []
            for m in ("SR", "Tasks_SR"):
                v = r[f"{m}_pct"]
                text = _num(v)
                bold = not math.isnan(v) and best[m] > 0 and round(v, 1) == best[m]
                parts.append(f"<b>{text}</b>" if bold else text)
            paper = (
                ""
                if r["SR_paper_pct"] is None
                else f"<span class=pv>({r['SR_paper_pct']:.1f} / {r['Tasks_SR_paper_pct']:.1f})</span>"
            )
            cells.append(f"<td>{' / '.join(parts)}{paper}</td>")
        body.append(f"<tr><td>{i}</td>{''.join(cells)}</tr>")
    return (
        f"<div class=wide><table class=paper id=paper-table-iii><thead><tr><th>Object</th>{head}</tr></thead>"
        f"<tbody>{''.join(body)}</tbody></table></div>"
    )


def table_iii_caption(scenes: Sequence[str] | None) -> str:
    where = f"scenes {', '.join(sorted(scenes))}" if scenes else "all scenes of the run"
    return (
        f"Table III: SR(i) / Tasks_SR(i) (%) with different criteria for goal determination, on {where}; "
        f"in brackets the paper's, which used scene {PAPER_TABLE_III_SCENE} only (restrict ours with "
        f"--scene scene_{PAPER_TABLE_III_SCENE}). Best per row and value in bold, as in the paper. Overall SR "
        f"with its 95 % percentile-bootstrap interval over sequences (1000 resamples)."
    )


# ---------------------------------------------------------------- Table IV


def table_iv(runs: Sequence[AgentRun], n_resamples: int = 1000, seed: int = 0) -> list[dict]:
    """Per navigation strategy: mean SPL over all goals and SPL(1) (first goal of each sequence), each with
    a 95 % bootstrap interval over sequences, beside the paper's SPL."""
    chosen = pick(runs, TABLE_IV_AGENTS)
    if not any(a != "openin" for a in chosen):
        return []
    rows = []
    for a, run in chosen.items():
        value, ci = metrics.summarize(run.records), metrics.bootstrap_summary(run.records, n_resamples, seed)
        rows.append(
            {
                "agent": a,
                "method": METHODS[a],
                "episodes": len(run.records),
                "goals": sum(len(r.goals) for r in run.records),
                "SPL": value["SPL"],
                "SPL_lo": ci["SPL"][0],
                "SPL_hi": ci["SPL"][1],
                "SPL_paper": PAPER_TABLE_IV.get(a),
                "SPL(1)": value["SPL(1)"],
                "SPL(1)_lo": ci["SPL(1)"][0],
                "SPL(1)_hi": ci["SPL(1)"][1],
            }
        )
    return rows


def table_iv_html(rows: list[dict]) -> str:
    if not rows:
        return ""
    best = ranks({r["agent"]: r["SPL"] for r in rows}, digits=3)
    head = "".join(f"<th>{_esc(r['method'])}</th>" for r in rows)

    def cells(key: str, paper: bool) -> str:
        out = []
        for r in rows:
            v = r[key]
            text = f"<b>{_num(v, 3)}</b>" if key == "SPL" and best.get(r["agent"]) == 1 else _num(v, 3)
            ci = f"<span class=ci>{_num(r[key + '_lo'], 3)} – {_num(r[key + '_hi'], 3)}</span>"
            pv = f"<span class=pv>(paper {r['SPL_paper']:.3f})</span>" if paper and r["SPL_paper"] is not None else ""
            out.append(f"<td>{text}{ci}{pv}</td>")
        return "".join(out)

    return (
        f"<div class=wide><table class=paper id=paper-table-iv><thead><tr><th>Metric</th>{head}</tr></thead>"
        f"<tbody><tr><td>SPL</td>{cells('SPL', True)}</tr><tr><td>SPL(1)</td>{cells('SPL(1)', False)}</tr>"
        f"</tbody></table></div>"
    )


TABLE_IV_CAPTION = (
    "Table IV: SPL by navigation strategy, with 95 % bootstrap intervals over sequences and the paper's value in "
    "brackets. SPL pools every goal of the run's long sequences; the paper ran single-instance navigation in three "
    "scenes, so SPL(1), the first goal of each sequence (no earlier goal has updated the map), is the closer "
    "analogue. Best SPL in bold."
)


# ---------------------------------------------------------------- Fig. 5


def fig5(
    runs: Sequence[AgentRun], path: Path, band: str = "range", n_resamples: int = 1000, seed: int = 0
) -> str | None:
    """SPL per goal index of Ours and Ours-w/o-update, pooled over all scenes, with a shaded band: the
    min-max over scenes (``band="range"``, the paper's "range of values"; needs two scenes, else the
    bootstrap band is used) or the 95 % bootstrap interval over sequences (``band="bootstrap"``).
    Returns the caption (saying which band), or None when neither variant was run."""
    if band not in ("range", "bootstrap"):
        raise ValueError(f"band {band!r}: 'range' or 'bootstrap'")
    chosen = pick(runs, FIG5_AGENTS)
    if "openin-no-update" not in chosen:
        return None
    scenes = _scenes(chosen)
    used = band if band == "bootstrap" or len(scenes) > 1 else "bootstrap"
    xs = _indices(r for run in chosen.values() for r in run.records)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for k, (agent, run) in enumerate(chosen.items()):
            color = PALETTE[4] if agent == "openin" else PALETTE[3]  # Ours as in Fig. 3
            pooled = metrics.spl_by_index(run.records)
            ax.plot(
                xs,
                [pooled.get(i, math.nan) for i in xs],
                "-",
                marker=MARKERS[k],
                color=color,
                lw=2.2,
                ms=6,
                label=METHODS[agent],
            )
            if used == "range":
                per_scene = np.array(
                    [[metrics.spl_by_index(recs).get(i, math.nan) for i in xs] for recs in run.by_scene().values()],
                    dtype=float,
                )
                with np.errstate(all="ignore"), warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)  # an index no scene has: all-NaN column
                    low, high = np.nanmin(per_scene, 0), np.nanmax(per_scene, 0)
            else:
                ci = metrics.bootstrap_summary(run.records, n_resamples, seed)
                low, high = (np.array([ci[f"SPL({i})"][j] for i in xs], dtype=float) for j in (0, 1))
            ax.fill_between(xs, low, high, color=color, alpha=0.18, lw=0)
        ax.set_title("Fig. 5: SPL with and without updating the CRSG")
        ax.set_xlabel("object number")
        ax.set_ylabel("SPL")
        ax.set_xticks(xs)
        ax.set_ylim(-0.02, 1.05)
        ax.legend(loc="upper left")
        what = (
            f"min-max of the per-scene SPL(i) over {len(scenes)} scenes"
            if used == "range"
            else "95 % bootstrap interval over sequences"
        )
        ax.text(1.0, -0.16, f"shaded: {what}", transform=ax.transAxes, ha="right", va="top", fontsize=8, color="#666")
        fig.tight_layout()
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=160)
        plt.close(fig)
    fallback = " (the run has one scene, so no range over scenes)" if used != band else ""
    return (
        f"Fig. 5: SPL(i) of Ours and Ours-w/o-update, pooled over all scenes of the run; shaded: {what}"
        f"{fallback}. The paper shades the range of values; it prints no numbers for this figure."
    )


# ---------------------------------------------------------------- all of it


@dataclass
class PaperOutputs:
    files: dict[str, Path] = field(default_factory=dict)  # FILES key -> written file
    skipped: dict[str, str] = field(default_factory=dict)  # FILES key -> why not
    sections: list[str] = field(default_factory=list)  # HTML fragments, images relative to page_dir


def write_paper_outputs(
    runs: Sequence[AgentRun],
    out_dir: Path,
    page_dir: Path | None = None,
    scenes: Sequence[str] | None = None,
    band: str = "range",
) -> PaperOutputs:
    """Every table (CSV) and figure (PNG) whose agents the run has, into ``out_dir``; the HTML fragments
    reference the images relative to ``page_dir`` (default ``out_dir``)."""
    out_dir = Path(out_dir)
    page_dir = Path(page_dir) if page_dir is not None else out_dir
    res = PaperOutputs()  # each writer makes out_dir: nothing to show, no directory
    paths = {k: out_dir / f for k, f in FILES.items()}

    def rel(p: Path) -> str:
        return _esc(os.path.relpath(Path(p).resolve(), page_dir.resolve()))

    def csv_link(key: str) -> str:
        return f"<p class=meta>CSV: <a href='{rel(paths[key])}'>{_esc(FILES[key])}</a></p>"

    def missing(labels: Sequence[str]) -> str:
        return "no finished episodes of " + ", ".join(labels)

    rows = table_ii(runs)
    if rows:
        res.files["table_ii"] = write_csv(rows, paths["table_ii"])
        res.sections.append(
            f"<h3>Table II</h3><p class=caption>{_esc(TABLE_II_CAPTION)}</p>{table_ii_html(rows)}{csv_link('table_ii')}"
        )
    else:
        res.skipped["table_ii"] = missing(TABLE_II_AGENTS)
    if fig3(runs, paths["fig3"]):
        res.files["fig3"] = paths["fig3"]
        res.sections.append(
            f"<h3>Fig. 3</h3><p class=caption>{_esc(FIG3_CAPTION)}</p><div class=plots>"
            f"<img alt='paper Fig. 3' src='{rel(paths['fig3'])}' style='width:100%;max-width:1100px'>"
            f"</div>"
        )
    else:
        res.skipped["fig3"] = missing(TABLE_II_AGENTS)
    rows = table_iii(runs, scenes)
    if rows:
        res.files["table_iii"] = write_csv(rows, paths["table_iii"])
        res.sections.append(
            f"<h3>Table III</h3><p class=caption>{_esc(table_iii_caption(scenes))}</p>"
            f"{table_iii_html(rows)}{csv_link('table_iii')}"
        )
    else:
        res.skipped["table_iii"] = missing(TABLE_III_AGENTS[:-1]) + (f" on {', '.join(scenes)}" if scenes else "")
    rows = table_iv(runs)
    if rows:
        res.files["table_iv"] = write_csv(rows, paths["table_iv"])
        res.sections.append(
            f"<h3>Table IV</h3><p class=caption>{_esc(TABLE_IV_CAPTION)}</p>{table_iv_html(rows)}{csv_link('table_iv')}"
        )
    else:
        res.skipped["table_iv"] = missing(TABLE_IV_AGENTS[:-1])
    caption = fig5(runs, paths["fig5"], band)
    if caption:
        res.files["fig5"] = paths["fig5"]
        res.sections.append(
            f"<h3>Fig. 5</h3><p class=caption>{_esc(caption)}</p><div class=plots>"
            f"<img alt='paper Fig. 5' src='{rel(paths['fig5'])}'></div>"
        )
    else:
        res.skipped["fig5"] = missing(FIG5_AGENTS[1:])
    return res


def section_html(res: PaperOutputs) -> str:
    """The report's "Paper tables" section ('' when the run has none of the paper's agents)."""
    if not res.sections:
        return ""
    skipped = "".join(f"<li>{_esc(k)}: {_esc(v)}</li>" for k, v in res.skipped.items())
    note = f"<p class=meta>Not shown:</p><ul class=meta>{skipped}</ul>" if skipped else ""
    return (
        f"<h2>Paper tables</h2><p class=meta>The paper's result tables and figures computed from this run; the "
        f"paper's numbers in brackets where it prints them. Methods: "
        f"{_esc(', '.join(f'{k} = {v}' for k, v in METHODS.items()))}.</p>{''.join(res.sections)}{note}"
    )


def write_paper_tables(
    runs: Sequence[AgentRun], out_dir: Path, scenes: Sequence[str] | None = None, band: str = "range", title: str = ""
) -> PaperOutputs:
    """All outputs plus a standalone ``paper_tables.html`` (when there is anything to show)."""
    res = write_paper_outputs(runs, out_dir, out_dir, scenes, band)
    body = section_html(res)
    if body:
        from .report import CSS as REPORT_CSS

        page = (
            f"<!doctype html><html lang=en><head><meta charset=utf-8><title>openin-bench paper tables"
            f"{': ' + _esc(title) if title else ''}</title><style>{REPORT_CSS}{CSS}</style></head><body>"
            f"<h1>openin-bench: the paper's tables{': ' + _esc(title) if title else ''}</h1>{body}</body></html>"
        )
        path = Path(out_dir) / FILES["html"]
        path.write_text(page)
        res.files["html"] = path
    return res
