"""One-line messages for pydantic validation errors (config files name the field)."""

from __future__ import annotations

from pathlib import Path
from typing import TypeVar

import yaml
from pydantic import BaseModel, ValidationError

Model = TypeVar("Model", bound=BaseModel)


def first_error(error: ValidationError, skip: int = 0) -> str:
    """``field a.b: message`` of the first error; ``skip`` drops leading location parts (a union tag)."""
    first = error.errors()[0]
    where = ".".join(str(p) for p in first["loc"][skip:]) or "(top level)"
    return f"field {where}: {first['msg']}"


def load_yaml_model(path: Path, model: type[Model], error: type[Exception]) -> Model:
    """The YAML file at ``path`` validated as ``model``; every failure is one ``error`` naming the file."""
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as e:
        raise error(f"{path}: cannot read ({e.strerror})") from None
    except yaml.YAMLError as e:
        raise error(f"{path}: not valid YAML ({str(e).splitlines()[0]})") from None
    try:
        return model.model_validate(data)
    except ValidationError as e:
        raise error(f"{path}: {first_error(e)}") from None


MIX_TOLERANCE = 1e-6


def check_mix(field: str, mix: dict[str, float], allowed) -> None:
    """A mix of probabilities (``instruction_mix``, ``modality_mix``, ...): known keys, each >= 0,
    summing to 1; a ``ValueError`` naming ``field`` otherwise. Mixes are not normalised, so what
    a file says is what is drawn."""
    bad = sorted(set(mix) - set(allowed))
    if bad:
        raise ValueError(f"{field}: unknown key {bad[0]!r} (allowed: {', '.join(sorted(allowed))})")
    negative = sorted(k for k, v in mix.items() if v < 0)
    if negative:
        raise ValueError(f"{field}.{negative[0]}: weight {mix[negative[0]]} is negative")
    total = sum(mix.values())
    if abs(total - 1.0) > MIX_TOLERANCE:
        raise ValueError(f"{field}: weights sum to {total:g}, not 1")
