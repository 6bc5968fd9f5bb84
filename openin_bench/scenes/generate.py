"""Procedural homes: footprint -> rooms (binary split) -> doors -> walls -> furniture -> objects.

``generate(params, rng)`` is pure: the same generator state gives an equal ``Scene``. Homes
where a room or a carrier cannot be reached on the ground-truth navigation grid are repaired
(the unreachable carrier is dropped) or rejected and drawn again from the same generator.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from pydantic import BaseModel, ConfigDict

from ..nav.navgrid import NavGrid
from ..types import Door, Furniture, Rect, Room, Scene, SmallObject, Wall
from . import assets
from .catalog import FURNITURE, ROOM_FURNITURE, SMALL_OBJECTS, furniture_sizes
from .placement import category_weights, choose, new_object

BASE_ROOMS = ("living room", "kitchen", "bedroom", "bathroom")
EXTRA_ROOMS = ("dining room", "bedroom", "office", "hallway")
FURNITURE_TRIES = 40  # random spots tried per optional piece; required ones (min count >= 1) get 4x
HOME_TRIES = 30
GENERATOR_VERSION = 1  # bump on any change that alters the home drawn for given params and seed


class HomeGenerationError(RuntimeError):
    """The generator found no valid home for these params and this generator state."""


class GeneratorParams(BaseModel):
    """Knobs of the home generator (units: metres)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    extent_x: tuple[float, float] = (9.0, 14.0)
    extent_y: tuple[float, float] = (7.0, 11.0)
    rooms: tuple[int, int] = (5, 8)
    min_room_side: float = 2.7
    wall_height: float = 2.5
    wall_thickness: float = 0.1
    door_width: tuple[float, float] = (0.9, 1.1)
    extra_door_prob: float = 0.35
    min_carriers: int = 8
    small_objects: tuple[int, int] = (22, 30)
    min_distractor_pairs: int = 3
    carrier_reach: float = 0.8  # a carrier needs a reachable cell this close to its footprint
    robot_radius: float = 0.18


def generate(params: GeneratorParams, rng: np.random.Generator, scene_id: str = "home", seed: int = -1) -> Scene:
    """A new home drawn from ``rng``; ``seed`` is only recorded in the Scene."""
    for _ in range(HOME_TRIES):
        scene = _try_home(params, rng, scene_id, seed)
        if scene is not None:
            return scene
    raise HomeGenerationError(f"no valid home after {HOME_TRIES} attempts; loosen the generator params")


def generate_from_seed(params: GeneratorParams, seed: int, scene_id: str = "home") -> Scene:
    """``generate`` with the generator derived from ``seed`` (DESIGN.md convention 1)."""
    return generate(params, np.random.default_rng(np.random.SeedSequence(seed)), scene_id, seed)


def _try_home(params: GeneratorParams, rng: np.random.Generator, scene_id: str, seed: int) -> Scene | None:
    extent = (round(float(rng.uniform(*params.extent_x)), 2), round(float(rng.uniform(*params.extent_y)), 2))
    rects, splits = _split_rooms(extent, params, rng)
    if len(rects) < params.rooms[0]:
        return None
    rooms = _name_rooms(rects, rng)
    doors = _place_doors(rooms, params, rng)
    walls = _build_walls(extent, splits, doors, params.wall_thickness)
    furniture = _furnish(rooms, doors, params, rng)
    if furniture is None:
        return None
    scene = Scene(
        id=scene_id,
        seed=seed,
        extent=extent,
        wall_height=params.wall_height,
        rooms=rooms,
        doors=doors,
        walls=walls,
        furniture=furniture,
        objects=(),
    )
    scene = _drop_unreachable(scene, params)
    if scene is None or len(scene.carriers) < params.min_carriers:
        return None
    objects = _populate(scene, params, rng)
    return None if objects is None else scene.with_objects(objects)


# ---------------------------------------------------------------- rooms, doors, walls


