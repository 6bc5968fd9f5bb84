"""Named home generators a suite can draw homes from (``homes: {generator: NAME, seeds: ...}``),
and the ids of the homes they make.

A generated home's id says how to make it again: ``gen-<generator>-<seed>`` (``gen-default-9001``),
so any process resolves it by generating (``env.homes``). The registry is small on purpose; each
entry is a function returning ``GeneratorParams``:

- ``default``: the params of ``scenes/generator.yaml``, those of the committed homes scene_1..5.

A new entry is a new name (never a changed one): its params are part of every suite's
fingerprint that uses it, so editing an entry regenerates those suites' cached episodes.
"""

from __future__ import annotations

from collections.abc import Callable

from .config import load_generator_config
from .generate import GeneratorParams

GENERATORS: dict[str, Callable[[], GeneratorParams]] = {
    "default": lambda: load_generator_config().params,
}
HOME_PREFIX = "gen-"


def generator_params(name: str) -> GeneratorParams:
    """The params of a registered generator; ``KeyError`` naming the known ones otherwise."""
    if name not in GENERATORS:
        raise KeyError(f"unknown generator {name!r} (known: {', '.join(sorted(GENERATORS))})")
    return GENERATORS[name]()


def home_id(generator: str, seed: int) -> str:
    return f"{HOME_PREFIX}{generator}-{seed}"


def parse_home_id(scene_id: str) -> tuple[str, int] | None:
    """(generator, seed) of a generated home's id, or None when ``scene_id`` is not one."""
    if not scene_id.startswith(HOME_PREFIX):
        return None
    generator, _, seed = scene_id.removeprefix(HOME_PREFIX).rpartition("-")
    if generator not in GENERATORS or not seed.isdigit() or seed != str(int(seed)):
        return None
    return generator, int(seed)
