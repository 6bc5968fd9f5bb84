"""``openin-bench agents``: the registered agents and the baselines that ``--agents all`` runs."""

from __future__ import annotations

import typer

from .errors import user_errors

app = typer.Typer()  # added without a name: its command is top-level


@app.command("agents")
@user_errors
def agents_cmd():
    """Registered agents, one line each, and the baseline configs that `--agents all` runs."""
    from ..agents.registry import baseline_configs, registered

    for name, summary in registered().items():
        typer.echo(f"{name:<24} {summary}")
    typer.echo(f"baselines (--agents all): {', '.join(baseline_configs())}")
