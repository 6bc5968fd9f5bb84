"""Where suites, scenes and baseline configs are found: the user's directories first, then the
shipped ones.

The shipped files are the repository's ``tasks/``, ``scenes/`` and ``baselines/``: read in
place in a checkout, copied into the wheel as ``openin_bench/shipped/<dir>`` (``setup.py``), so
an installed package runs its suites from any working directory. The user's directories come
from ``$OPENIN_SUITES_DIR``, ``$OPENIN_SCENES_DIR``, ``$OPENIN_BASELINES_DIR`` (``os.pathsep``
lists) or the CLI's ``--suites-dir``, ``--scenes-dir``, ``--baselines-dir``, which set them so
worker processes see the same. Derived files (surveys, generated homes and their episodes) go
under ``cache_dir()``: ``$OPENIN_CACHE``, default ``~/.cache/openin-bench``.
"""

from __future__ import annotations

import os
from pathlib import Path

_DIRS = {
    "suites": ("tasks", "OPENIN_SUITES_DIR"),
    "scenes": ("scenes", "OPENIN_SCENES_DIR"),
    "baselines": ("baselines", "OPENIN_BASELINES_DIR"),
}
SHIPPED = "shipped"  # the package directory the wheel holds the shipped files in


def shipped_dir(kind: str) -> Path:
    """The shipped directory of ``kind`` (suites, scenes, baselines): in the package when
    installed from a wheel, else the checkout's."""
    name = _DIRS[kind][0]
    here = Path(__file__).resolve().parent
    packaged = here / SHIPPED / name
    return packaged if packaged.is_dir() else here.parent / name


def user_dirs(kind: str) -> tuple[Path, ...]:
    return tuple(Path(p) for p in os.environ.get(_DIRS[kind][1], "").split(os.pathsep) if p)


def search_path(kind: str) -> tuple[Path, ...]:
    """The user's directories of ``kind``, then the shipped one."""
    return (*user_dirs(kind), shipped_dir(kind))


def find(kind: str, filename: str) -> Path | None:
    """The first ``filename`` on the search path of ``kind``, or None."""
    return next((d / filename for d in search_path(kind) if (d / filename).is_file()), None)


def add_user_dir(kind: str, directory: Path) -> None:
    """Put ``directory`` first on the search path of this process and of those it starts."""
    os.environ[_DIRS[kind][1]] = os.pathsep.join([str(directory.resolve()), *map(str, user_dirs(kind))])


def cache_dir() -> Path:
    """Where derived files are cached: ``$OPENIN_CACHE``, default ``~/.cache/openin-bench``."""
    return Path(os.environ.get("OPENIN_CACHE", Path.home() / ".cache" / "openin-bench"))
