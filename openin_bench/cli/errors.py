"""The CLI's convention for errors a user can cause: one line on stderr, exit code 2."""

from __future__ import annotations

import functools

import typer

USER_ERROR_EXIT = 2


def user_errors(fn):
    """Turn the harness's user-facing errors into one line on stderr and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        from ..agents.registry import AgentError
        from ..env.suite import SuiteError
        from ..runner.store import ResultsError
        from ..scenes.io import SceneFileError

        try:
            return fn(*args, **kwargs)
        except (SceneFileError, SuiteError, AgentError, ResultsError) as e:
            typer.echo(f"error: {e}", err=True)
            raise typer.Exit(USER_ERROR_EXIT) from None

    return wrapper


def print_measures(result: dict) -> None:
    """``key=value`` on one line, floats with three decimals (the ``bench`` commands' output)."""
    typer.echo(" ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in result.items()))
