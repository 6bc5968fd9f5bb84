"""The ``openin-bench`` command line: one typer app, one module per command group.

Groups (``scenes``, ``episodes``, ``run``, ``bench``, ``query``, ``crsg``) are named sub-apps;
the top-level commands (``leaderboard``, ``compare``, ``plot``, ``paper-tables``, ``report``,
``agents``, ``main``) come from sub-apps added without a name. Errors a user can cause end as
one line, exit 2 (``errors.user_errors``).
"""

from __future__ import annotations

import typer

from . import agents, bench, crsg, episodes, main, query, results, run, scenes

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="OpenIN benchmark harness.")
for _top in (results, agents, main):
    app.add_typer(_top.app)
for _name, _group in (("scenes", scenes), ("episodes", episodes), ("run", run), ("bench", bench),
                      ("query", query), ("crsg", crsg)):
    app.add_typer(_group.app, name=_name)
