"""``openin-bench episodes ...``: materialise a suite's episodes."""

from __future__ import annotations

import typer

from .errors import user_errors

app = typer.Typer(no_args_is_help=True, help="Materialise a suite's episodes.")


@app.command("generate")
@user_errors
def episodes_generate(suite: str):
    """Materialise tasks/<suite>.json.gz deterministically."""
    from ..env.episodes import generate_episodes, save_episodes
    from ..env.suite import load_suite

    config = load_suite(suite)
    episodes = generate_episodes(config)
    path = save_episodes(config, episodes)
    goals = sum(len(e.goals) for e in episodes)
    typer.echo(f"{path}: {len(episodes)} episodes, {goals} goals")
