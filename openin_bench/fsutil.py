"""Crash-safe file writes, output paths checked before any work starts, and the deterministic gzip
JSON of materialised task files."""

from __future__ import annotations

import gzip
import json
import os
import sqlite3
import tempfile
import zlib
from contextlib import closing
from pathlib import Path


class OutputError(ValueError):
    """An output path that cannot be written; one line naming it."""


def out_dir(path: Path) -> Path:
    """``path`` as a writable directory (created with its parents), or an ``OutputError``."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{path}: is a file, not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError as e:
        raise OutputError(f"{path}: cannot write here ({e.strerror})") from None
    return path


def out_file(path: Path) -> Path:
    """``path`` as a file that can be written (its directory created), or an ``OutputError``."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{path}: is a directory, not a file")
    out_dir(path.parent)
    return path


class DamagedFileError(ValueError):
    """A file that exists but cannot be decoded (truncated, corrupt, not what it claims); one line."""


def write_atomic(path: Path, text: str | bytes) -> None:
    """Write text (or bytes) via a temporary file, fsync and rename: readers see the old or the new file.
    A failure leaves neither a temporary file nor a changed ``path``, and is an ``OutputError``."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{path}: is a directory, not a file")
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "wb" if isinstance(text, bytes) else "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"{path}: cannot write ({e.strerror})") from None


def gzip_json(payload) -> bytes:
    """Compact JSON, gzipped deterministically (level 9, mtime 0, no name): the same payload, the same bytes."""
    return gzip.compress(json.dumps(payload, separators=(",", ":")).encode(), compresslevel=9, mtime=0)


def read_gzip_json(path: Path):
    """The JSON value of a gzip file; ``DamagedFileError`` saying why ("truncated at N bytes", "corrupt: ..",
    "cannot read (..)") otherwise."""
    try:
        data = path.read_bytes()
    except OSError as e:
        raise DamagedFileError(f"cannot read: {e.strerror}") from None
    try:
        return json.loads(gzip.decompress(data))
    except EOFError:
        raise DamagedFileError(f"truncated at {len(data)} bytes") from None
    except (gzip.BadGzipFile, zlib.error, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise DamagedFileError(f"corrupt: {str(e).splitlines()[0] if str(e) else type(e).__name__}") from None


def read_materialised(path: Path, fmt: int, error: type[Exception], regen: str) -> dict:
    """A materialised ``.json.gz`` (episodes, queries): a dict whose ``format`` is ``fmt``; else one
    ``error`` line naming the file and what to do (``regen``: "run `openin-bench ... generate X`")."""
    if not path.exists():
        raise error(f"{path}: missing; {regen}")
    try:
        payload = read_gzip_json(path)
    except DamagedFileError as e:
        raise error(f"{path}: unreadable ({e}); {regen}") from None
    if not isinstance(payload, dict) or payload.get("format") != fmt:
        found = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise error(f"{path}: field format: {found!r}, this harness reads {fmt}; {regen}")
    return payload


def unusable_path(path: Path, directory: bool) -> str | None:
    """Why ``path`` cannot be, or become, a directory (``directory``) or a regular file: it is the
    other kind, or an existing parent is a file. None when it can."""
    if path.exists():
        if path.is_dir() != directory:
            return f"{path} is a {'file' if directory else 'directory'}, not a {'directory' if directory else 'file'}"
        return None
    parent = next(p for p in path.parents if p.exists())
    return None if parent.is_dir() else f"{parent} is a file, so {path} cannot be created"


SQLITE_HEADER = b"SQLite format 3\x00"


def sqlite_file_problem(path: Path) -> str | None:
    """Why ``path`` cannot hold an SQLite store (a directory, under a file, a file that is not
    SQLite), or None."""
    problem = unusable_path(path, directory=False)
    if problem is None and path.is_file() and path.stat().st_size:
        with open(path, "rb") as f:
            if f.read(len(SQLITE_HEADER)) != SQLITE_HEADER:
                problem = f"{path} is not an SQLite database"
    return problem


SQLITE_BUSY_TIMEOUT_S = 30.0  # how long a writer waits for another process's transaction


def sqlite_connect(path: Path):
    """A connection (closed on leaving ``with``) in autocommit mode: every statement its own transaction."""
    return closing(sqlite3.connect(path, timeout=SQLITE_BUSY_TIMEOUT_S, isolation_level=None))


def sqlite_create(path: Path, table: str) -> None:
    """Create the file (and its directory) with the table (``CREATE TABLE IF NOT EXISTS ...``), in WAL
    journal mode so that several processes read and write it at once."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with sqlite_connect(path) as con:
        con.execute("PRAGMA journal_mode=WAL")
        con.execute(table)
