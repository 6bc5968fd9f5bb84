"""The results store of a run: ``DIR/episodes.jsonl`` (append-only) and ``DIR/config.json``.

One process writes (under an exclusive lock), one JSON line per finished job, each line one
``write`` followed by fsync. A run killed mid-write leaves at most one unterminated last line:
readers set it aside and the next writer cuts it off. The final view holds each job id once: its
first successful line, else its last error. Damage (a line that is not JSON or not a record, a
torn last line, a config.json that is not a run config) is reported as a ``ResultsWarning``
naming the file and line, and set aside: readers and resume go on without it.
"""

from __future__ import annotations

import fcntl
import json
import os
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..fsutil import write_atomic

EPISODES = "episodes.jsonl"
CONFIG = "config.json"
DAMAGED = ".damaged"  # a damaged config.json is moved to config.json.damaged before a new one is written
REQUIRED = (
    "job_id",
    "status",
    "episode_id",
    "scene_id",
    "agent_label",
    "agent_hash",
    "suite",
    "suite_version",
    "package_version",
    "git_sha",
)


class ResultsError(ValueError):
    """A results directory that cannot be used; one line."""


class ResultsWarning(UserWarning):
    """Damage in a results directory that was set aside; one line naming the file (and line)."""


class Writer:
    def __init__(self, fd: int):
        self.fd = fd

    def append(self, line: dict) -> None:
        data = (json.dumps(line, separators=(",", ":"), default=_plain) + "\n").encode()
        view = memoryview(data)
        while view:
            view = view[os.write(self.fd, view) :]
        os.fsync(self.fd)


class ResultStore:
    def __init__(self, directory: Path):
        self.dir = Path(directory)
        self.path = self.dir / EPISODES
        self.config_path = self.dir / CONFIG

    def lines(self) -> list[dict]:
        """Every complete line that is a record, in file order; the others are reported and set aside."""
        if not self.path.exists():
            return []
        *complete, tail = self.path.read_bytes().split(b"\n")
        out = []
        for number, raw in enumerate(complete, 1):
            try:
                line = json.loads(raw)
            except ValueError:
                line, problem = None, "not JSON"
            else:
                problem = _problem(line)
            if problem:
                _warn(f"{self.path}: line {number}: {problem}; set aside")
            else:
                out.append(line)
        if tail:
            _warn(
                f"{self.path}: line {len(complete) + 1}: incomplete (a run killed mid-write, or writing now); set aside"
            )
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
        """The run's config.json; None when there is none, or (reported) when it is not a run config."""
        if not self.config_path.exists():
            return None
        try:
            config = json.loads(self.config_path.read_text())
        except ValueError as e:
            where = f"line {e.lineno}: " if isinstance(e, json.JSONDecodeError) else ""
            _warn(f"{self.config_path}: {where}not valid JSON ({getattr(e, 'msg', e)}); set aside")
            return None
        suite = config.get("suite") if isinstance(config, dict) else None
        if not (isinstance(suite, dict) and {"name", "version"} <= set(suite) and "seed" in config):
            _warn(f"{self.config_path}: not a run config (no suite name, version and seed); set aside")
            return None
        return config

    def write_config(self, config: dict) -> None:
        """Write config.json atomically; a damaged one is kept as config.json.damaged."""
        if self.config_path.exists() and self.read_config() is None:
            os.replace(self.config_path, self.config_path.with_name(CONFIG + DAMAGED))
        write_atomic(self.config_path, json.dumps(config, indent=2, sort_keys=True) + "\n")

    @contextmanager
    def writer(self) -> Iterator[Writer]:
        """Exclusive appender; cuts a torn last line first."""
        self.dir.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            self._lock(fd)
            _cut_torn_tail(fd)
            yield Writer(fd)
        finally:
            os.close(fd)

    def set_aside(self) -> Path | None:
        """Rename the directory, untouched, to ``<dir>.old-<n>`` (the first free n) and return that;
        None when there is no directory with files. Refused while a run writes there."""
        if not self.dir.is_dir() or not any(self.dir.iterdir()):
            return None
        fd = os.open(self.path, os.O_RDONLY) if self.path.exists() else None
        try:
            if fd is not None:
                self._lock(fd)
            n = 1
            while (aside := self.dir.with_name(f"{self.dir.name}.old-{n}")).exists():
                n += 1
            os.replace(self.dir, aside)
        finally:
            if fd is not None:
                os.close(fd)
        return aside

    def _lock(self, fd: int) -> None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ResultsError(f"{self.dir}: another run is writing here") from None


def _warn(message: str) -> None:
    warnings.warn(message, ResultsWarning, stacklevel=3)


def _problem(line) -> str | None:
    """Why a parsed line is not a record of this store (None if it is one)."""
    if not isinstance(line, dict):
        return "not a record (not a JSON object)"
    missing = next((k for k in REQUIRED if k not in line), None)
    if missing:
        return f"not a record (no {missing})"
    if line["status"] == "ok" and not isinstance(line.get("record"), dict):
        return "not a record (status ok without a record)"
    if line["status"] not in ("ok", "error"):
        return f"not a record (status {line['status']!r})"
    return None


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
