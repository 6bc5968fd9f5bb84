"""Meshes of everything the renderer draws, as plain arrays (no renderer import here).

Furniture comes from the Kenney furniture kit (CC0 GLBs, ``openin_bench/data/kenney``), small
objects are procedural trimesh models, the structure (floors, walls, door frames) is boxes.
Every mesh is returned as a few ``MeshPart``s, one per material colour, because render cost
follows the number of render shapes (DESIGN.md section 5).

Kenney models are Y-up with their FRONT toward +z (a sofa's backrest, a bed's headboard and a
toilet's tank are at -z; drawer handles, doors and the fridge handle at +z). They are turned
into a z-up "canonical" frame whose front is +x (glb z -> x, glb x -> y, glb y -> z), then
yawed, so ``Furniture.yaw`` is the direction the front faces (types.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np
import trimesh

from ..types import Furniture, Rect, Scene, SmallObject, Surface, Vec2, Vec3
from .colors import CEILING_COLOR, DOOR_FRAME_COLOR, FLOOR_FINISHES, OBJECT_COLORS, WALL_FINISHES

RGBA = tuple[float, float, float, float]


@dataclass(frozen=True, eq=False)
class MeshPart:
    """Triangles of one material colour: vertices (N, 3) float32, faces (M, 3) int32, linear RGBA."""

    vertices: np.ndarray
    faces: np.ndarray
    rgba: RGBA


def _part(meshes: list[trimesh.Trimesh], rgba: RGBA) -> MeshPart:
    """Concatenate meshes into one read-only part."""
    vertices, faces, offset = [], [], 0
    for m in meshes:
        vertices.append(np.asarray(m.vertices, dtype=np.float32))
        faces.append(np.asarray(m.faces, dtype=np.int32) + offset)
        offset += len(m.vertices)
    part = MeshPart(np.concatenate(vertices), np.concatenate(faces), tuple(float(c) for c in rgba))
    part.vertices.flags.writeable = False
    part.faces.flags.writeable = False
    return part


def _group(items: list[tuple[trimesh.Trimesh, RGBA]]) -> tuple[MeshPart, ...]:
    """One part per distinct colour, in first-seen order."""
    by_color: dict[RGBA, list[trimesh.Trimesh]] = {}
    for mesh, rgba in items:
        by_color.setdefault(tuple(rgba), []).append(mesh)
    return tuple(_part(meshes, rgba) for rgba, meshes in by_color.items())


def _quarter_turns(yaw: float) -> int:
    """``yaw`` as a number of quarter turns in 0..3; furniture yaws are multiples of pi/2."""
    k = yaw / (math.pi / 2)
    if abs(k - round(k)) > 1e-3:
        raise ValueError(f"furniture yaw must be a multiple of pi/2, got {yaw}")
    return int(round(k)) % 4


def _rotate_quarter(xy: np.ndarray, k: int) -> np.ndarray:
    """Rotate (..., 2) points by k quarter turns counter-clockwise, exactly."""
    c, s = ((1, 0), (0, 1), (-1, 0), (0, -1))[k]
    return np.stack([c * xy[..., 0] - s * xy[..., 1], s * xy[..., 0] + c * xy[..., 1]], axis=-1)


def _canonical_size(size: Vec3, k: int) -> Vec3:
    """Extents in the canonical (front +x) frame of a piece whose world extents are ``size``."""
    return (size[0], size[1], size[2]) if k % 2 == 0 else (size[1], size[0], size[2])


# ---------------------------------------------------------------- furniture

_DEFAULT_KENNEY_RGBA = (0.8, 0.8, 0.8, 1.0)  # Kenney's "_defaultMat" (no colour): light porcelain grey
_GLB_TO_CANONICAL = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # rows: x<-z, y<-x, z<-y


def _kenney_rgba(material) -> RGBA:
    """Linear opaque RGBA of a Kenney material: its sRGB factor decoded (glass made opaque)."""
    factor = getattr(material, "baseColorFactor", None)
    if factor is None:
        return _DEFAULT_KENNEY_RGBA
    srgb = np.asarray(factor[:3], dtype=np.float64) / 255.0
    r, g, b = (srgb**2.2).round(4)
    return (float(r), float(g), float(b), 1.0)


@lru_cache(maxsize=None)
def _kenney_unit(mesh: str) -> tuple[MeshPart, ...]:
    """A Kenney model in the canonical frame, scaled to the unit box [-.5, .5]^2 x [0, 1]."""
    path = resources.files("openin_bench.data").joinpath("kenney", f"{mesh}.glb")
    with resources.as_file(path) as file:
        scene = trimesh.load(file, force="scene")
    items = []
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        geometry = scene.geometry[name].copy()
        geometry.apply_transform(transform)
        geometry.vertices = geometry.vertices @ _GLB_TO_CANONICAL.T
        items.append((geometry, _kenney_rgba(geometry.visual.material)))
    lo = np.min([m.bounds[0] for m, _ in items], axis=0)
    hi = np.max([m.bounds[1] for m, _ in items], axis=0)
    for m, _ in items:
        m.vertices = (m.vertices - lo) / (hi - lo) - (0.5, 0.5, 0.0)
    return _group(items)


def _scaled(unit: MeshPart, canonical_size: Vec3, k: int) -> np.ndarray:
    """Vertices of a unit-box part scaled to ``canonical_size`` and turned by k quarter turns."""
    v = unit.vertices * np.asarray(canonical_size, dtype=np.float32)
    v[:, :2] = _rotate_quarter(v[:, :2], k)
    return v


@lru_cache(maxsize=4096)
def _furniture_parts(mesh: str, size: Vec3, yaw: float) -> tuple[MeshPart, ...]:
    k = _quarter_turns(yaw)
    canonical = _canonical_size(size, k)
    parts = []
    for unit in _kenney_unit(mesh):
        part = MeshPart(_scaled(unit, canonical, k), unit.faces, unit.rgba)
        part.vertices.flags.writeable = False
        parts.append(part)
    return tuple(parts)


def furniture_parts(f: Furniture) -> list[MeshPart]:
    """The piece's mesh, front toward ``f.yaw``, bounding box exactly ``f.size``.

    Frame: origin at the footprint centre on the floor (z = 0 at the bottom), world axes;
    the renderer places it at ``(f.center, 0)``.
    """
    return list(_furniture_parts(f.mesh, tuple(f.size), f.yaw))


# ---------------------------------------------------------------- support surfaces

SURFACE_CELL = 0.02  # m, ray grid spacing (at most)
SURFACE_TOLERANCE = 0.015  # m, heights within this band count as one flat surface
SURFACE_MARGIN = 0.03  # m, shrink of the rectangle on every side
MIN_SURFACE_AREA = 0.04  # m^2, smaller flat areas are no support surface


def _height_map(mesh: str, canonical: Vec3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First-hit heights of vertical rays cast from above through the centres of a grid of cells
    over the footprint (nan where a ray misses), canonical frame.

    A vertical ray's first hit is the highest triangle over its point, so the rays are cast by
    rasterising every triangle's footprint into a max-height map (vectorised, exact).
    Returns (heights (ny, nx), cell edges along x, cell edges along y).
    """
    sx, sy, _ = canonical
    nx, ny = max(1, math.ceil(sx / SURFACE_CELL)), max(1, math.ceil(sy / SURFACE_CELL))
    ex, ey = np.linspace(-sx / 2, sx / 2, nx + 1), np.linspace(-sy / 2, sy / 2, ny + 1)
    dx, dy = sx / nx, sy / ny
    tris = np.concatenate([_scaled(u, canonical, 0).astype(np.float64)[u.faces] for u in _kenney_unit(mesh)])
    a, e1, e2 = tris[:, 0], tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    det = e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1]
    keep = np.abs(det) > 1e-12  # vertical faces are never hit by a vertical ray
    tris, a, e1, e2, det = tris[keep], a[keep], e1[keep], e2[keep], det[keep]
    # cell index ranges (inclusive) whose centres fall inside each triangle's bounding box
    i0 = np.clip(np.ceil((tris[:, :, 0].min(1) + sx / 2) / dx - 0.5), 0, nx).astype(np.int64)
    i1 = np.clip(np.floor((tris[:, :, 0].max(1) + sx / 2) / dx - 0.5), -1, nx - 1).astype(np.int64)
    j0 = np.clip(np.ceil((tris[:, :, 1].min(1) + sy / 2) / dy - 0.5), 0, ny).astype(np.int64)
    j1 = np.clip(np.floor((tris[:, :, 1].max(1) + sy / 2) / dy - 0.5), -1, ny - 1).astype(np.int64)
    ni, nj = np.maximum(i1 - i0 + 1, 0), np.maximum(j1 - j0 + 1, 0)
    counts = ni * nj
    t = np.repeat(np.arange(len(tris)), counts)
    offset = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    i, j = i0[t] + offset % ni[t], j0[t] + offset // ni[t]
    px, py = -sx / 2 + (i + 0.5) * dx - a[t, 0], -sy / 2 + (j + 0.5) * dy - a[t, 1]
    u = (px * e2[t, 1] - e2[t, 0] * py) / det[t]
    w = (e1[t, 0] * py - px * e1[t, 1]) / det[t]
    inside = (u >= -1e-9) & (w >= -1e-9) & (u + w <= 1 + 1e-9)
    z = a[t, 2] + u * e1[t, 2] + w * e2[t, 2]
    heights = np.full(nx * ny, -np.inf)
    np.maximum.at(heights, (j * nx + i)[inside], z[inside])
    heights[np.isinf(heights)] = np.nan
    return heights.reshape(ny, nx), ex, ey


