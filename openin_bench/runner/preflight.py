"""Checks before a run starts: inputs that would otherwise fail every job inside the workers.

The survey cache directory (``$OPENIN_CACHE``), the SBERT vector cache's file
(``$OPENIN_SBERT_CACHE``) and each agent's language-model config (its
reply-cache path, a replay cache that is missing, an unset ``api_key_env`` variable). Each
problem is one ``PreflightError`` line, raised before the run directory is touched.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..agents.registry import AgentConfig
from .store import ResultsError


class PreflightError(ResultsError):
    """An input of a run that would fail its jobs; one line (the CLI's user-error exit)."""


def preflight(agents: Sequence[AgentConfig]) -> None:
    from ..env.survey import cache_dir_problem
    from ..llm.factory import LLMConfigError, check_config
    from ..perception.sbert import vector_cache_problem

    for problem in (cache_dir_problem(), vector_cache_problem()):
        if problem is not None:
            raise PreflightError(problem)
    for agent in agents:
        llm = agent.params.get("llm")
        if isinstance(llm, dict):
            try:
                check_config(llm)
            except LLMConfigError as e:
                raise PreflightError(f"agent {agent.label}: {e}") from None
