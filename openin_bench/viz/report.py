"""The HTML report of a run: one static page (leaderboard, breakdowns, plots, the paper's tables where the
run has their agents, per-episode maps with each goal's trajectory) plus its images in ``<name>_files/``."""

from __future__ import annotations

import html
import math
import shutil
from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.patches import Circle

from ..metrics import ERROR
from ..runner.leaderboard import GROUPS, INDICES, leaderboard_rows
from ..runner.paired import METRICS as PAIRED
from ..runner.paired import paired_rows
from ..runner.pictures import PICTURES, saved_pictures
from ..runner.projection import METRICS, project, widths_against
from ..runner.results import AgentRun, goal_frame, load_run
from .paper import CSS as PAPER_CSS
from .paper import section_html, write_paper_outputs
from .plots import save_plots
from .topdown import draw_path, draw_robot, draw_scene, scene_figure
from .widths import plot_intervals

GOAL_COLORS = ("#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4")
MAIN = ("SR", "SPL") + tuple(f"Tasks_SR({i})" for i in INDICES) + ("mean_steps",)
BREAKDOWN = tuple(f"SR[{g}]" for g in GROUPS) + tuple(f"SPL({i})" for i in INDICES)
CSS = """
body{font:14px/1.45 system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:0 auto;max-width:1280px;
     padding:24px;color:#1d1d1f;background:#fafafa}
h1{font-size:24px;margin:0 0 4px} h2{margin-top:36px;border-bottom:2px solid #ddd;padding-bottom:4px}
.meta{color:#666} table{border-collapse:collapse;background:#fff;box-shadow:0 1px 3px #0001;margin:8px 0}
th,td{padding:6px 10px;border-bottom:1px solid #eee;text-align:right;white-space:nowrap}
td.sep{font-weight:bold}
th{background:#f0f0f3;font-weight:600} td:first-child,th:first-child{text-align:left}
.ci{display:block;color:#888;font-size:11px} .priv{color:#a05a00;font-size:11px}
.plots{display:flex;flex-wrap:wrap;gap:12px} .plots img{width:600px;max-width:100%;background:#fff}
.wide{overflow-x:auto}
.episode{background:#fff;padding:12px 16px;margin:16px 0;box-shadow:0 1px 3px #0001}
.maps{display:flex;flex-wrap:wrap;gap:10px} .maps figure{margin:0} .maps img{width:400px;max-width:100%}
.maps figure.state img{width:auto;height:300px;max-width:100%}
figcaption{font-size:12px;color:#444;text-align:center} .ok{color:#1a7f37} .no{color:#c62828}
.swatch{display:inline-block;width:12px;height:12px;border-radius:2px;vertical-align:middle;margin-right:4px}
"""
CHECK_IMAGES = """window.addEventListener('load',function(){var imgs=[].slice.call(document.images);
document.body.dataset.images=imgs.length;
document.body.dataset.brokenImages=imgs.filter(function(i){return !i.complete||i.naturalWidth===0}).length;});"""


