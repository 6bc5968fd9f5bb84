"""One-line messages for pydantic validation errors (config files name the field)."""

from __future__ import annotations

from pydantic import ValidationError


def first_error(error: ValidationError, skip: int = 0) -> str:
    """``field a.b: message`` of the first error; ``skip`` drops leading location parts (a union tag)."""
    first = error.errors()[0]
    where = ".".join(str(p) for p in first["loc"][skip:]) or "(top level)"
    return f"field {where}: {first['msg']}"
