"""The ``openin-bench`` command line: one typer app, one module per command group.

Groups (``scenes``, ``episodes``, ``run``, ``bench``, ``query``, ``crsg``) are named sub-apps;
the top-level commands (``leaderboard``, ``compare``, ``plot``, ``paper-tables``, ``report``,
``agents``, ``main``) come from sub-apps added without a name. Errors a user can cause end as
one line, exit 2 (``errors.user_errors``). The root options add the user's own suites, scenes and
agent configs (``data_dirs``).
"""

from __future__ import annotations

from pathlib import Path

import typer

from . import agents, bench, crsg, episodes, main, query, results, run, scenes

app = typer.Typer(
    add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, help="OpenIN benchmark harness."
)
for _top in (results, agents, main):
    app.add_typer(_top.app)
for _name, _group in (
    ("scenes", scenes),
    ("episodes", episodes),
    ("run", run),
    ("bench", bench),
    ("query", query),
    ("crsg", crsg),
):
    app.add_typer(_group.app, name=_name)


@app.callback()
def data_dirs(
    suites_dir: Path = typer.Option(None, help="more suites (<name>.yaml), searched first; also $OPENIN_SUITES_DIR"),
    scenes_dir: Path = typer.Option(None, help="more scenes (<id>.json), searched first; also $OPENIN_SCENES_DIR"),
    baselines_dir: Path = typer.Option(
        None, help="more agent configs (<label>.yaml), searched first; also $OPENIN_BASELINES_DIR"
    ),
):
    """The user's own suites, scenes and agent configs, for every command (``openin_bench.datadirs``)."""
    from ..datadirs import add_user_dir

    for kind, directory in (("suites", suites_dir), ("scenes", scenes_dir), ("baselines", baselines_dir)):
        if directory is not None:
            if not directory.is_dir():
                typer.echo(f"error: --{kind}-dir {directory}: not a directory", err=True)
                raise typer.Exit(2)
            add_user_dir(kind, directory)
