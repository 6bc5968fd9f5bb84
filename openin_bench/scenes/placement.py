"""Placing small objects on carrier surfaces: sampling, validity, and new-object creation.

Shared by generation (initial placement) and relocation (moving, adding). An object's
footprint is approximated by its bounding circle; a placement is valid when the circle lies
inside the carrier's surface rectangle and keeps ``GAP`` from every other object on it.
"""

from __future__ import annotations

import math

import numpy as np

from ..types import Furniture, SmallObject, Vec3
from .catalog import FURNITURE, SMALL_OBJECTS, asset_sizes, receptacle_weights

GAP = 0.02  # minimum clearance between two objects on one carrier (m)
TRIES = 25  # random positions tried per carrier before giving up on it


def is_valid_placement(obj: SmallObject, carrier: Furniture, others: list[SmallObject]) -> bool:
    """True when ``obj`` stands on ``carrier``'s surface, inside it, overlapping nothing."""
    surface = carrier.surface
    if surface is None or obj.carrier_id != carrier.id:
        return False
    x, y, z = obj.position
    r = obj.radius
    x0, y0, x1, y1 = surface.bounds
    if abs(z - surface.z) > 1e-6 or not (x0 + r <= x <= x1 - r and y0 + r <= y <= y1 - r):
        return False
    return all(
        math.hypot(x - o.position[0], y - o.position[1]) >= r + o.radius + GAP
        for o in others
        if o.id != obj.id and o.carrier_id == carrier.id
    )


def find_position(
    size: Vec3, carrier: Furniture, others: list[SmallObject], rng: np.random.Generator
) -> tuple[Vec3, float] | None:
    """A random valid (position, yaw) for an object of ``size`` on ``carrier``, or None."""
    surface = carrier.surface
    if surface is None:
        return None
    r = 0.5 * math.hypot(size[0], size[1])
    x0, y0, x1, y1 = surface.bounds
    if x1 - x0 < 2 * r or y1 - y0 < 2 * r:
        return None
    neighbours = [o for o in others if o.carrier_id == carrier.id]
    for _ in range(TRIES):
        x = float(rng.uniform(x0 + r, x1 - r))
        y = float(rng.uniform(y0 + r, y1 - r))
        if all(math.hypot(x - o.position[0], y - o.position[1]) >= r + o.radius + GAP for o in neighbours):
            yaw = float(rng.uniform(0.0, 2 * math.pi))
            return (round(x, 4), round(y, 4), round(surface.z, 4)), round(yaw, 4)
    return None


def category_weights(carrier: Furniture, floor: float = 0.0) -> dict[str, float]:
    """ProcTHOR-count weights of each category on a carrier (``floor`` added to every category)."""
    counts = dict(receptacle_weights(FURNITURE[carrier.kind].procthor_type))
    return {c: counts.get(c, 0.0) + floor for c in SMALL_OBJECTS if counts.get(c, 0.0) + floor > 0}


def sample_size(category: str, rng: np.random.Generator) -> Vec3:
    """A real object size (length, width, height) from ProcTHOR assets, jittered by +-10 %."""
    cat = SMALL_OBJECTS[category]
    sizes = asset_sizes(cat.procthor_type, cat.max_dimension)
    width, height, depth = sizes[int(rng.integers(len(sizes)))]
    scale = float(rng.uniform(0.9, 1.1))
    return (round(width * scale, 3), round(depth * scale, 3), round(height * scale, 3))


def new_object(
    object_id: str, category: str, color: str, carrier: Furniture, others: list[SmallObject], rng: np.random.Generator
) -> SmallObject | None:
    """A new small object of ``category``/``color`` placed validly on ``carrier``, or None."""
    size = sample_size(category, rng)
    found = find_position(size, carrier, others, rng)
    if found is None:
        return None
    position, yaw = found
    return SmallObject(
        id=object_id,
        category=category,
        color=color,
        size=size,
        mesh=category,
        carrier_id=carrier.id,
        position=position,
        yaw=yaw,
    )


def choose(rng: np.random.Generator, weights: dict[str, float]) -> str:
    """One key of ``weights`` drawn with probability proportional to its weight."""
    keys = sorted(weights)
    p = np.array([weights[k] for k in keys], dtype=float)
    return keys[int(rng.choice(len(keys), p=p / p.sum()))]


def next_object_id(objects: list[SmallObject] | tuple[SmallObject, ...]) -> str:
    """The next free "o<n>" id after every id in ``objects``."""
    return f"o{max((int(o.id[1:]) for o in objects), default=0) + 1}"
