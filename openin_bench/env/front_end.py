"""What the simulated detector is told about a home (harness side: it reads the ``Scene``).

Per scene id: the category, a colour named from what the mesh shows, a material, the
position (the detector's errors persist per view bin around it) and the colours the category
comes in. Furniture gets its real material per kind (a fabric sofa, a metal fridge, a stone
counter), drawn per piece from the kinds a person would see, independent of whether it is a
carrier, so no caption word but the label itself tells a carrier. The phantoms (false
positives) are side silhouettes of the categories present in the home at their real size.
"""

from __future__ import annotations

import math
import zlib
from functools import lru_cache

import numpy as np

from ..jit import compiled
from ..perception.colornames import name_linear_rgb
from ..perception.detector import FrontEnd, ObjectFacts, Phantom, PhantomView
from ..scenes.assets import furniture_parts, small_object_parts
from ..scenes.catalog import SMALL_OBJECTS
from ..types import CameraConfig, Furniture, Scene, SmallObject

OBJECT_MATERIALS = {
    "cup": "ceramic",
    "mug": "ceramic",
    "bowl": "ceramic",
    "vase": "ceramic",
    "bottle": "glass",
    "book": "paper",
    "clock": "plastic",
    "remote": "plastic",
    "laptop": "metal",
    "plant": "potted",
    "phone": "plastic",
    "keys": "metal",
}
# What each furniture kind is made of, as a captioner would call it; one is drawn per piece.
# Carriers and the rest draw from the same six words, so a material never tells a carrier.
FURNITURE_MATERIALS = {
    "sofa": ("fabric",),
    "armchair": ("fabric", "wooden"),
    "coffee table": ("wooden", "glass", "stone"),
    "side table": ("wooden", "metal"),
    "tv stand": ("wooden", "metal"),
    "shelf": ("wooden", "metal"),
    "dining table": ("wooden", "glass"),
    "counter": ("stone", "wooden", "ceramic"),
    "kitchen island": ("stone", "wooden"),
    "desk": ("wooden", "metal"),
    "bed": ("fabric", "wooden"),
    "nightstand": ("wooden",),
    "dresser": ("wooden",),
    "bathroom cabinet": ("wooden", "ceramic"),
    "fridge": ("metal",),
    "stove": ("metal",),
    "toilet": ("ceramic",),
    "bathtub": ("ceramic", "stone"),
    "sink": ("ceramic", "stone", "metal"),
    "chair": ("wooden", "metal", "fabric"),
    "floor lamp": ("metal", "glass", "fabric"),
    "plant pot": ("ceramic", "stone", "wooden"),
}
SILHOUETTE_PX = 32  # side of the raster a phantom's silhouette is drawn in
PHANTOM_ELEVATIONS = (0.0, 15.0, 30.0, 45.0)  # degrees above the horizontal a phantom is seen from
PHANTOM_AZIMUTHS = (0.0, 45.0, 90.0, 135.0)  # degrees around it (silhouettes repeat past 180)


def front_end(scene: Scene, objects: tuple[SmallObject, ...], camera: CameraConfig) -> FrontEnd:
    """The detector's view of ``scene`` with ``objects`` placed (survey or episode placement)."""
    facts = {f.id: _furniture_facts(scene.seed, f) for f in scene.furniture}
    facts.update(
        {
            o.id: ObjectFacts(
                o.category,
                o.color,
                OBJECT_MATERIALS.get(o.category),
                False,
                (o.position[0], o.position[1], o.position[2] + o.size[2] / 2),
                SMALL_OBJECTS[o.category].colors if o.category in SMALL_OBJECTS else (),
            )
            for o in objects
        }
    )
    return FrontEnd(facts, camera, phantoms(scene))


def _furniture_facts(seed: int, f: Furniture) -> ObjectFacts:
    choices = FURNITURE_MATERIALS.get(f.kind, ("wooden",))
    material = choices[zlib.crc32(f"{seed}:{f.id}".encode()) % len(choices)]
    return ObjectFacts(
        f.kind,
        _mesh_color(f.mesh, tuple(f.size), f.yaw),
        material,
        f.is_carrier,
        (f.center[0], f.center[1], f.size[2] / 2),
    )


@lru_cache(maxsize=512)
def _mesh_color(mesh: str, size: tuple, yaw: float) -> str:
    """The basic colour term of the mesh's largest-area material."""
    parts = furniture_parts(Furniture("f", "", "", (0.0, 0.0), yaw, size, mesh))
    return name_linear_rgb(max(parts, key=lambda p: _triangle_areas(p.vertices[p.faces]).sum()).rgba)


