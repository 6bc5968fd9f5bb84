"""The results store of a run: ``DIR/episodes.jsonl`` (append-only) and ``DIR/config.json``.

One process writes (under an exclusive lock), one JSON line per finished job, each line one
``write`` followed by fsync. A run killed mid-write leaves at most one unterminated last line:
readers ignore it and the next writer cuts it off. The final view holds each job id once: its
first successful line, else its last error.
"""

from __future__ import annotations

import fcntl
import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..fsutil import write_atomic

EPISODES = "episodes.jsonl"
CONFIG = "config.json"


class ResultsError(ValueError):
    """A results directory that cannot be used; one line."""


class Writer:
    def __init__(self, fd: int):
        self.fd = fd

    def append(self, line: dict) -> None:
        data = (json.dumps(line, separators=(",", ":"), default=_plain) + "\n").encode()
        view = memoryview(data)
        while view:
            view = view[os.write(self.fd, view):]
        os.fsync(self.fd)


class ResultStore:
    def __init__(self, directory: Path):
        self.dir = Path(directory)
        self.path = self.dir / EPISODES
        self.config_path = self.dir / CONFIG

    def lines(self) -> list[dict]:
        """Every complete, parseable line in file order."""
        if not self.path.exists():
            return []
        out = []
        for raw in self.path.read_bytes().split(b"\n")[:-1]:
            try:
                out.append(json.loads(raw))
            except ValueError:
                continue
        return out

    def view(self) -> dict[str, dict]:
        """job id -> its first "ok" line, else its last "error" line."""
        final: dict[str, dict] = {}
        for line in self.lines():
            held = final.get(line["job_id"])
            if held is None or held["status"] != "ok":
                final[line["job_id"]] = line
        return final

    def finished(self) -> set[str]:
        return {jid for jid, line in self.view().items() if line["status"] == "ok"}

    def read_config(self) -> dict | None:
        return json.loads(self.config_path.read_text()) if self.config_path.exists() else None

    def write_config(self, config: dict) -> None:
        write_atomic(self.config_path, json.dumps(config, indent=2, sort_keys=True) + "\n")

    @contextmanager
    def writer(self) -> Iterator[Writer]:
        """Exclusive appender; cuts a torn last line first."""
        self.dir.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ResultsError(f"{self.dir}: another run is writing here") from None
            _cut_torn_tail(fd)
            yield Writer(fd)
        finally:
            os.close(fd)


def _plain(value):
    """numpy scalars (``np.float64``, ``np.bool_``) as Python numbers."""
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _cut_torn_tail(fd: int) -> None:
    size = os.fstat(fd).st_size
    if size == 0:
        return
    data = os.pread(fd, size, 0)
    if data.endswith(b"\n"):
        return
    os.ftruncate(fd, data.rfind(b"\n") + 1)
    os.fsync(fd)