def _largest_rectangle(mask: np.ndarray) -> tuple[int, int, int, int]:
    """(row0, col0, row1, col1), exclusive ends, of the largest all-True rectangle (histogram method)."""
    best, best_area = (0, 0, 0, 0), 0
    run = np.zeros(mask.shape[1] + 1, dtype=np.int64)  # trailing 0 flushes the stack
    for r, row in enumerate(mask):
        run[:-1] = np.where(row, run[:-1] + 1, 0)
        hs = run.tolist()
        stack: list[int] = []
        for c, h in enumerate(hs):
            while stack and hs[stack[-1]] >= h:
                height = hs[stack.pop()]
                left = stack[-1] + 1 if stack else 0
                if height * (c - left) > best_area:
                    best_area, best = height * (c - left), (r - height + 1, left, r + 1, c)
            stack.append(c)
    return best


@lru_cache(maxsize=4096)
def _canonical_surface(mesh: str, canonical: Vec3) -> tuple[float, Rect] | None:
    """(z, rect) of the support surface in the canonical frame, or None."""
    heights, ex, ey = _height_map(mesh, canonical)
    valid = np.sort(heights[~np.isnan(heights)])
    if valid.size == 0:
        return None
    counts = np.searchsorted(valid, valid + SURFACE_TOLERANCE, side="right") - np.arange(valid.size)
    base = valid[int(np.argmax(counts))]
    with np.errstate(invalid="ignore"):
        mask = (heights >= base) & (heights <= base + SURFACE_TOLERANCE)
    r0, c0, r1, c1 = _largest_rectangle(mask)
    rect = (ex[c0] + SURFACE_MARGIN, ey[r0] + SURFACE_MARGIN, ex[c1] - SURFACE_MARGIN, ey[r1] - SURFACE_MARGIN)
    if (rect[2] - rect[0]) * (rect[3] - rect[1]) < MIN_SURFACE_AREA or rect[2] <= rect[0]:
        return None
    z = float(np.max(heights[r0:r1, c0:c1]))
    return round(z, 4), tuple(round(float(v), 4) for v in rect)


