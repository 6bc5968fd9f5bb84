"""Backend ``openai``: any OpenAI-compatible chat-completions endpoint (OpenAI, vLLM, Ollama, llama.cpp).

Plain HTTP (urllib): POST {base_url}/chat/completions with JSON, temperature 0. Rate limits
(429), server errors (5xx), connection failures and malformed replies are retried with
exponential backoff up to ``max_attempts`` requests; other HTTP errors fail at once. Every
valid reply is cached (``ReplyCache``), so a rerun asks nothing twice. The API key is read
from the environment variable named ``api_key_env`` at each request (``None``: no key, for a
local server), sent only in the Authorization header, and masked in every error message.

Retries are bounded: at most ``max_attempts`` requests (default 5), sleeping
``min(max_backoff_s, backoff_s * 2**(k-1))`` before retry k (1, 2, 4, 8 s by default; a 429's
Retry-After wins), each request waiting at most ``timeout_s`` (60 s) for the reply, so one
question costs at most ``max_attempts * timeout_s`` plus the sleeps. Then the question raises
``LLMRequestError`` or ``LLMReplyError``; in a run that ends the job as an error (its traceback
recorded) and the run goes on with the next job.
"""

from __future__ import annotations

import json
import os
import time
import urllib.error
import urllib.request
from collections.abc import Callable
from http.client import HTTPException
from typing import TypeVar

from openin_bench.llm.cache import ReplyCache
from openin_bench.llm.chat import ChatModel, reply_object
from openin_bench.llm.protocol import LLMReplyError, LLMRequestError

T = TypeVar("T")
RETRY_STATUS = frozenset({408, 409, 429}) | frozenset(range(500, 600))


class _Transient(Exception):
    """A failure worth retrying; ``retry_after`` is the server's hint in seconds, if any."""

    def __init__(self, reason: str, retry_after: float | None = None) -> None:
        super().__init__(reason)
        self.retry_after = retry_after


class OpenAIModel(ChatModel):
    """``LanguageModel`` answered by a chat-completions endpoint, through the reply cache."""

    def __init__(
        self,
        model: str,
        cache: ReplyCache,
        base_url: str = "https://api.openai.com/v1",
        api_key_env: str | None = "OPENAI_API_KEY",
        timeout_s: float = 60.0,
        max_attempts: int = 5,
        backoff_s: float = 1.0,
        max_backoff_s: float = 30.0,
        json_mode: bool = True,
        max_tokens: int | None = 512,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        super().__init__(model, cache, json_mode, max_tokens)
        self.url = base_url.rstrip("/") + "/chat/completions"
        self.api_key_env = api_key_env
        self.timeout_s = timeout_s
        self.max_attempts = max_attempts
        self.backoff_s, self.max_backoff_s = backoff_s, max_backoff_s
        self.sleep = sleep

    def _miss(self, method: str, messages: list[dict], key: str, parse: Callable[[dict], T]) -> T:
        body = json.dumps({"model": self.model, "messages": messages, **self.params}).encode()
        failure: Exception | None = None
        for attempt in range(self.max_attempts):
            if attempt:
                hint = getattr(failure, "retry_after", None)
                self.sleep(min(self.max_backoff_s, hint if hint is not None else self.backoff_s * 2 ** (attempt - 1)))
            try:
                content = self._post(body)
                value = parse(reply_object(method, content))
            except (_Transient, LLMReplyError) as error:
                failure = error
                continue
            self.cache.put(key, self.model, method, content)
            return value
        if isinstance(failure, LLMReplyError):
            raise LLMReplyError(f"{failure} (after {self.max_attempts} attempts)")
        raise LLMRequestError(f"{method}: POST {self.url} failed {self.max_attempts} times; last: {failure}")

    def _post(self, body: bytes) -> str:
        """One request; the reply's message content. _Transient for retryable failures."""
        headers = {"Content-Type": "application/json"}
        api_key = self._key()
        if api_key:
            headers["Authorization"] = f"Bearer {api_key}"
        request = urllib.request.Request(self.url, data=body, headers=headers, method="POST")
        try:
            with urllib.request.urlopen(request, timeout=self.timeout_s) as response:
                payload = response.read()
        except urllib.error.HTTPError as error:
            detail = self._mask(error.read(300).decode("utf-8", "replace").replace("\n", " "))
            reason = f"HTTP {error.code} {error.reason}: {detail}"
            if error.code in RETRY_STATUS:
                raise _Transient(reason, _seconds(error.headers.get("Retry-After"))) from None
            hint = f"; is ${self.api_key_env} set and valid?" if error.code in (401, 403) and self.api_key_env else ""
            raise LLMRequestError(f"POST {self.url}: {reason}{hint}") from None
        except (urllib.error.URLError, HTTPException, OSError) as error:
            raise _Transient(self._mask(f"{type(error).__name__}: {error}")) from None
        try:
            content = json.loads(payload)["choices"][0]["message"]["content"]
        except (ValueError, KeyError, IndexError, TypeError):
            raise LLMReplyError(
                f"POST {self.url}: not a chat-completions response: {self._mask(repr(payload[:120]))}"
            ) from None
        if not isinstance(content, str):
            raise LLMReplyError(f"POST {self.url}: message content is {content!r}, not text")
        return content

    def _key(self) -> str | None:
        return os.environ.get(self.api_key_env) if self.api_key_env else None

    def _mask(self, text: str) -> str:
        api_key = self._key()
        return text.replace(api_key, "***") if api_key else text


def _seconds(value: str | None) -> float | None:
    try:
        return max(0.0, float(value)) if value is not None else None
    except ValueError:
        return None
