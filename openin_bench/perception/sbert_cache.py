"""SQLite store of SBERT vectors shared by the processes of a machine, keyed by (stack, text).

Exact: ``sbert.TextEncoder`` encodes every text alone on one torch thread, so a text's vector
is a function of the text and the stack that computed it; the stack tag (``stack_tag``) names
the encoder's procedure version (``sbert.ENCODING_VERSION``), the weights (sha256 of the file),
the torch and sentence-transformers versions, what torch's CPU kernel choice depends on (its
``ATEN_CPU_CAPABILITY`` override and the CPU's feature flags) and the CPU model, so a vector is
only ever read where it would be computed bit-for-bit the same. Vectors are the float32 bytes
themselves. Several worker processes read and write one file (WAL journal, busy timeout); every
write is one transaction, first writer wins (any writer's vector is the same). A stored row of
the wrong size is ignored and replaced.
"""

from __future__ import annotations

import hashlib
import os
import sqlite3
from functools import cache
from pathlib import Path

import numpy as np

from openin_bench.fsutil import sqlite_connect, sqlite_create, sqlite_file_problem


class VectorCacheError(ValueError):
    """A path that cannot hold the vector cache; one line naming it."""


def file_digest(path: Path) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@cache
def _cpuinfo_lines() -> tuple[str, ...]:
    """Linux ``/proc/cpuinfo``, read once a process (empty where it cannot be read)."""
    try:
        return tuple(Path("/proc/cpuinfo").read_text().splitlines())
    except OSError:
        return ()


def _cpuinfo(field: str) -> str:
    """The first ``field`` of ``/proc/cpuinfo``, "" where there is none."""
    return next((line.split(":", 1)[1].strip() for line in _cpuinfo_lines() if line.startswith(field)), "")


def cpu_model() -> str:
    """The CPU's model name (Linux ``/proc/cpuinfo``), "" where it cannot be read."""
    return _cpuinfo("model name")


def cpu_kernels() -> str:
    """What torch's choice of CPU kernels depends on, read without importing torch (~2 s a process):
    the ``ATEN_CPU_CAPABILITY`` override and the CPU's feature flags (a digest). Equal flags give
    torch's dispatcher the same choice; other flags with the same choice only cost a re-encode."""
    flags = hashlib.sha256(" ".join(sorted(_cpuinfo("flags").split())).encode()).hexdigest()[:16]
    return f"ATEN_CPU_CAPABILITY={os.environ.get('ATEN_CPU_CAPABILITY', '')} flags {flags}"


def stack_tag(weights: Path, procedure: int) -> str:
    """What a vector's bits depend on besides the text: the encoder's procedure version, weights,
    library versions, CPU kernels."""
    from importlib.metadata import version

    # the installed distributions' versions, read without importing the packages (torch ~2 s,
    # sentence-transformers ~10 s): the encoder imports them only when a text is missing from the cache
    parts = (f"procedure {procedure}", file_digest(weights), version("torch"), version("sentence-transformers"))
    return "|".join((*parts, cpu_kernels(), cpu_model()))


class VectorCache:
    """float32 vectors of ``dim`` values by (stack tag, text) in one SQLite file."""

    def __init__(self, path: str | Path, tag: str, dim: int) -> None:
        self.path, self.tag, self.dim = Path(path).expanduser(), tag, dim
        problem = sqlite_file_problem(self.path)
        if problem is not None:
            raise VectorCacheError(f"SBERT vector cache: {problem}")
        try:
            sqlite_create(
                self.path,
                "CREATE TABLE IF NOT EXISTS vectors (tag TEXT NOT NULL, text TEXT NOT NULL, "
                "vector BLOB NOT NULL, PRIMARY KEY (tag, text))",
            )
        except (OSError, sqlite3.Error) as error:
            raise VectorCacheError(f"SBERT vector cache: cannot use {self.path} ({error})") from None

    def _connect(self):
        return sqlite_connect(self.path)

    def _vector(self, blob: bytes) -> np.ndarray | None:
        if len(blob) != 4 * self.dim:
            return None
        vector = np.frombuffer(blob, np.float32).copy()
        vector.setflags(write=False)
        return vector

    def load(self) -> dict[str, np.ndarray]:
        """Every stored vector of this stack, by text."""
        with self._connect() as con:
            rows = con.execute("SELECT text, vector FROM vectors WHERE tag = ?", (self.tag,)).fetchall()
        found = ((text, self._vector(blob)) for text, blob in rows)
        return {text: vector for text, vector in found if vector is not None}

    def get(self, text: str) -> np.ndarray | None:
        with self._connect() as con:
            row = con.execute("SELECT vector FROM vectors WHERE tag = ? AND text = ?", (self.tag, text)).fetchone()
        return None if row is None else self._vector(row[0])

    def put(self, text: str, vector: np.ndarray) -> None:
        """Store a vector unless a well-formed one is there (a damaged row is replaced)."""
        blob = np.ascontiguousarray(vector, np.float32).tobytes()
        if len(blob) != 4 * self.dim:
            raise ValueError(f"vector of {len(blob) // 4} values, expected {self.dim}")
        with self._connect() as con:
            con.execute(
                "INSERT INTO vectors VALUES (?, ?, ?) ON CONFLICT (tag, text) DO UPDATE SET vector = excluded.vector "
                "WHERE length(vectors.vector) != ?",
                (self.tag, text, blob, len(blob)),
            )

    def __len__(self) -> int:
        with self._connect() as con:
            return con.execute("SELECT COUNT(*) FROM vectors WHERE tag = ?", (self.tag,)).fetchone()[0]