def write_report(run_dir: Path, out: Path, max_episodes: int | None = 50, against: list[dict] = ()) -> Path:
    """Write ``out`` (HTML) and its ``<stem>_files/`` images; returns ``out``. A run over a part of its
    suite (or an unfinished run of it, given ``against``) also gets the whole suite's projection, its
    intervals drawn against the leaderboard rows ``against`` (another suite's, e.g. paper-v0's) when
    given; a finished whole run given ``against`` gets its measured interval widths beside those."""
    runs = load_run(run_dir)
    assets = out.parent / f"{out.stem}_files"
    (assets / "maps").mkdir(parents=True, exist_ok=True)
    plots = save_plots(runs, assets)
    rows = leaderboard_rows(goal_frame(runs))
    suite = f"{runs[0].suite} v{runs[0].suite_version}" if runs else "(empty run)"
    if runs and runs[0].subset:
        suite += f" ({runs[0].subset} of its episodes, not the whole suite)"
    shas = sorted({s for r in runs for s in r.git_shas})
    parts = [
        f"<h1>openin-bench report: {html.escape(suite)}</h1>",
        f"<p class=meta>{len(runs)} agent configs, {sum(len(r.records) for r in runs)} episodes run; "
        f"git {html.escape(', '.join(shas))}; run directory {html.escape(str(run_dir))}</p>",
        "<h2>Leaderboard</h2>",
        _table("leaderboard", rows, MAIN),
        "<p class=meta>Values with their 95 % bootstrap interval over sequences. Tasks_SR(i): goals 1..i of a "
        "sequence all succeeded.</p>",
        _paired(runs),
        _suite_scale(run_dir, rows, list(against), assets, out) if runs and (runs[0].subset or against) else "",
        "<h2>By instruction type, modality and goal index</h2>",
        _table("breakdown", rows, BREAKDOWN),
        "<h2>Plots</h2><div class=plots>",
        *(f"<img alt='{m}' src='{_rel(p, out)}'>" for m, p in plots.items()),
        "</div>",
        section_html(write_paper_outputs(runs, assets / "paper", out.parent)),
        _episodes(runs, out, assets / "maps", max_episodes, run_dir),
    ]
    page = (
        f"<!doctype html><html lang=en><head><meta charset=utf-8><title>openin-bench: {html.escape(suite)}"
        f"</title><style>{CSS}{PAPER_CSS}</style></head><body>{''.join(parts)}<script>{CHECK_IMAGES}</script>"
        f"</body></html>"
    )
    out.write_text(page)
    return out


def _paired(runs: list[AgentRun]) -> str:
    """The paired-difference table of every agent against the best by mean SPL (empty with fewer than two)."""
    rows = paired_rows(runs)
    if not rows:
        return ""

    def cell(row: dict, m: str) -> str:
        mark = " class=sep" if row[f"d{m}_excludes_0"] else ""
        return (
            f"<td{mark}>{row[f'd{m}']:+.3f}<span class=ci>{row[f'd{m}_lo']:+.3f} – {row[f'd{m}_hi']:+.3f}</span></td>"
        )

    body = "".join(
        f"<tr><td>{html.escape(r['agent'])}</td><td>{r['sequences']}</td>{''.join(cell(r, m) for m in PAIRED)}</tr>"
        for r in rows
    )
    head = "".join(f"<th>d{m}</th>" for m in PAIRED)
    return (
        f"<h2>Paired differences against {html.escape(rows[0]['reference'])}</h2><div class=wide>"
        f"<table id=paired><thead><tr><th>agent</th><th>sequences</th>{head}</tr></thead><tbody>{body}"
        f"</tbody></table></div><p class=meta>Agent minus reference over the sequences both ran, with a 95 % "
        f"paired bootstrap interval (the same resampled sequences for both); bold where it excludes 0.</p>"
    )


def _suite_scale(run_dir: Path, rows: list[dict], against: list[dict], assets: Path, out: Path) -> str:
    """A part's projection of the whole suite; a whole run's widths beside ``against``'s (if given)."""
    p = project(run_dir, rows)
    if not p["whole"]:
        return _projection(p, rows, against, assets, out)
    return _widths_against(p, rows, against, assets, out) if against else ""


def _projection(p: dict, rows: list[dict], against: list[dict], assets: Path, out: Path) -> str:
    """The whole suite projected from this part (``runner.projection``): wall hours, widths, their figure."""
    figure = plot_intervals(p, rows, against, assets / "projected_intervals.png")
    wall = ", ".join(f"{w} workers: {h:.2f} h (at least {p['bound_h'][w]:.2f})" for w, h in p["wall_h"].items())
    body = "".join(
        f"<tr><td>{html.escape(a['agent'])}</td><td>{a['jobs']}</td><td>{a['mean_job_s']:.1f}</td>"
        f"<td>{a['suite_job_h']:.2f}</td><td>{a['SR_width']:.3f} → {a['SR_width_whole']:.3f}</td>"
        f"<td>{a['SPL_width']:.3f} → {a['SPL_width_whole']:.3f}</td></tr>"
        for a in p["agents"]
    )
    head = "".join(f"<th>{h}</th>" for h in ("agent", "jobs", "s per job", "suite job-hours", "SR width", "SPL width"))
    return (
        f"<h2>The whole suite, projected from this part</h2><p class=meta>{p['episodes']} episodes per agent; "
        f"wall time {html.escape(wall)} (run suite's scheduler simulated on the measured job times). Interval widths: "
        f"this part's, then the whole suite's (times sqrt(part / whole)).</p><div class=wide><table id=projection>"
        f"<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>"
        f"<div class=plots><img alt='projected intervals' src='{_rel(figure, out)}'></div>"
    )