def support_surface(mesh: str, size: Vec3, yaw: float, center: Vec2) -> Surface | None:
    """Where small objects can stand on a piece, in world coordinates, or None.

    Vertical rays from above on a <= 2 cm grid over the rescaled mesh; the first-hit height
    band (1.5 cm) covering the most cells is the support height (a sofa's seat, not its back;
    a bed's mattress, not its pillows); the largest rectangle of cells in that band, shrunk by
    3 cm, is the surface. None below 0.04 m^2. Cached per (mesh, size) in the canonical frame.
    """
    k = _quarter_turns(yaw)
    found = _canonical_surface(mesh, _canonical_size(tuple(size), k))
    if found is None:
        return None
    z, (x0, y0, x1, y1) = found
    corners = _rotate_quarter(np.array([[x0, y0], [x1, y1]]), k)
    (ax, ay), (bx, by) = corners
    cx, cy = center
    bounds = (min(ax, bx) + cx, min(ay, by) + cy, max(ax, bx) + cx, max(ay, by) + cy)
    return Surface(z=z, bounds=tuple(round(float(v), 4) for v in bounds))


# ---------------------------------------------------------------- small objects
# Each builder draws its category in nominal units with realistic proportions; the result is
# then fitted to the object's size.

BODY, ACCENT = "body", "accent"  # roles: the object colour, a detail colour contrasting with it
_DARK = (0.03, 0.03, 0.035, 1.0)
_SCREEN = (0.02, 0.03, 0.06, 1.0)
_PAPER = (0.90, 0.88, 0.78, 1.0)
_METAL = (0.55, 0.56, 0.58, 1.0)
_TERRACOTTA = (0.55, 0.20, 0.08, 1.0)
_SOIL = (0.12, 0.07, 0.03, 1.0)
_POWER = (0.80, 0.05, 0.05, 1.0)
_ROUND = 20  # sections of revolved shapes

