"""``openin-bench main``: the main job (a suite with every baseline, then every output), ending on the
leaderboard table."""

from __future__ import annotations

from pathlib import Path

import typer

from .errors import user_errors
from .results import RESULTS, print_leaderboard

app = typer.Typer()  # added without a name: its command is top-level


@app.command("main")
@user_errors
def main_job(
    suite: str = "smoke-v0",
    workers: int = typer.Option(2, min=1),
    results: Path = typer.Option(RESULTS, help="where the leaderboard, plots and report go"),
):
    """The main job: a suite with every baseline, then leaderboard, plots, the paper's tables and report."""
    from ..agents.registry import resolve_agents
    from ..fsutil import out_dir
    from ..runner.leaderboard import leaderboard_rows, write_csv
    from ..runner.results import goal_frame, load_run
    from ..runner.run import run_suite
    from ..viz.paper import write_paper_tables
    from ..viz.plots import save_plots
    from ..viz.report import write_report

    out_dir(results)
    run_dir = results / "runs" / suite
    summary = run_suite(suite, resolve_agents("all"), run_dir, workers=workers)
    runs = load_run(run_dir)
    rows = leaderboard_rows(goal_frame(runs))
    write_csv(rows, results / "leaderboard.csv")
    save_plots(runs, results)
    write_paper_tables(runs, results / "paper" / suite, title=f"{suite}")
    report = write_report(run_dir, results / "report.html")
    typer.echo(
        f"{run_dir}: {summary.total} jobs ({summary.failed} failed); {results / 'leaderboard.csv'}, plots, {report}"
    )
    print_leaderboard(rows)
    if summary.failed:
        raise typer.Exit(1)
