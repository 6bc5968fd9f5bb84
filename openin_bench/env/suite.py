"""Suite definitions (``<name>.yaml`` on the suites search path, ``datadirs``): validated, unknown
keys rejected, errors name the field.

A suite's homes are either committed scene files (``scenes: [{scene: scene_2, sequences: 7}]``)
or generated ones (``homes: {generator: default, seeds: 9001-9100, sequences: 3}``; seeds an
inclusive range "a-b" or a list, the generator a name of ``scenes.generators``), exactly one.
"""

from __future__ import annotations

import difflib
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, field_validator, model_validator

from ..datadirs import find, search_path, shipped_dir
from ..scenes.generators import GENERATORS, home_id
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


class HomesSpec(_Strict):
    """Generated homes: one per seed (``gen-<generator>-<seed>``), ``sequences`` sequences each."""

    generator: str = "default"
    seeds: tuple[int, ...]
    sequences: int = Field(ge=1)

    @field_validator("generator")
    @classmethod
    def _known_generator(cls, name: str) -> str:
        if name not in GENERATORS:
            raise ValueError(f"unknown generator {name!r} (known: {', '.join(sorted(GENERATORS))})")
        return name

    @field_validator("seeds", mode="before")
    @classmethod
    def _seed_list(cls, value):
        """ "a-b" (inclusive, a <= b) or a list of distinct non-negative integers."""
        if isinstance(value, str):
            lo, sep, hi = value.partition("-")
            if not (sep and lo.strip().isdigit() and hi.strip().isdigit()):
                raise ValueError(f"{value!r} is not a range a-b of non-negative integers (or give a list)")
            lo, hi = int(lo), int(hi)
            if lo > hi:
                raise ValueError(f"{value!r} is an empty range ({lo} > {hi})")
            return tuple(range(lo, hi + 1))
        if isinstance(value, list | tuple):
            if not value:
                raise ValueError("no seeds (an empty list)")
            if any(isinstance(v, bool) or not isinstance(v, int) or v < 0 for v in value):
                raise ValueError("seeds must be non-negative integers")
            if len(set(value)) != len(value):
                raise ValueError(f"seed {next(v for v in value if value.count(v) > 1)} is listed twice")
            return tuple(value)
        raise ValueError(f"{value!r} is neither a range a-b nor a list of seeds")

    def scene_ids(self) -> tuple[str, ...]:
        return tuple(home_id(self.generator, s) for s in self.seeds)


class SuiteConfig(_Strict):
    """Everything that defines a suite's episodes; bump ``version`` on any change that moves a number."""

    name: str
    version: int = Field(ge=0)
    seed: int = 0
    scenes: tuple[SceneSequences, ...] | None = None  # committed scene files, or ...
    homes: HomesSpec | None = None  # ... generated homes: exactly one of the two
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
    goal_sampling: int = Field(2, ge=1, le=2)  # env.episodes._goals: 1 a kind per candidate (biased), 2 a kind per slot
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
        if (self.scenes is None) == (self.homes is None):
            raise ValueError("give exactly one of scenes (committed files) and homes (generated)")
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