Piece = tuple[trimesh.Trimesh, "str | RGBA"]


def _box(lo, hi, role, transform=None) -> Piece:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    box = trimesh.creation.box(extents=hi - lo, transform=trimesh.transformations.translation_matrix((lo + hi) / 2))
    if transform is not None:
        box.apply_transform(transform)
    return box, role


def _revolved(profile, role) -> Piece:
    """A surface of revolution about z from (radius, z) points running axis -> rim -> axis."""
    return trimesh.creation.revolve(np.asarray(profile, float), sections=_ROUND), role


def _cylinder(radius, z0, z1, role, transform=None) -> Piece:
    cyl = trimesh.creation.cylinder(
        radius, z1 - z0, sections=_ROUND, transform=trimesh.transformations.translation_matrix((0, 0, (z0 + z1) / 2))
    )
    if transform is not None:
        cyl.apply_transform(transform)
    return cyl, role


def _ellipsoid(center, radii, role) -> Piece:
    sphere = trimesh.creation.icosphere(subdivisions=1)
    sphere.vertices = sphere.vertices * radii + center
    return sphere, role


def _accent(rgba: RGBA) -> RGBA:
    """A detail colour that stands out from a body colour: dark on light bodies, light on dark."""
    return _DARK if 0.2126 * rgba[0] + 0.7152 * rgba[1] + 0.0722 * rgba[2] > 0.25 else (0.75, 0.75, 0.75, 1.0)


_ABOUT_X = trimesh.transformations.rotation_matrix(math.pi / 2, (1, 0, 0))
_ABOUT_Y = trimesh.transformations.rotation_matrix(math.pi / 2, (0, 1, 0))


def _cup() -> list[Piece]:
    return [_revolved([(0, 0), (0.36, 0), (0.5, 1.1), (0.46, 1.1), (0.33, 0.06), (0, 0.06)], BODY)]


