"""Backend ``replay``: answers only from a reply cache written by the ``openai`` backend.

For reproducible CI runs of LLM-based agents: no network, and a question the recorded run
did not ask is an error naming the method, never a silent fallback.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from openin_bench.llm.chat import ChatModel
from openin_bench.llm.protocol import CacheMissError, LLMReplyError

T = TypeVar("T")


class ReplayModel(ChatModel):
    """``LanguageModel`` over a read-only use of a ``ReplyCache``; same model and params as the recording."""

    def _miss(self, method: str, messages: list[dict], key: str, parse: Callable[[dict], T]) -> T:
        raise CacheMissError(
            f"replay: no cached reply for {method} (model {self.model}, key {key[:12]}) in {self.cache.path}"
        )

    def _damaged(
        self, method: str, messages: list[dict], key: str, parse: Callable[[dict], T], error: LLMReplyError
    ) -> T:
        raise CacheMissError(
            f"replay: the cached reply for {method} (key {key[:12]}) in {self.cache.path} "
            f"does not parse ({error}); record it again with the openai backend"
        )
