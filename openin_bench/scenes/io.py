"""Scene files: versioned JSON, written atomically, loaded with errors naming file and field."""

from __future__ import annotations

import json
from pathlib import Path

from ..codec import DecodeError, decode, encode
from ..fsutil import write_atomic
from ..types import SCHEMA_VERSION, Scene


class SceneFileError(ValueError):
    """A scene file that cannot be read; the message is one line naming the file and field."""


def scene_to_json(scene: Scene) -> str:
    return json.dumps(encode(scene), indent=1)


def scene_from_json(text: str, source: str = "<string>") -> Scene:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise SceneFileError(f"{source}: not valid JSON ({e.msg} at line {e.lineno})") from None
    if not isinstance(data, dict):
        raise SceneFileError(f"{source}: expected a JSON object")
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        raise SceneFileError(f"{source}: field schema_version: expected {SCHEMA_VERSION}, got {version!r}")
    try:
        scene = decode(Scene, data)
    except DecodeError as e:
        raise SceneFileError(f"{source}: field {str(e).removeprefix('$.')}") from None
    _check_references(scene, source)
    return scene


def _check_references(scene: Scene, source: str) -> None:
    room_ids = {r.id for r in scene.rooms}
    carriers = {f.id for f in scene.furniture if f.is_carrier}
    for i, f in enumerate(scene.furniture):
        if f.room_id not in room_ids:
            raise SceneFileError(f"{source}: field furniture[{i}].room_id: unknown room {f.room_id!r}")
    for i, o in enumerate(scene.objects):
        if o.carrier_id not in carriers:
            raise SceneFileError(f"{source}: field objects[{i}].carrier_id: unknown carrier {o.carrier_id!r}")


def load_scene(path: str | Path) -> Scene:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise SceneFileError(f"{path}: cannot read ({e.strerror})") from None
    return scene_from_json(text, str(path))


def save_scene(scene: Scene, path: str | Path) -> None:
    """Write via a temporary file and rename, so a crash never leaves half a file."""
    write_atomic(Path(path), scene_to_json(scene) + "\n")
