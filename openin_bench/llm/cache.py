"""SQLite store of language-model replies, keyed by sha256 of (model, messages, params).

One table; WAL journal and a busy timeout so several worker processes can read and write
the same file. Only the reply text is stored next to the key (plus model and method for
inspection): no request headers, so no API key, ever reaches the file. Every write is one
SQLite transaction (a row is there whole or not at all); a stored reply that no longer parses
is asked again and replaced by the ``openai`` backend (``chat.ChatModel._damaged``). A path
that is a directory or a file that is not SQLite is refused in one line, never overwritten.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

from openin_bench.fsutil import sqlite_connect, sqlite_create, sqlite_file_problem


class ReplyCacheError(ValueError):
    """A reply-cache path that cannot hold the cache; one line."""


def cache_key(model: str, messages: list[dict], params: dict) -> str:
    """Hex sha256 of the canonical JSON of the request's content."""
    blob = json.dumps(
        {"model": model, "messages": messages, "params": params},
        sort_keys=True,
        separators=(",", ":"),
        ensure_ascii=False,
    )
    return hashlib.sha256(blob.encode()).hexdigest()


class ReplyCache:
    """Replies by key in one SQLite file; ``create=False`` refuses a missing file (replay)."""

    def __init__(self, path: str | Path, create: bool = True) -> None:
        self.path = Path(path).expanduser()
        problem = sqlite_file_problem(self.path)
        if problem is not None:
            raise ReplyCacheError(problem)
        if not create:
            if not self.path.is_file():
                raise FileNotFoundError(f"LLM reply cache not found: {self.path}")
            return
        sqlite_create(
            self.path,
            "CREATE TABLE IF NOT EXISTS replies (key TEXT PRIMARY KEY, model TEXT NOT NULL, "
            "method TEXT NOT NULL, reply TEXT NOT NULL, created REAL NOT NULL)",
        )

    def _connect(self):
        return sqlite_connect(self.path)

    def get(self, key: str) -> str | None:
        with self._connect() as con:
            row = con.execute("SELECT reply FROM replies WHERE key = ?", (key,)).fetchone()
        return None if row is None else row[0]

    def put(self, key: str, model: str, method: str, reply: str) -> None:
        with self._connect() as con:
            con.execute(
                "INSERT OR REPLACE INTO replies VALUES (?, ?, ?, ?, ?)", (key, model, method, reply, time.time())
            )

    def __len__(self) -> int:
        with self._connect() as con:
            return con.execute("SELECT COUNT(*) FROM replies").fetchone()[0]