def _mug() -> list[Piece]:
    handle = trimesh.creation.torus(0.24, 0.06, major_sections=16, minor_sections=8)
    handle.apply_transform(trimesh.transformations.translation_matrix((0.5, 0, 0.5)) @ _ABOUT_X)
    return [_revolved([(0, 0), (0.5, 0), (0.5, 1), (0.45, 1), (0.45, 0.07), (0, 0.07)], BODY), (handle, ACCENT)]


def _bowl() -> list[Piece]:
    angles = np.linspace(-math.pi / 2, 0, 9)[2:]
    outer = [(0.5 * math.cos(a), 0.5 + 0.5 * math.sin(a)) for a in angles]
    inner = [(0.46 * math.cos(a), 0.5 + 0.44 * math.sin(a)) for a in angles[::-1]]
    return [_revolved([(0, 0), (0.19, 0)] + outer + inner + [(0, 0.06)], BODY)]


def _bottle() -> list[Piece]:
    body = [(0, 0), (0.5, 0), (0.5, 1.6), (0.42, 1.85), (0.2, 2.05), (0.17, 2.5), (0, 2.5)]
    return [_revolved(body, BODY), _cylinder(0.2, 2.5, 2.75, _DARK)]


def _vase() -> list[Piece]:
    outer = [(0, 0), (0.32, 0), (0.45, 0.25), (0.5, 0.55), (0.42, 0.9), (0.25, 1.2), (0.22, 1.35), (0.3, 1.5)]
    return [_revolved(outer + [(0.26, 1.5), (0.18, 1.38), (0, 1.38)], BODY)]


def _book() -> list[Piece]:
    return [
        _box((-0.5, -0.36, 0), (0.5, 0.36, 0.02), BODY),
        _box((-0.5, -0.36, 0.13), (0.5, 0.36, 0.15), BODY),
        _box((-0.5, -0.36, 0), (0.5, -0.34, 0.15), BODY),
        _box((-0.485, -0.34, 0.02), (0.485, 0.35, 0.13), _PAPER),
    ]


def _clock() -> list[Piece]:
    hour = trimesh.transformations.rotation_matrix(0.5, (1, 0, 0))
    return [
        _cylinder(0.45, -0.2, 0.15, BODY, trimesh.transformations.translation_matrix((0, 0, 0.55)) @ _ABOUT_Y),
        _box((-0.1, -0.3, 0), (0.05, -0.18, 0.15), BODY),
        _box((-0.1, 0.18, 0), (0.05, 0.3, 0.15), BODY),
        _cylinder(0.37, 0.15, 0.17, _PAPER, trimesh.transformations.translation_matrix((0, 0, 0.55)) @ _ABOUT_Y),
        _box((0.17, -0.02, 0.55), (0.19, 0.02, 0.85), _DARK),
        _box(
            (0.17, -0.02, -0.02),
            (0.19, 0.02, 0.2),
            _DARK,
            trimesh.transformations.translation_matrix((0, 0, 0.55)) @ hour @ _ABOUT_X,
        ),
    ]


def _remote() -> list[Piece]:
    buttons = [
        _box((x - 0.035, y - 0.04, 0.1), (x + 0.035, y + 0.04, 0.13), ACCENT)
        for x in (-0.25, -0.1, 0.05, 0.2)
        for y in (-0.07, 0.07)
    ]
    return [
        _box((-0.5, -0.14, 0), (0.5, 0.14, 0.1), BODY),
        _box((0.33, -0.05, 0.1), (0.42, 0.05, 0.13), _POWER),
    ] + buttons


def _laptop() -> list[Piece]:
    lid = trimesh.transformations.translation_matrix((-0.5, 0, 0.05)) @ trimesh.transformations.rotation_matrix(
        -0.26, (0, 1, 0)
    )
    return [
        _box((-0.5, -0.5, 0), (0.5, 0.5, 0.05), BODY),
        _box((-0.3, -0.42, 0.05), (0.35, 0.42, 0.055), _DARK),
        _box((0, -0.5, 0), (0.04, 0.5, 0.9), BODY, lid),
        _box((0.04, -0.44, 0.06), (0.045, 0.44, 0.84), _SCREEN, lid),
    ]


