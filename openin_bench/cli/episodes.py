"""``openin-bench episodes ...``: materialise a suite's episodes."""

from __future__ import annotations

import typer

from .errors import user_errors

app = typer.Typer(no_args_is_help=True, help="Materialise a suite's episodes.")


@app.command("generate")
@user_errors
def episodes_generate(suite: str):
    """Materialise tasks/<suite>.json.gz deterministically (a suite of generated homes: into the cache)."""
    from ..env.episodes import describe, generate_suite, save_episodes
    from ..env.suite import load_suite

    config = load_suite(suite)
    made = generate_suite(config)
    path = save_episodes(config, made.episodes, skipped=made.skipped)
    typer.echo(f"{path}: {describe(made)}")
