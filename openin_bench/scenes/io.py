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
    problem = next(_problems(scene), None)
    if problem is not None:
        raise SceneFileError(f"{source}: field {problem}")
    return scene


def _problems(scene: Scene):
    """``field: why`` for every value a home cannot have: sizes <= 0, inverted or empty rectangles,
    rooms outside the footprint, no rooms, unknown references."""
    if min(scene.extent) <= 0:
        yield f"extent: {list(scene.extent)} must be positive"
    if scene.wall_height <= 0:
        yield f"wall_height: {scene.wall_height} must be positive"
    if not scene.rooms:
        yield "rooms: a scene needs at least one room"
    ex, ey = scene.extent
    for i, r in enumerate(scene.rooms):
        yield from _rect(f"rooms[{i}].bounds", r.bounds)
        x0, y0, x1, y1 = r.bounds
        if x0 < 0 or y0 < 0 or x1 > ex or y1 > ey:
            yield f"rooms[{i}].bounds: {list(r.bounds)} lies outside the extent {list(scene.extent)}"
    room_ids = {r.id for r in scene.rooms}
    for i, d in enumerate(scene.doors):
        if d.width <= 0:
            yield f"doors[{i}].width: {d.width} must be positive"
        if d.axis not in ("x", "y"):
            yield f"doors[{i}].axis: {d.axis!r} is not x or y"
        yield from (f"doors[{i}].rooms: unknown room {r!r}" for r in d.rooms if r not in room_ids)
    for i, w in enumerate(scene.walls):
        yield from _rect(f"walls[{i}].bounds", w.bounds)
    for i, f in enumerate(scene.furniture):
        yield from _positive(f"furniture[{i}].size", f.size)
        if f.room_id not in room_ids:
            yield f"furniture[{i}].room_id: unknown room {f.room_id!r}"
        if f.surface is not None:
            yield from _rect(f"furniture[{i}].surface.bounds", f.surface.bounds)
    carriers = {f.id for f in scene.furniture if f.is_carrier}
    for i, o in enumerate(scene.objects):
        yield from _positive(f"objects[{i}].size", o.size)
        if o.carrier_id not in carriers:
            yield f"objects[{i}].carrier_id: unknown carrier {o.carrier_id!r}"


def _rect(field: str, bounds) -> list[str]:
    x0, y0, x1, y1 = bounds
    return [] if x0 < x1 and y0 < y1 else [f"{field}: {list(bounds)} is inverted or empty (need x0 < x1, y0 < y1)"]


def _positive(field: str, values) -> list[str]:
    return [] if min(values) > 0 else [f"{field}: {list(values)} must be positive"]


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
