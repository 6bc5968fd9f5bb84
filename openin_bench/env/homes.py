"""Generated homes by id (``gen-<generator>-<seed>``, ``scenes.generators``), cached on disk.

A home is a pure function of (generator version, generator params, seed), so it is never
committed: the first process that needs it generates it and caches its scene JSON under
``$OPENIN_CACHE/homes/<id>-<key>.json`` (``datadirs.cache_dir``), ``key`` a digest of what it is
made from. The file's first line is the sha256 of the JSON below it, checked on every read; a
truncated, corrupt or mismatching file is generated again and replaced atomically (temporary
file, fsync, rename) with a warning, as the survey cache does. Two processes generating the
same home at once write identical bytes, so the last rename wins harmlessly.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from pathlib import Path

from ..datadirs import cache_dir
from ..fsutil import DamagedFileError, write_atomic
from ..scenes.generate import GENERATOR_VERSION, HomeGenerationError, generate_from_seed
from ..scenes.generators import generator_params, parse_home_id
from ..scenes.io import SceneFileError, scene_from_json, scene_to_json
from ..types import Scene


class HomeUnavailable(SceneFileError):
    """A generated home the generator cannot make valid from its seed; one line."""


def generator_digest(generator: str) -> str:
    """What a generator's homes are a function of, besides the seed: its version and params."""
    blob = json.dumps([GENERATOR_VERSION, generator_params(generator).model_dump(mode="json")], sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def home_path(scene_id: str) -> Path:
    generator, seed = parse_home_id(scene_id)
    key = hashlib.sha256(f"{generator_digest(generator)}:{seed}".encode()).hexdigest()[:16]
    return cache_dir() / "homes" / f"{scene_id}-{key}.json"


def generated_home(scene_id: str) -> Scene:
    """The home ``scene_id`` names, from the cache or generated (and cached); ``HomeUnavailable``
    when the generator cannot make it valid."""
    path = home_path(scene_id)
    if path.exists():
        try:
            return _read(path)
        except DamagedFileError as e:
            warnings.warn(f"{path}: damaged home cache ({e}); generating it again", RuntimeWarning, stacklevel=2)
    generator, seed = parse_home_id(scene_id)
    try:
        scene = generate_from_seed(generator_params(generator), seed, scene_id)
    except HomeGenerationError as e:
        raise HomeUnavailable(
            f"{scene_id}: generator {generator!r} makes no valid home from seed {seed} ({e})"
        ) from None
    text = scene_to_json(scene)
    write_atomic(path, f"{_sha256(text)}\n{text}")
    return scene


def _read(path: Path) -> Scene:
    try:
        digest, _, text = path.read_text().partition("\n")
    except (OSError, UnicodeDecodeError) as e:
        raise DamagedFileError(f"cannot read: {e}") from None
    if _sha256(text) != digest:
        raise DamagedFileError("content does not match its sha256")
    try:
        return scene_from_json(text, str(path))
    except SceneFileError as e:
        raise DamagedFileError(str(e)) from None


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()