def _triangle_areas(corners: np.ndarray) -> np.ndarray:
    """Areas of (M, 3, 2) or (M, 3, 3) triangles."""
    u, v = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    if corners.shape[2] == 2:
        return 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
    return 0.5 * np.linalg.norm(np.cross(u, v), axis=1)


def phantoms(scene: Scene) -> tuple[Phantom, ...]:
    """One phantom per small-object category of the home (survey placement), in sorted order."""
    first = {}
    for o in scene.objects:
        first.setdefault(o.category, o)
    return tuple(_phantom(o.mesh, tuple(o.size), o.category) for _, o in sorted(first.items()))


@lru_cache(maxsize=256)
def _phantom(mesh: str, size: tuple, category: str) -> Phantom:
    obj = SmallObject("phantom", category, "grey", size, mesh, "", (0.0, 0.0, 0.0), 0.0)
    colors = SMALL_OBJECTS[category].colors if category in SMALL_OBJECTS else ()
    parts = small_object_parts(obj)
    views = tuple(silhouette_view(parts, e, a) for e in PHANTOM_ELEVATIONS for a in PHANTOM_AZIMUTHS)
    return Phantom(category, colors, OBJECT_MATERIALS.get(category), views)


def silhouette_view(parts, elevation_deg: float, azimuth_deg: float, px: int = SILHOUETTE_PX) -> PhantomView:
    """The parts' outline seen (orthographically) from ``elevation_deg`` above the horizontal
    and ``azimuth_deg`` around z: a (px, px) raster and its metric width and height."""
    e, a = np.radians(elevation_deg), np.radians(azimuth_deg)
    right = np.array([-np.sin(a), np.cos(a), 0.0])
    up = np.array([-np.sin(e) * np.cos(a), -np.sin(e) * np.sin(a), np.cos(e)])
    corners = np.concatenate([p.vertices[p.faces] for p in parts]).astype(np.float64)
    tris = np.stack([corners @ right, corners @ up], axis=-1)
    tris = tris[_triangle_areas(tris) > 1e-12]  # edge-on faces cover nothing
    lo, hi = tris.reshape(-1, 2).min(0), tris.reshape(-1, 2).max(0)
    size = tuple(float(v) for v in np.maximum(hi - lo, 1e-3))
    return PhantomView(elevation_deg, size, _raster((tris - lo) / np.maximum(hi - lo, 1e-9) * px, px))


def _raster(tris: np.ndarray, px: int) -> np.ndarray:
    """(px, px) bool: pixel centres inside any of the (M, 3, 2) triangles, row 0 at the top."""
    return raster_triangles(np.ascontiguousarray(tris, np.float64), px)[::-1]


@compiled
def raster_triangles(tris: np.ndarray, px: int) -> np.ndarray:
    """(px, px) bool, row 0 at the bottom: the pixel centres (x + 0.5, y + 0.5) inside or on an edge
    of any of the (M, 3, 2) triangles (its three edge functions not of both signs). Each triangle
    tests the pixels of its bounding box grown by a pixel only: outside it every point has edge
    functions of both signs, far beyond rounding."""
    inside = np.zeros((px, px), np.bool_)
    for t in range(tris.shape[0]):
        ax, ay, bx, by, cx, cy = (
            tris[t, 0, 0],
            tris[t, 0, 1],
            tris[t, 1, 0],
            tris[t, 1, 1],
            tris[t, 2, 0],
            tris[t, 2, 1],
        )
        x0, x1 = max(int(math.floor(min(ax, bx, cx))) - 1, 0), min(int(math.ceil(max(ax, bx, cx))) + 1, px)
        y0, y1 = max(int(math.floor(min(ay, by, cy))) - 1, 0), min(int(math.ceil(max(ay, by, cy))) + 1, px)
        for gy in range(y0, y1):
            qy = gy + 0.5
            for gx in range(x0, x1):
                if inside[gy, gx]:
                    continue
                qx = gx + 0.5
                d1 = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax)
                d2 = (cx - bx) * (qy - by) - (cy - by) * (qx - bx)
                d3 = (ax - cx) * (qy - cy) - (ay - cy) * (qx - cx)
                negative = d1 < 0 or d2 < 0 or d3 < 0
                positive = d1 > 0 or d2 > 0 or d3 > 0
                if not (negative and positive):
                    inside[gy, gx] = True
    return inside