def _plant() -> list[Piece]:
    pot = _revolved([(0, 0), (0.3, 0), (0.4, 0.45), (0, 0.45)], _TERRACOTTA)
    leaves = [_ellipsoid((0, 0, 0.8), (0.32, 0.32, 0.35), BODY)] + [
        _ellipsoid((0.22 * math.cos(a), 0.22 * math.sin(a), 0.75), (0.22, 0.22, 0.3), BODY)
        for a in np.arange(5) * 2 * math.pi / 5
    ]
    return [pot, _cylinder(0.37, 0.43, 0.47, _SOIL)] + leaves + [_ellipsoid((0, 0, 1.1), (0.15, 0.15, 0.25), BODY)]


def _phone() -> list[Piece]:
    return [_box((-0.5, -0.24, 0), (0.5, 0.24, 0.08), BODY), _box((-0.45, -0.21, 0.08), (0.45, 0.21, 0.09), _SCREEN)]


def _keys() -> list[Piece]:
    ring = trimesh.creation.torus(0.14, 0.025, major_sections=16, minor_sections=6)
    ring.apply_transform(trimesh.transformations.translation_matrix((-0.32, 0, 0.025)))
    keys = []
    for angle in (-0.3, 0.25):
        turn = trimesh.transformations.rotation_matrix(angle, (0, 0, 1), point=(-0.2, 0, 0))
        keys += [
            _box((-0.22, -0.09, 0), (0.05, 0.09, 0.04), BODY, turn),
            _box((0.05, -0.035, 0), (0.5, 0.035, 0.03), BODY, turn),
            _box((0.3, 0.035, 0), (0.45, 0.07, 0.03), BODY, turn),
        ]
    return [(ring, _METAL)] + keys


_OBJECT_BUILDERS = {
    "cup": _cup,
    "mug": _mug,
    "bowl": _bowl,
    "bottle": _bottle,
    "vase": _vase,
    "book": _book,
    "clock": _clock,
    "remote": _remote,
    "laptop": _laptop,
    "plant": _plant,
    "phone": _phone,
    "keys": _keys,
}


@lru_cache(maxsize=1024)
def _object_geometry(mesh: str, size: Vec3) -> tuple[Piece, ...]:
    """A category's pieces fitted to ``size``: bounding box [-l/2, l/2] x [-w/2, w/2] x [0, h]."""
    if mesh not in _OBJECT_BUILDERS:
        raise ValueError(f"no small-object mesh {mesh!r}; known: {', '.join(_OBJECT_BUILDERS)}")
    pieces = _OBJECT_BUILDERS[mesh]()
    lo = np.min([m.bounds[0] for m, _ in pieces], axis=0)
    hi = np.max([m.bounds[1] for m, _ in pieces], axis=0)
    scale = np.asarray(size, float) / (hi - lo)
    for m, _ in pieces:
        m.vertices = (m.vertices - lo) * scale - (size[0] / 2, size[1] / 2, 0.0)
    return tuple(pieces)


@lru_cache(maxsize=4096)
def _object_parts(mesh: str, size: Vec3, color: str) -> tuple[MeshPart, ...]:
    body = OBJECT_COLORS[color]
    roles = {BODY: body, ACCENT: _accent(body)}
    return _group([(m, roles.get(role, role)) for m, role in _object_geometry(mesh, size)])


def small_object_parts(obj: SmallObject) -> list[MeshPart]:
    """Procedural mesh of a small object in its local frame (origin at the bottom centre, z up,
    un-rotated), filling ``obj.size``; the body in the object's colour, details in others."""
    return list(_object_parts(obj.mesh, tuple(obj.size), obj.color))