def _widths_against(p: dict, rows: list[dict], against: list[dict], assets: Path, out: Path) -> str:
    """A whole run's interval widths beside another suite's (``against``, e.g. paper-v0's), their ratio and
    the sequences a third of that width would take (``runner.projection.widths_against``), with their figure."""
    figure = plot_intervals(p, rows, against, assets / "intervals_against.png")

    def cells(row: dict, metric: str) -> str:
        ratio, needed = row[f"{metric}_ratio"], row[f"{metric}_sequences"]
        return (
            f"<td>{row[f'{metric}_there']:.3f}</td><td>{row[f'{metric}_here']:.3f}</td>"
            f"<td>{'–' if math.isnan(ratio) else f'{ratio:.2f}'}</td>"
            f"<td>{'–' if math.isnan(needed) else math.ceil(needed)}</td>"
        )

    compared = widths_against(p, against)
    body = "".join(f"<tr><td>{html.escape(r['agent'])}</td>{cells(r, 'SR')}{cells(r, 'SPL')}</tr>" for r in compared)
    suite_ref = html.escape(against[0]["suite"])
    columns = (f"width {suite_ref}", "width here", "ratio", "sequences for 1/3")
    head = "".join(f"<th>{m} {c}</th>" for m in METRICS for c in columns)
    return (
        f"<h2>Intervals against {suite_ref}</h2><p class=meta>Widths of the 95 % bootstrap intervals over "
        f"sequences: {suite_ref}'s, this run's ({p['episodes']} sequences per agent), their ratio, and the "
        f"sequences this suite would need for a third of {suite_ref}'s width (widths shrink as "
        f"1/sqrt(sequences)).</p><div class=wide><table id=widths>"
        f"<thead><tr><th>agent</th>{head}</tr></thead><tbody>{body}</tbody></table></div>"
        f"<div class=plots><img alt='intervals against {suite_ref}' src='{_rel(figure, out)}'></div>"
    )


def _rel(path: Path, out: Path) -> str:
    return html.escape(str(path.relative_to(out.parent)))


def _cell(row: dict, metric: str) -> str:
    value, lo, hi = row[metric], row[f"{metric}_lo"], row[f"{metric}_hi"]
    if math.isnan(value):
        return "<td>–</td>"
    digits = 1 if metric == "mean_steps" else 3
    ci = "" if math.isnan(lo) else f"<span class=ci>{lo:.{digits}f} – {hi:.{digits}f}</span>"
    return f"<td>{value:.{digits}f}{ci}</td>"


def _table(table_id: str, rows: list[dict], metrics: tuple[str, ...]) -> str:
    head = "".join(f"<th>{html.escape(m)}</th>" for m in ("agent", "episodes", "goals", *metrics, "errors"))
    body = []
    for row in rows:
        priv = " <span class=priv>privileged</span>" if row["privileged"] else ""
        cells = "".join(_cell(row, m) for m in metrics)
        body.append(
            f"<tr><td>{html.escape(row['agent'])}{priv}</td><td>{row['episodes']}</td><td>{row['goals']}</td>"
            f"{cells}<td>{row['errors']}</td></tr>"
        )
    return (
        f"<div class=wide><table id={table_id}><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody>"
        f"</table></div>"
    )


