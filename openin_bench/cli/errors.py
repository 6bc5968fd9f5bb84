"""The CLI's convention for errors a user can cause: one line on stderr, exit code 2; a stopped run:
one line, exit code 130 (Ctrl-C) or 143 (SIGTERM)."""

from __future__ import annotations

import functools
import signal
import warnings

import typer

USER_ERROR_EXIT = 2
INTERRUPTED_EXIT = 130  # 128 + SIGINT, what a shell reports for a command stopped by Ctrl-C
TERMINATED_EXIT = 143  # 128 + SIGTERM: a run stopped by ``kill`` stops as on Ctrl-C, with this code


def user_errors(fn):
    """Turn the harness's user-facing errors into one line on stderr and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        from ..agents.registry import AgentError
        from ..env.suite import SuiteError
        from ..fsutil import OutputError
        from ..runner.store import ResultsError
        from ..scenes.io import SceneFileError

        from ..runner.run import RunInterrupted
        from ..runner.store import ResultsWarning

        try:
            with warnings.catch_warnings():
                warnings.simplefilter("default", ResultsWarning)
                warnings.showwarning = _one_line
                return fn(*args, **kwargs)
        except (SceneFileError, SuiteError, AgentError, ResultsError, OutputError) as e:
            typer.echo(f"error: {e}", err=True)
            raise typer.Exit(USER_ERROR_EXIT) from None
        except RunInterrupted as e:
            terminated = e.signum == signal.SIGTERM
            typer.echo(f"{'terminated' if terminated else 'interrupted'}: {e}", err=True)
            raise typer.Exit(TERMINATED_EXIT if terminated else INTERRUPTED_EXIT) from None
        except KeyboardInterrupt:  # Ctrl-C outside a run's job loop: nothing half-done to report
            typer.echo("interrupted", err=True)
            raise typer.Exit(INTERRUPTED_EXIT) from None

    return wrapper


def _one_line(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as ``warning: <message>`` on stderr (no source location: the message names the file)."""
    typer.echo(f"warning: {message}", err=True)


def print_measures(result: dict) -> None:
    """``key=value`` on one line, floats with three decimals (the ``bench`` commands' output)."""
    typer.echo(" ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in result.items()))