# ---------------------------------------------------------------- structure

DOOR_HEIGHT = 2.1  # m, top of every door opening
_FRAME = 0.05  # m, width of jambs and lintel
_FLOOR_DEPTH = 0.05  # m, floor slabs reach this far below z = 0


def _slab(rect: Rect, z0: float, z1: float) -> trimesh.Trimesh:
    x0, y0, x1, y1 = rect
    return _box((x0, y0, z0), (x1, y1, z1), None)[0]


def _door_pieces(scene: Scene, door, wall_color: RGBA) -> list[tuple[trimesh.Trimesh, RGBA]]:
    """Jambs and lintel (frame colour) around one door opening and the wall above it.

    The wall slabs beside the opening give its thickness (walls are cut full height).
    """
    along = 0 if door.axis == "x" else 1  # index of the coordinate running along the wall
    cx, cy = door.center
    half = door.width / 2
    beside = [(cx + s * (half + 0.01), cy) if along == 0 else (cx, cy + s * (half + 0.01)) for s in (-1, 1)]
    across = next(
        (
            (w.bounds[1 - along], w.bounds[3 - along])
            for w in scene.walls
            for x, y in beside
            if w.bounds[0] <= x <= w.bounds[2] and w.bounds[1] <= y <= w.bounds[3]
        ),
        ((cy, cx)[along] - 0.05, (cy, cx)[along] + 0.05),
    )
    mid = door.center[along]

    def rect(a0: float, a1: float, grow: float) -> Rect:
        b0, b1 = across[0] - grow, across[1] + grow
        return (a0, b0, a1, b1) if along == 0 else (b0, a0, b1, a1)

    # trims stand 1 cm proud of the wall faces and 5 mm into the opening (no coplanar faces)
    pieces = [
        (_slab(rect(mid - half - _FRAME, mid - half + 0.005, 0.01), 0.0, DOOR_HEIGHT), DOOR_FRAME_COLOR),
        (_slab(rect(mid + half - 0.005, mid + half + _FRAME, 0.01), 0.0, DOOR_HEIGHT), DOOR_FRAME_COLOR),
        (
            _slab(rect(mid - half - _FRAME, mid + half + _FRAME, 0.01), DOOR_HEIGHT - 0.005, DOOR_HEIGHT + _FRAME),
            DOOR_FRAME_COLOR,
        ),
    ]
    if scene.wall_height > DOOR_HEIGHT:
        pieces.append((_slab(rect(mid - half, mid + half, 0.0), DOOR_HEIGHT, scene.wall_height), wall_color))
    return pieces


def home_finishes(scene: Scene) -> tuple[dict[str, RGBA], RGBA]:
    """(floor colour per room id, wall colour): drawn from the finishes by the home's seed,
    independent of room types, so a floor does not name its room."""
    rng = np.random.default_rng(np.random.SeedSequence([scene.seed, 0xF1002]))
    floors = rng.integers(len(FLOOR_FINISHES), size=len(scene.rooms))
    wall = WALL_FINISHES[int(rng.integers(len(WALL_FINISHES)))]
    return {room.id: FLOOR_FINISHES[int(k)] for room, k in zip(scene.rooms, floors)}, wall


def structure_parts(scene: Scene) -> list[MeshPart]:
    """Floors (a finish per room), walls (one paint per home), ceilings and door frames, one part per colour."""
    floors, wall = home_finishes(scene)
    items = [(_slab(room.bounds, -_FLOOR_DEPTH, 0.0), floors[room.id]) for room in scene.rooms]
    items += [
        (_slab(room.bounds, scene.wall_height, scene.wall_height + _FLOOR_DEPTH), CEILING_COLOR) for room in scene.rooms
    ]
    items += [(_slab(w.bounds, 0.0, scene.wall_height), wall) for w in scene.walls]
    for door in scene.doors:
        items += _door_pieces(scene, door, wall)
    return list(_group(items))