def _split_rooms(extent, params: GeneratorParams, rng) -> tuple[list[Rect], list[tuple[str, float, float, float]]]:
    """Binary space partition of the footprint; returns room rects and split lines.

    A split line is ("x", c, lo, hi) for the wall x = c from y = lo to hi (or "y", c, lo, hi).
    """
    lo, hi = params.rooms
    target = int(rng.integers(lo, hi + 1))
    target = max(lo, min(target, int(extent[0] * extent[1] // 9.0)))
    rects: list[Rect] = [(0.0, 0.0, extent[0], extent[1])]
    splits = []
    while len(rects) < target:
        splittable = [r for r in rects if max(r[2] - r[0], r[3] - r[1]) >= 2 * params.min_room_side]
        if not splittable:
            break
        rect = max(splittable, key=lambda r: (r[2] - r[0]) * (r[3] - r[1]))
        x0, y0, x1, y1 = rect
        along_x = (x1 - x0) >= (y1 - y0)
        a, b = (x0, x1) if along_x else (y0, y1)
        lo_c = max(a + params.min_room_side, a + 0.35 * (b - a))
        hi_c = min(b - params.min_room_side, a + 0.65 * (b - a))
        c = round(float(rng.uniform(lo_c, hi_c)), 2)
        rects.remove(rect)
        if along_x:
            rects += [(x0, y0, c, y1), (c, y0, x1, y1)]
            splits.append(("x", c, y0, y1))
        else:
            rects += [(x0, y0, x1, c), (x0, c, x1, y1)]
            splits.append(("y", c, x0, x1))
    return sorted(rects), splits


def _name_rooms(rects: list[Rect], rng) -> tuple[Room, ...]:
    """Room types by size: the largest is the living room, the smallest the bathroom."""
    n = len(rects)
    types = list(BASE_ROOMS + EXTRA_ROOMS[: max(0, n - len(BASE_ROOMS))])[:n]
    by_area = sorted(range(n), key=lambda i: -(rects[i][2] - rects[i][0]) * (rects[i][3] - rects[i][1]))
    assigned = {by_area[0]: "living room", by_area[-1]: "bathroom"}
    rest = [t for t in types if t not in ("living room", "bathroom")]
    middle = by_area[1:-1]
    for i, t in zip(middle, [rest[k] for k in rng.permutation(len(rest))]):
        assigned[i] = t
    seen: dict[str, int] = {}
    rooms = []
    for i, rect in enumerate(rects):
        t = assigned[i]
        seen[t] = seen.get(t, 0) + 1
        name = t if seen[t] == 1 else f"{t} {seen[t]}"
        rooms.append(Room(id=f"r{i + 1}", type=t, name=name, bounds=tuple(round(v, 3) for v in rect)))
    return tuple(rooms)


def _shared_edge(a: Room, b: Room) -> tuple[str, float, float, float] | None:
    """The wall segment two rooms share: (axis the wall runs along, line, lo, hi)."""
    ax0, ay0, ax1, ay1 = a.bounds
    bx0, by0, bx1, by1 = b.bounds
    for line_a, line_b, lo, hi, axis in (
        (ax1, bx0, max(ay0, by0), min(ay1, by1), "y"),
        (ax0, bx1, max(ay0, by0), min(ay1, by1), "y"),
        (ay1, by0, max(ax0, bx0), min(ax1, bx1), "x"),
        (ay0, by1, max(ax0, bx0), min(ax1, bx1), "x"),
    ):
        if abs(line_a - line_b) < 1e-6 and hi - lo > 0:
            return axis, line_a, lo, hi
    return None


def _place_doors(rooms: tuple[Room, ...], params: GeneratorParams, rng) -> tuple[Door, ...]:
    """A random spanning tree of the room adjacency graph plus a few extra doors."""
    min_len = params.door_width[1] + 0.8
    edges = [
        (a, b, e)
        for i, a in enumerate(rooms)
        for b in rooms[i + 1 :]
        if (e := _shared_edge(a, b)) is not None and e[3] - e[2] >= min_len
    ]
    order = rng.permutation(len(edges))
    parent = {r.id: r.id for r in rooms}

    def find(x):
        while parent[x] != x:
            x = parent[x]
        return x

    chosen = []
    for k in order:
        a, b, e = edges[k]
        ra, rb = find(a.id), find(b.id)
        if ra != rb:
            parent[ra] = rb
            chosen.append(edges[k])
        elif rng.random() < params.extra_door_prob:
            chosen.append(edges[k])
    if len({find(r.id) for r in rooms}) > 1:
        raise HomeGenerationError("rooms cannot all be connected")  # min_room_side guarantees shared edges
    doors = []
    for a, b, (axis, line, lo, hi) in sorted(chosen, key=lambda t: (t[0].id, t[1].id)):
        width = round(float(rng.uniform(*params.door_width)), 2)
        s = round(float(rng.uniform(lo + 0.4 + width / 2, hi - 0.4 - width / 2)), 3)
        center = (s, line) if axis == "x" else (line, s)
        doors.append(Door(id=f"d{len(doors) + 1}", rooms=(a.id, b.id), center=center, width=width, axis=axis))
    return tuple(doors)


def _door_line_coords(door: Door) -> tuple[float, float]:
    """(coordinate of the wall line, coordinate along the wall) of a door's centre."""
    x, y = door.center
    return (x, y) if door.axis == "y" else (y, x)


def _build_walls(extent, splits, doors: tuple[Door, ...], thickness: float) -> tuple[Wall, ...]:
    """Outer walls plus every split line, with door openings cut out."""
    w, h = extent
    lines = [("x", 0.0, 0.0, h), ("x", w, 0.0, h), ("y", 0.0, 0.0, w), ("y", h, 0.0, w)] + list(splits)
    walls = []
    half = thickness / 2
    for split_axis, c, lo, hi in lines:
        runs_along = "y" if split_axis == "x" else "x"  # a split at x = c is a wall running along y
        cuts = []
        for d in doors:
            line, along = _door_line_coords(d)
            if d.axis == runs_along and abs(line - c) < 1e-6 and lo <= along <= hi:
                cuts.append((along - d.width / 2, along + d.width / 2))
        start = lo - half
        for cut_lo, cut_hi in sorted(cuts) + [(hi + half, hi + half)]:
            if cut_lo - start > 1e-6:
                a, b = round(start, 4), round(cut_lo, 4)
                lo_c, hi_c = round(c - half, 4), round(c + half, 4)
                walls.append(Wall(bounds=(lo_c, a, hi_c, b) if runs_along == "y" else (a, lo_c, b, hi_c)))
            start = cut_hi
    return tuple(walls)


# ---------------------------------------------------------------- furniture


def _overlaps(a: Rect, b: Rect, gap: float) -> bool:
    return a[0] < b[2] + gap and b[0] < a[2] + gap and a[1] < b[3] + gap and b[1] < a[3] + gap


def _door_zones(doors: tuple[Door, ...]) -> list[Rect]:
    """Keep-out rectangles in front of and behind every door."""
    zones = []
    for d in doors:
        x, y = d.center
        half, depth = d.width / 2 + 0.15, 1.0
        zones.append(
            (x - half, y - depth, x + half, y + depth) if d.axis == "x" else (x - depth, y - half, x + depth, y + half)
        )
    return zones


def _furnish(rooms, doors, params: GeneratorParams, rng) -> tuple[Furniture, ...] | None:
    """Furniture of every room; None when a room misses a required piece (a bedroom's bed)."""
    placed: list[Furniture] = []
    keep_out = _door_zones(doors)
    for room in rooms:
        for label, lo, hi in ROOM_FURNITURE[room.type]:
            tries = FURNITURE_TRIES * (4 if lo >= 1 else 1)
            placed_here = 0
            for _ in range(int(rng.integers(lo, hi + 1))):
                piece = _place_piece(FURNITURE[label], room, placed, keep_out, params, rng, len(placed) + 1, tries)
                if piece is not None:
                    placed.append(piece)
                    placed_here += 1
            if placed_here < lo:
                return None
    return tuple(placed)


def _place_piece(kind, room: Room, placed: list[Furniture], keep_out: list[Rect], params, rng, number: int, tries: int):
    """One furniture piece in ``room`` at a free spot, with its support surface, or None."""
    sizes = furniture_sizes(kind)
    inset = params.wall_thickness / 2 + 0.02
    x0, y0, x1, y1 = room.bounds
    ix0, iy0, ix1, iy1 = x0 + inset, y0 + inset, x1 - inset, y1 - inset
    for _ in range(tries):
        width, height, depth = sizes[int(rng.integers(len(sizes)))]
        if kind.placement == "wall":
            side = int(rng.integers(4))  # 0 south wall (faces +y), 1 north, 2 west (faces +x), 3 east
            yaw = (math.pi / 2, -math.pi / 2, 0.0, math.pi)[side]
            sx, sy = (width, depth) if side < 2 else (depth, width)
            if side < 2:
                cx = rng.uniform(ix0 + sx / 2, max(ix0 + sx / 2, ix1 - sx / 2))
                cy = iy0 + sy / 2 if side == 0 else iy1 - sy / 2
            else:
                cy = rng.uniform(iy0 + sy / 2, max(iy0 + sy / 2, iy1 - sy / 2))
                cx = ix0 + sx / 2 if side == 2 else ix1 - sx / 2
            gap = 0.15
        else:
            yaw = float(rng.integers(4)) * math.pi / 2
            quarter = int(round(yaw / (math.pi / 2))) % 2
            sx, sy = (depth, width) if quarter == 0 else (width, depth)
            margin = 0.7
            if ix1 - ix0 < sx + 2 * margin or iy1 - iy0 < sy + 2 * margin:
                continue
            cx = rng.uniform(ix0 + margin + sx / 2, ix1 - margin - sx / 2)
            cy = rng.uniform(iy0 + margin + sy / 2, iy1 - margin - sy / 2)
            gap = 0.6
        rect = (cx - sx / 2, cy - sy / 2, cx + sx / 2, cy + sy / 2)
        if rect[0] < ix0 - 1e-6 or rect[2] > ix1 + 1e-6 or rect[1] < iy0 - 1e-6 or rect[3] > iy1 + 1e-6:
            continue
        if any(_overlaps(rect, z, 0.0) for z in keep_out) or any(_overlaps(rect, f.footprint, gap) for f in placed):
            continue
        center = (round(float(cx), 3), round(float(cy), 3))
        size = (round(sx, 3), round(sy, 3), round(height, 3))
        mesh = kind.meshes[int(rng.integers(len(kind.meshes)))]
        surface = assets.support_surface(mesh, size, yaw, center) if kind.carrier else None
        return Furniture(
            id=f"f{number}",
            kind=kind.label,
            room_id=room.id,
            center=center,
            yaw=round(yaw, 6),
            size=size,
            mesh=mesh,
            surface=surface,
        )
    return None


def _drop_unreachable(scene: Scene, params: GeneratorParams) -> Scene | None:
    """Drop carriers with no reachable cell near them; None if a room is cut off."""
    grid = NavGrid.from_scene(scene, robot_radius=params.robot_radius)
    main = grid.largest_component()
    if grid.unreachable_footprints([r.bounds for r in scene.rooms], within=main, success_distance=0.0):
        return None
    carriers = [f for f in scene.furniture if f.is_carrier]
    cut = {
        carriers[i].id
        for i in grid.unreachable_footprints(
            [f.footprint for f in carriers], within=main, success_distance=params.carrier_reach
        )
    }
    kept = tuple(f for f in scene.furniture if f.id not in cut)
    return replace(scene, furniture=kept)


# ---------------------------------------------------------------- small objects


def _populate(scene: Scene, params: GeneratorParams, rng) -> tuple[SmallObject, ...] | None:
    """Small objects on carriers with ProcTHOR counts, then enough same-category distractors."""
    carriers = scene.carriers
    area = np.array([c.surface.area for c in carriers])
    p_carrier = np.sqrt(area) / np.sqrt(area).sum()
    objects: list[SmallObject] = []
    target = int(rng.integers(params.small_objects[0], params.small_objects[1] + 1))
    for _ in range(target * 4):
        if len(objects) >= target:
            break
        carrier = carriers[int(rng.choice(len(carriers), p=p_carrier))]
        weights = category_weights(carrier)
        if not weights:
            continue
        category = choose(rng, weights)
        colors = SMALL_OBJECTS[category].colors
        obj = new_object(
            f"o{len(objects) + 1}", category, colors[int(rng.integers(len(colors)))], carrier, objects, rng
        )
        if obj is not None:
            objects.append(obj)
    for _ in range(50):
        if _distractor_pairs(objects) >= params.min_distractor_pairs:
            return tuple(objects)
        obj = _add_distractor(objects, carriers, rng)
        if obj is not None:
            objects.append(obj)
    return None


def _distractor_pairs(objects: list[SmallObject]) -> int:
    """Number of categories present in at least two colours."""
    colors: dict[str, set[str]] = {}
    for o in objects:
        colors.setdefault(o.category, set()).add(o.color)
    return sum(len(c) >= 2 for c in colors.values())


def _add_distractor(objects: list[SmallObject], carriers, rng) -> SmallObject | None:
    """A same-category, other-colour instance of a category that has only one colour so far."""
    single = sorted(
        {
            o.category
            for o in objects
            if len({p.color for p in objects if p.category == o.category}) == 1
            and len(SMALL_OBJECTS[o.category].colors) > 1
        }
    )
    if not single:
        return None
    category = single[int(rng.integers(len(single)))]
    used = {o.color for o in objects if o.category == category}
    colors = [c for c in SMALL_OBJECTS[category].colors if c not in used]
    hosts = [c for c in carriers if category in category_weights(c)]
    if not hosts:
        return None
    carrier = hosts[int(rng.integers(len(hosts)))]
    return new_object(f"o{len(objects) + 1}", category, colors[int(rng.integers(len(colors)))], carrier, objects, rng)
