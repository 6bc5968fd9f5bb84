"""Query-benchmark definitions (``tasks/query-*.yaml``): validated, unknown keys rejected.

Errors are one line naming the file and the field. ``QueryError`` is a ``SuiteError``, so the
command line reports it as every other user error (one line, exit 2).
"""

from __future__ import annotations

import difflib
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..datadirs import find, search_path
from ..env.suite import CameraSpec, DetectorSpec, SuiteError
from ..validation import check_mix, load_yaml_model
from ..vocab import KINDS, MODALITIES

INSTANCE_FORMS = ("color", "carrier")


class QueryError(SuiteError):
    """A query benchmark that cannot be loaded, generated or run; the message is one line."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SceneQueries(_Strict):
    """How many queries of each type one scene gets."""

    scene: str
    semantic: int = Field(0, ge=0)
    instance: int = Field(0, ge=0)
    demand: int = Field(0, ge=0)

    @property
    def total(self) -> int:
        return self.semantic + self.instance + self.demand


class BootstrapSpec(_Strict):
    resamples: int = Field(1000, ge=10)
    seed: int = 0
    level: float = Field(0.95, gt=0, lt=1)


class QueryBenchConfig(_Strict):
    """Everything that defines a query set; bump ``version`` on any change that can move a number."""

    name: str
    version: int = Field(ge=0)
    seed: int = 0
    scenes: tuple[SceneQueries, ...] = Field(min_length=1)
    # of the instance queries (image goals show one instance, so only instance queries carry images)
    modality_mix: dict[str, float] = Field(default_factory=lambda: {"text": 0.6, "image": 0.2, "both": 0.2})
    # of the instance queries with text: colour-named ("the white cup") or carrier-named ("the cup on the desk")
    instance_forms: dict[str, float] = Field(default_factory=lambda: {"color": 0.5, "carrier": 0.5})
    camera: CameraSpec = CameraSpec()
    detector: DetectorSpec = DetectorSpec()
    success_radius: float = Field(0.25, gt=0)  # metres from the answer to the nearest GT instance's box centre
    bootstrap: BootstrapSpec = BootstrapSpec()

    @model_validator(mode="after")
    def _check(self):
        check_mix("modality_mix", self.modality_mix, MODALITIES)
        check_mix("instance_forms", self.instance_forms, INSTANCE_FORMS)
        ids = [s.scene for s in self.scenes]
        if len(set(ids)) != len(ids):
            raise ValueError(f"scenes: {next(i for i in ids if ids.count(i) > 1)!r} listed twice")
        if sum(s.total for s in self.scenes) == 0:
            raise ValueError("scenes: no queries")
        return self

    def counts(self) -> dict[str, int]:
        """Queries per type over all scenes."""
        return {k: sum(getattr(s, k) for s in self.scenes) for k in KINDS}


def query_bench_path(name_or_path: str) -> Path:
    """The YAML of a query benchmark given its name (``query-v0``) or a path."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        return path
    candidate = find("suites", f"{name_or_path}.yaml")
    if candidate is not None and name_or_path.startswith("query-"):
        return candidate
    known = sorted({p.stem for d in search_path("suites") for p in d.glob("query-*.yaml")})
    close = difflib.get_close_matches(name_or_path, known, n=3)
    hint = f"; did you mean {', '.join(close)}?" if close else f"; known query sets: {', '.join(known) or 'none'}"
    raise QueryError(f"unknown query set {name_or_path!r}{hint}")


def load_query_bench(name_or_path: str) -> tuple[QueryBenchConfig, Path]:
    """The validated config and the YAML it came from."""
    path = query_bench_path(name_or_path)
    return load_yaml_model(path, QueryBenchConfig, QueryError), path
