"""``make_language_model(config)``: a validated backend config (offline, openai, replay) -> a model.

Unknown keys and bad values are rejected with one line naming the field. The cache file
defaults to $XDG_CACHE_HOME/openin-bench/llm-replies.sqlite (~/.cache when unset).
``check_config`` finds, before a run, what would fail its first question: a cache path that is
a directory or not SQLite, a replay cache that is missing, an unset ``api_key_env`` variable.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from openin_bench.fsutil import sqlite_file_problem
from openin_bench.llm.cache import ReplyCache, ReplyCacheError
from openin_bench.llm.protocol import LanguageModel
from openin_bench.validation import first_error


def default_cache_path() -> str:
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return str(Path(base) / "openin-bench" / "llm-replies.sqlite")


class _Config(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class OfflineConfig(_Config):
    backend: Literal["offline"] = "offline"


class _ChatConfig(_Config):
    """What goes into a cache key besides the messages: replay must match the recording here."""

    model: str = Field(min_length=1)
    cache: str = Field(default_factory=default_cache_path)
    json_mode: bool = True
    max_tokens: int | None = Field(default=512, gt=0)


class OpenAIConfig(_ChatConfig):
    backend: Literal["openai"]
    base_url: str = "https://api.openai.com/v1"
    api_key_env: str | None = "OPENAI_API_KEY"  # the variable's name (null: a server without keys); never the key
    timeout_s: float = Field(default=60.0, gt=0)
    max_attempts: int = Field(default=5, ge=1)
    backoff_s: float = Field(default=1.0, ge=0)
    max_backoff_s: float = Field(default=30.0, ge=0)


class ReplayConfig(_ChatConfig):
    backend: Literal["replay"]


LLMConfig = Annotated[Union[OfflineConfig, OpenAIConfig, ReplayConfig], Field(discriminator="backend")]
_ADAPTER = TypeAdapter(LLMConfig)


class LLMConfigError(ValueError):
    """An invalid language-model config; the message is one line."""


def parse_config(config: dict | None) -> OfflineConfig | OpenAIConfig | ReplayConfig:
    """The validated config; ``None`` or no ``backend`` means offline."""
    if config is not None and not isinstance(config, Mapping):
        raise LLMConfigError(f"llm config: expected a mapping, got {type(config).__name__}")
    data = {"backend": "offline", **(config or {})}
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as error:
        # the first location part is the union tag (the backend), named at the end instead
        raise LLMConfigError(f"llm config: {first_error(error, skip=1)} (backend {data['backend']!r})") from None


def check_config(config: dict | None) -> None:
    """``LLMConfigError`` (one line) for a config whose model would fail at its first question."""
    cfg = parse_config(config)
    if isinstance(cfg, OfflineConfig):
        return
    if isinstance(cfg, ReplayConfig):
        _cache(cfg.cache, create=False)  # a check only: creates and reads nothing
        return
    problem = sqlite_file_problem(Path(cfg.cache).expanduser())
    if problem is not None:
        raise LLMConfigError(f"llm config: cache: {problem}")
    if cfg.api_key_env and not os.environ.get(cfg.api_key_env):
        raise LLMConfigError(
            f"llm config: api_key_env: ${cfg.api_key_env} is not set (set it, or api_key_env: "
            f"null for a server that needs no key)"
        )


def make_language_model(config: dict | None = None) -> LanguageModel:
    """The language model a config describes (default: the offline Housekeep + SBERT model)."""
    cfg = parse_config(config)
    if isinstance(cfg, OfflineConfig):
        from openin_bench.llm.offline import OfflineModel  # loads SBERT: only when asked for

        return OfflineModel()
    chat = dict(model=cfg.model, json_mode=cfg.json_mode, max_tokens=cfg.max_tokens)
    if isinstance(cfg, ReplayConfig):
        from openin_bench.llm.replay import ReplayModel

        return ReplayModel(cache=_cache(cfg.cache, create=False), **chat)
    from openin_bench.llm.openai_backend import OpenAIModel

    return OpenAIModel(
        cache=_cache(cfg.cache),
        base_url=cfg.base_url,
        api_key_env=cfg.api_key_env,
        timeout_s=cfg.timeout_s,
        max_attempts=cfg.max_attempts,
        backoff_s=cfg.backoff_s,
        max_backoff_s=cfg.max_backoff_s,
        **chat,
    )


def _cache(path: str, create: bool = True) -> ReplyCache:
    try:
        return ReplyCache(path, create=create)
    except (FileNotFoundError, ReplyCacheError) as error:
        raise LLMConfigError(f"llm config: cache: {error}") from None
