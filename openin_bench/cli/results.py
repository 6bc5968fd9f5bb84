"""Top-level commands on a run directory: ``leaderboard``, ``compare``, ``plot``, ``paper-tables``, ``report``."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from .errors import user_errors

RESULTS = Path("results")

app = typer.Typer()  # added without a name: its commands are top-level


def _ci(row: dict, metric: str) -> str:
    value, lo, hi = row[metric], row[f"{metric}_lo"], row[f"{metric}_hi"]
    if math.isnan(value):
        return "-"
    return f"{value:.3f}" if math.isnan(lo) else f"{value:.3f} [{lo:.2f}, {hi:.2f}]"


def print_leaderboard(rows: list[dict], by_scene: bool = False) -> None:
    """The leaderboard as a terminal table: SR, SPL and the deepest Tasks_SR with their intervals."""
    from rich.console import Console
    from rich.table import Table

    from ..runner.leaderboard import INDICES

    last = max((i for i in INDICES if any(not math.isnan(r[f"Tasks_SR({i})"]) for r in rows)), default=1)
    tasks = f"Tasks_SR({last})"
    table = Table(*(["scene"] if by_scene else []), "agent", "privileged", "episodes", "SR", "SPL", tasks, "errors")
    for r in rows:
        table.add_row(
            *([r["scene"]] if by_scene else []),
            r["agent"],
            "yes" if r["privileged"] else "",
            str(r["episodes"]),
            _ci(r, "SR"),
            _ci(r, "SPL"),
            _ci(r, tasks),
            str(r["errors"]),
        )
    Console().print(table)
    for part in sorted({r["subset"] for r in rows} - {""}):
        Console().print(f"note: these rows are a subset of the suite ({part}), not the whole suite")


@app.command("leaderboard")
@user_errors
def leaderboard_cmd(
    run_dir: Path = typer.Argument(..., help="run directory"),
    out: Path = typer.Option(None, help="CSV to write (default RUN_DIR/leaderboard.csv)"),
    by: str = typer.Option(None, help="scene: one row per agent and scene"),
):
    """Leaderboard CSV of a run (fixed columns, 95 % bootstrap intervals), by default beside its results:
    the committed ``results/leaderboard.csv`` is written only when named (``--out``) or by ``main``."""
    from ..fsutil import out_file
    from ..results import load
    from ..runner.leaderboard import leaderboard_rows, write_csv
    from ..runner.store import ResultsError

    if by not in (None, "scene"):
        raise ResultsError(f"--by {by}: only 'scene' is supported")
    rows = leaderboard_rows(load(run_dir), by_scene=by == "scene")  # first: a missing run creates nothing
    out = out_file(out or run_dir / "leaderboard.csv")
    write_csv(rows, out)
    print_leaderboard(rows, by_scene=by == "scene")
    typer.echo(str(out))


@app.command("compare")
@user_errors
def compare_cmd(
    new: Path = typer.Argument(..., help="new run directory"),
    against: Path = typer.Option(..., help="old run directory or leaderboard CSV"),
    tol: float = typer.Option(0.0, min=0.0, help="allowed drop of a rate before it counts"),
    metrics: str = typer.Option(None, help="comma list of rates to check (default: all)"),
):
    """Per agent and metric: old, new, delta, separated intervals; exit 1 on a regression or when the new
    run lacks results, agents or episodes of the old side, or ran another suite version."""
    from rich.console import Console
    from rich.table import Table

    from ..runner.compare import compare, load_rows
    from ..runner.leaderboard import RATES

    chosen = tuple(m.strip() for m in metrics.split(",")) if metrics else RATES
    result = compare(load_rows(new), load_rows(against), tol, chosen)
    table = Table("agent", "metric", "old", "new", "delta", "intervals separate", "")
    for d in result.deltas:
        table.add_row(
            d.agent,
            d.metric,
            f"{d.old:.3f}",
            f"{d.new:.3f}",
            f"{d.delta:+.3f}",
            "yes" if d.separated else "",
            "[red]REGRESSED[/red]" if d.regressed else "",
        )
    console = Console()
    console.print(table)
    for note in result.notes:
        console.print(f"note: {note}")
    if result.only_old:
        console.print(f"only in old: {', '.join(result.only_old)}")
    if result.only_new:
        console.print(f"only in new: {', '.join(result.only_new)}")
    for problem in result.problems:
        console.print(f"[red]not comparable[/red]: {problem}", soft_wrap=True)
    if result.regressed_agents:
        console.print(f"regressed beyond tol {tol}: {', '.join(result.regressed_agents)}")
    if result.failed:
        raise typer.Exit(1)
    console.print(f"no regression beyond tol {tol}")


@app.command("paired")
@user_errors
def paired_cmd(
    run_dir: Path = typer.Argument(..., help="run directory"),
    reference: str = typer.Option(None, help="agent label to compare with (default: the best mean SPL)"),
):
    """Every agent against a reference in the same run: SR and SPL differences with a paired bootstrap over
    sequences (the interval excludes 0: the two agents separate)."""
    from rich.console import Console
    from rich.table import Table

    from ..runner.paired import METRICS, paired_rows
    from ..runner.results import load_run

    rows = paired_rows(load_run(run_dir), reference)
    if not rows:
        typer.echo("fewer than two non-privileged agents: nothing to pair")
        return
    table = Table(f"agent (minus {rows[0]['reference']})", "sequences", *(f"d{m} [95 %]" for m in METRICS))
    for row in rows:
        cells = [
            f"{row[f'd{m}']:+.3f} [{row[f'd{m}_lo']:+.3f}, {row[f'd{m}_hi']:+.3f}]"
            + (" *" if row[f"d{m}_excludes_0"] else "")
            for m in METRICS
        ]
        table.add_row(row["agent"], str(row["sequences"]), *cells)
    Console(width=120).print(table)
    typer.echo("*: the paired interval excludes 0")


@app.command("project")
@user_errors
def project_cmd(
    run_dir: Path = typer.Argument(..., help="run directory (a part of a suite: --shard / --limit)"),
    workers: str = typer.Option("1,8,64", help="comma list of worker counts"),
    against: Path = typer.Option(
        None,
        help="a leaderboard CSV or run directory (e.g. paper-v0's): the widths against its, and the sequences "
        "a third of its widths would take",
    ),
    figure: Path = typer.Option(None, help="PNG of the intervals: --against's, the part's, the projected ones"),
):
    """The whole suite's wall time on each worker count and its interval widths, from a part's measured jobs."""
    from ..fsutil import out_file
    from ..results import load
    from ..runner.compare import load_rows
    from ..runner.leaderboard import leaderboard_rows
    from ..runner.projection import METRICS, project, widths_against
    from ..runner.store import ResultsError

    try:
        counts = tuple(int(w) for w in workers.split(","))
    except ValueError:
        counts = ()
    if not counts or min(counts) < 1:
        raise ResultsError(f"--workers {workers}: need a comma list of positive whole numbers")
    if figure is not None and against is None:
        raise ResultsError("--figure needs --against: the figure draws the run's intervals against its rows")
    reference = load_rows(against) if against is not None else []
    if figure is not None:
        out_file(figure)
    rows = leaderboard_rows(load(run_dir))
    p = project(run_dir, rows, counts)
    typer.echo(f"suite {p['suite']}: {p['episodes']} episodes per agent")
    for a in p["agents"]:
        widths = (
            f"SR {a['SR_width']:.3f}, SPL {a['SPL_width']:.3f} (the whole suite, measured)"
            if a["jobs"] >= p["episodes"]
            else f"SR {a['SR_width']:.3f} -> {a['SR_width_whole']:.3f}, SPL {a['SPL_width']:.3f} -> {a['SPL_width_whole']:.3f}"
        )
        typer.echo(
            f"  {a['agent']}: {a['jobs']} jobs measured, {a['mean_job_s']:.1f} s per job (longest "
            f"{a['longest_job_s']:.0f} s), whole suite {a['suite_job_h']:.2f} job-hours; 95 % interval width {widths}"
        )
        if a["ms_per_step"]:
            typer.echo("    ms per step: " + ", ".join(f"{k} {v:.2f}" for k, v in a["ms_per_step"].items()))
    typer.echo(
        "  wall time (run suite's scheduler on the measured job times; at least): "
        + ", ".join(f"{w} workers {h:.2f} h ({p['bound_h'][w]:.2f})" for w, h in p["wall_h"].items())
    )
    if reference:
        typer.echo(f"against {reference[0]['suite']} (widths here / there; sequences for a third of the width there):")
        for r in widths_against(p, reference):
            typer.echo("  " + r["agent"] + ": " + "; ".join(_against_cell(r, m) for m in METRICS))
    if figure is not None:
        from ..viz.widths import plot_intervals

        typer.echo(str(plot_intervals(p, rows, reference, figure)))


def _against_cell(row: dict, metric: str) -> str:
    ratio, needed = row[f"{metric}_ratio"], row[f"{metric}_sequences"]
    if math.isnan(ratio):
        return f"{metric} - (a width of 0)"
    return f"{metric} {row[f'{metric}_here']:.3f} / {row[f'{metric}_there']:.3f} = {ratio:.2f}, {math.ceil(needed)} sequences"


@app.command("plot")
@user_errors
def plot_cmd(
    run_dir: Path = typer.Argument(..., help="run directory"),
    out: Path = typer.Option(RESULTS, help="directory for the PNGs"),
):
    """SR and SPL per goal index (ranges over scenes) and Tasks_SR bars."""
    from ..fsutil import out_dir
    from ..runner.results import load_run
    from ..viz.plots import save_plots

    runs = load_run(run_dir)
    for path in save_plots(runs, out_dir(out)).values():
        typer.echo(str(path))


@app.command("paper-tables")
@user_errors
def paper_tables_cmd(
    run_dir: Path = typer.Argument(..., help="run directory"),
    out: Path = typer.Option(None, help="directory for the files (default: the run directory)"),
    scene: str = typer.Option(
        None, help="comma list of scene ids for Table III (default: all scenes; the paper used scene_4)"
    ),
    band: str = typer.Option(
        "range", help="Fig. 5 shading: range (min-max over scenes) | bootstrap (95 % interval over sequences)"
    ),
):
    """The paper's Tables II-IV (CSV) and Fig. 3 / 5 (PNG) from a run, plus paper_tables.html."""
    from ..fsutil import out_dir
    from ..runner.results import load_run
    from ..runner.store import ResultsError
    from ..viz.paper import write_paper_tables

    if band not in ("range", "bootstrap"):
        raise ResultsError(f"--band {band}: range or bootstrap")
    runs = load_run(run_dir)
    out = out_dir(out or run_dir)
    scenes = [s.strip() for s in scene.split(",") if s.strip()] if scene else None
    title = f"{runs[0].suite} v{runs[0].suite_version}" if runs else ""
    res = write_paper_tables(runs, out, scenes, band, title)
    for path in res.files.values():
        typer.echo(str(path))
    for key, why in res.skipped.items():
        typer.echo(f"skipped {key}: {why}")


@app.command("report")
@user_errors
def report_cmd(
    run_dir: Path = typer.Argument(..., help="run directory"),
    out: Path = typer.Option(RESULTS / "report.html", help="HTML page to write"),
    max_episodes: int = typer.Option(50, min=0, help="episodes with maps (first by id)"),
    against: Path = typer.Option(
        None,
        help="a leaderboard CSV or run directory the intervals are drawn against (a part run's projected, a whole run's measured)",
    ),
):
    """One static HTML page: leaderboard, plots, per-episode maps with trajectories (and, for a part of a
    suite, the whole suite's projection; with --against, the intervals beside another suite's)."""
    from ..fsutil import out_file
    from ..runner.compare import load_rows
    from ..viz.report import write_report

    reference = load_rows(against) if against is not None else []
    typer.echo(str(write_report(run_dir, out_file(out), max_episodes, reference)))
