"""Suite definitions (``<name>.yaml`` on the suites search path, ``datadirs``): validated, unknown
keys rejected, errors name the field."""

from __future__ import annotations

import difflib
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, model_validator

from ..datadirs import find, search_path, shipped_dir
from ..scenes.relocate import RelocationParams
from ..types import CameraConfig
from ..validation import check_mix, load_yaml_model
from ..vocab import KINDS, MAX_GOALS, MODALITIES


class SuiteError(ValueError):
    """A suite that cannot be loaded; the message is one line."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class CameraSpec(_Strict):
    width: int = Field(320, ge=16, le=2048)
    height: int = Field(240, ge=16, le=2048)
    hfov_deg: float = Field(79.0, gt=10, lt=170)

    def config(self) -> CameraConfig:
        return CameraConfig(width=self.width, height=self.height, hfov_deg=self.hfov_deg)


class DetectorSpec(_Strict):
    """Overrides of the simulated detector's noise parameters (``perception.detector.DetectorNoise``)."""

    params: dict[str, float] = Field(default_factory=dict)


class SceneSequences(_Strict):
    scene: str
    sequences: int = Field(ge=1)


class SuiteConfig(_Strict):
    """Everything that defines a suite's episodes; bump ``version`` on any change that moves a number."""

    name: str
    version: int = Field(ge=0)
    seed: int = 0
    scenes: tuple[SceneSequences, ...]
    goals_per_sequence: tuple[int, int] = (4, 5)
    instruction_mix: dict[str, float] = Field(default_factory=lambda: {"semantic": 0.2, "instance": 0.5, "demand": 0.3})
    modality_mix: dict[str, float] = Field(default_factory=lambda: {"text": 0.6, "image": 0.2, "both": 0.2})
    relocation: RelocationParams = RelocationParams()
    camera: CameraSpec = CameraSpec()
    detector: DetectorSpec = DetectorSpec()
    max_steps_per_goal: int = Field(500, ge=1)
    success_distance: float = Field(1.0, gt=0)
    min_goal_separation: float = Field(4.0, ge=0)  # metres between consecutive goals' targets
    instruction_grammar: int = Field(2, ge=1, le=2)  # env.instructions: 1 "Where is a keys?", 2 "Where are some keys?"
    _source: Path | None = PrivateAttr(default=None)  # the YAML file it was read from (``load_suite``)

    @property
    def source(self) -> Path:
        """The suite's YAML file (for a suite built in code: ``<name>.yaml`` on the suites search path)."""
        return self._source or _named(self.name)

    @property
    def ref(self) -> str:
        """How a command names this suite: its name when that finds its file, else its path."""
        return self.name if self.source.resolve() == _named(self.name).resolve() else str(self.source)

    @model_validator(mode="after")
    def _check_mixes(self):
        check_mix("instruction_mix", self.instruction_mix, KINDS)
        check_mix("modality_mix", self.modality_mix, MODALITIES)
        lo, hi = self.goals_per_sequence
        if not 1 <= lo <= hi <= MAX_GOALS:
            raise ValueError(f"goals_per_sequence: need 1 <= min <= max <= {MAX_GOALS}")
        return self


def _named(name: str) -> Path:
    return find("suites", f"{name}.yaml") or shipped_dir("suites") / f"{name}.yaml"


def suite_path(name_or_path: str) -> Path:
    """The YAML file of a suite given its name (``smoke-v0``) or a path; unknown names suggest matches."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        return path
    candidate = find("suites", f"{name_or_path}.yaml")
    if candidate is not None:
        return candidate
    known = sorted({p.stem for d in search_path("suites") for p in d.glob("*.yaml")})
    close = difflib.get_close_matches(name_or_path, known, n=3)
    hint = f"; did you mean {', '.join(close)}?" if close else f"; known suites: {', '.join(known)}"
    raise SuiteError(f"unknown suite {name_or_path!r}{hint}")


def load_suite(name_or_path: str) -> SuiteConfig:
    """The validated suite (one-line ``SuiteError`` naming the file and field otherwise)."""
    path = suite_path(name_or_path)
    suite = load_yaml_model(path, SuiteConfig, SuiteError)
    suite._source = path
    return suite