def _episodes(
    runs: list[AgentRun], out: Path, maps_dir: Path, max_episodes: int | None, run_dir: Path | None = None
) -> str:
    from ..env.episodes import load_episodes, scene_by_id
    from ..env.suite import load_suite

    if not runs:
        return ""
    episodes = {e.id: e for e in load_episodes(load_suite(runs[0].suite))}
    by_episode: dict[str, dict[str, object]] = {}
    for run in runs:
        for record in run.records:
            by_episode.setdefault(record.episode_id, {})[run.label] = record
    ids = sorted(i for i in by_episode if i in episodes)
    shown = ids if max_episodes is None else ids[:max_episodes]
    parts = [
        f"<h2>Episodes</h2><p class=meta>Maps for {len(shown)} of {len(ids)} episodes. Each goal's trajectory "
        f"in its colour (circle: start, cross: stop); ringed objects are that goal's targets. Beside "
        f"a map, where the run saved them, the agent's own picture of its state at the end of each goal."
        f"</p>"
    ]
    for eid in shown:
        episode, records = episodes[eid], by_episode[eid]
        scene = scene_by_id(episode.scene_id)
        figures = []
        for label, record in records.items():
            path = maps_dir / f"{eid.replace('/', '_')}__{label}.png"
            _save_map(scene, episode, record, path)
            ok = sum(g.success for g in record.goals)
            figures.append(
                f"<figure><img alt='{html.escape(label)}' src='{_rel(path, out)}'><figcaption>"
                f"{html.escape(label)}: {ok}/{len(record.goals)} goals</figcaption></figure>"
            )
            if run_dir is not None:
                figures += _pictures(run_dir, label, eid, out, maps_dir.parent / "pictures")
        parts.append(
            f"<div class=episode id='{html.escape(eid)}'><h3>{html.escape(eid)}</h3>"
            f"{_goal_table(episode, records)}<div class=maps>{''.join(figures)}</div></div>"
        )
    return "".join(parts)


def _pictures(run_dir: Path, label: str, eid: str, out: Path, pictures_dir: Path) -> list[str]:
    """The agent's saved state pictures of an episode (``runner.pictures``), copied beside the page."""
    figures = []
    for index, src in saved_pictures(run_dir, label, eid).items():
        dst = pictures_dir / src.relative_to(Path(run_dir) / PICTURES)
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dst)
        color = GOAL_COLORS[index % len(GOAL_COLORS)]
        figures.append(
            f"<figure class=state><img alt='{html.escape(label)} state after goal {index + 1}' "
            f"src='{_rel(dst, out)}'><figcaption><span class=swatch style='background:{color}'></span>"
            f"{html.escape(label)}: its state at the end of goal {index + 1}</figcaption></figure>"
        )
    return figures


def _goal_table(episode, records: dict) -> str:
    head = "".join(f"<th>{html.escape(label)}</th>" for label in records)
    rows = []
    for goal in episode.goals:
        color = GOAL_COLORS[goal.index % len(GOAL_COLORS)]
        cells = []
        for record in records.values():
            g = next((g for g in record.goals if g.index == goal.index), None)
            if g is None:
                cells.append("<td>–</td>")
            elif g.success:
                cells.append(f"<td class=ok>✓ {g.steps} steps</td>")
            else:
                cells.append(f"<td class=no>✗ {html.escape(g.failure or '')}</td>")
        text = goal.instruction or "(image only)"
        rows.append(
            f"<tr><td><span class=swatch style='background:{color}'></span>{goal.index + 1}</td>"
            f"<td>{goal.kind}</td><td>{goal.modality}</td><td style='text-align:left'>{html.escape(text)}</td>"
            f"{''.join(cells)}</tr>"
        )
    return (
        f"<table><thead><tr><th>goal</th><th>type</th><th>modality</th><th>instruction</th>{head}</tr></thead>"
        f"<tbody>{''.join(rows)}</tbody></table>"
    )


def _save_map(scene, episode, record, path: Path) -> None:
    fig, ax = scene_figure(scene, width_in=4.5)
    draw_scene(ax, scene, objects=episode.objects, labels=False)
    where = {o.id: o.position for o in episode.objects}
    for goal in episode.goals:
        color = GOAL_COLORS[goal.index % len(GOAL_COLORS)]
        for target in goal.target_ids:
            if target in where:
                x, y, _ = where[target]
                ax.add_patch(Circle((x, y), 0.22, fill=False, edgecolor=color, lw=2, zorder=6))
    for g in (g for g in record.goals if g.failure != ERROR):  # an errored job's goals have no path
        points = list(g.trajectory) or [(g.start.x, g.start.y), (g.end.x, g.end.y)]
        draw_path(ax, points, color=GOAL_COLORS[g.index % len(GOAL_COLORS)])
    draw_robot(ax, episode.start.x, episode.start.y, episode.start.yaw)
    fig.savefig(path, dpi=90)
    plt.close(fig)
