"""``scenes/generator.yaml``: the generator parameters and seeds of the committed scenes."""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

from ..datadirs import shipped_dir
from ..validation import first_error
from .generate import GeneratorParams
from .io import SceneFileError

GENERATOR_CONFIG = shipped_dir("scenes") / "generator.yaml"


class GeneratorConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    params: GeneratorParams = GeneratorParams()
    scenes: dict[str, int]


def load_generator_config(path: Path = GENERATOR_CONFIG) -> GeneratorConfig:
    try:
        return GeneratorConfig.model_validate(yaml.safe_load(path.read_text()))
    except OSError as e:
        raise SceneFileError(f"{path}: cannot read ({e.strerror})") from None
    except ValidationError as e:
        raise SceneFileError(f"{path}: {first_error(e)}") from None
