"""Relocation: small objects move between carriers before a navigation sequence.

Each object independently stays, moves or vanishes; a few new objects appear. A moving object
stays in its room with probability ``same_room_prob`` (the paper assumes items mostly move
within a room). Every placement is valid (``placement.is_valid_placement``); an object that
finds no free spot stays where it was. Only small objects change: furniture never moves.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ..types import Furniture, Scene, SmallObject
from .catalog import SMALL_OBJECTS
from .placement import category_weights, choose, find_position, new_object, next_object_id

CARRIER_TRIES = 8


class RelocationParams(BaseModel):
    """How much a home changes between the survey and a navigation sequence."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    move_prob: float = Field(0.6, ge=0, le=1)
    same_room_prob: float = Field(0.7, ge=0, le=1)
    remove_prob: float = Field(0.05, ge=0, le=1)
    added: tuple[int, int] = (0, 2)


def relocate(scene: Scene, params: RelocationParams, rng: np.random.Generator) -> Scene:
    """The scene with its small objects moved, removed and added; furniture unchanged."""
    carriers = scene.carriers
    by_id = {c.id: c for c in carriers}
    kept: list[SmallObject] = []
    movers: list[SmallObject] = []
    for obj in scene.objects:
        u = rng.random()
        if u < params.remove_prob:
            continue
        (movers if u < params.remove_prob + params.move_prob else kept).append(obj)
    for i, obj in enumerate(movers):
        # Movers not yet handled still hold their spots, so one that finds no room can stay put.
        kept.append(_move(obj, by_id[obj.carrier_id], carriers, kept + movers[i + 1 :], params, rng))
    for _ in range(int(rng.integers(params.added[0], params.added[1] + 1))):
        added = _add(carriers, kept, next_object_id(list(scene.objects) + kept), rng)
        if added is not None:
            kept.append(added)
    return scene.with_objects(tuple(sorted(kept, key=lambda o: int(o.id[1:]))))


def _move(
    obj: SmallObject, current: Furniture, carriers, others: list[SmallObject], params: RelocationParams, rng
) -> SmallObject:
    """``obj`` on another carrier (same room with ``same_room_prob``), or unchanged."""
    same_room = [c for c in carriers if c.room_id == current.room_id and c.id != current.id]
    other_rooms = [c for c in carriers if c.room_id != current.room_id]
    pool = same_room if (same_room and (rng.random() < params.same_room_prob or not other_rooms)) else other_rooms
    by_id = {c.id: c for c in pool}
    weights = {c.id: category_weights(c, floor=1.0)[obj.category] for c in pool}
    for _ in range(CARRIER_TRIES):
        if not weights:
            break
        target = by_id[choose(rng, weights)]
        found = find_position(obj.size, target, others, rng)
        if found is not None:
            position, yaw = found
            return replace(obj, carrier_id=target.id, position=position, yaw=yaw)
        weights.pop(target.id)
    return obj


def _add(carriers, others: list[SmallObject], object_id: str, rng) -> SmallObject | None:
    """A new object of a category the carrier usually holds, in one of its colours."""
    carrier = carriers[int(rng.integers(len(carriers)))]
    weights = category_weights(carrier, floor=0.0)
    if not weights:
        return None
    category = choose(rng, weights)
    colors = SMALL_OBJECTS[category].colors
    return new_object(object_id, category, colors[int(rng.integers(len(colors)))], carrier, others, rng)
