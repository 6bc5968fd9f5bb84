"""Meshes: Kenney furniture fitted to its size and facing its yaw, support surfaces, small objects."""

import math
from importlib import resources

import numpy as np
import pytest

from openin_bench.scenes.assets import furniture_parts, small_object_parts, support_surface
from openin_bench.scenes.catalog import SMALL_OBJECTS
from openin_bench.scenes.colors import OBJECT_COLORS
from openin_bench.types import Furniture, SmallObject

YAWS = (0.0, math.pi / 2, math.pi, -math.pi / 2)
KENNEY = sorted(
    p.name[:-4] for p in resources.files("openin_bench.data").joinpath("kenney").iterdir() if p.name.endswith(".glb")
)


def _vertices(parts) -> np.ndarray:
    return np.concatenate([p.vertices for p in parts])


@pytest.mark.parametrize("mesh", KENNEY)
def test_furniture_bounding_box_is_size_for_every_yaw(mesh):
    for yaw in YAWS:
        size = (0.9, 1.7, 0.8) if round(yaw / (math.pi / 2)) % 2 else (1.7, 0.9, 0.8)
        v = _vertices(furniture_parts(Furniture("f1", "x", "r1", (3.0, 1.0), yaw, size, mesh)))
        lo, hi = v.min(axis=0), v.max(axis=0)
        np.testing.assert_allclose(hi - lo, size, atol=1e-3)
        np.testing.assert_allclose((lo + hi)[:2] / 2, (0, 0), atol=1e-3)
        assert abs(lo[2]) < 1e-3


@pytest.mark.parametrize("yaw", YAWS)
def test_sofa_front_faces_yaw(yaw):
    """The backrest (the tall side) is behind the seat, opposite to the heading ``yaw``."""
    size = (0.9, 2.0, 0.8) if round(yaw / (math.pi / 2)) % 2 == 0 else (2.0, 0.9, 0.8)
    v = _vertices(furniture_parts(Furniture("f1", "sofa", "r1", (0.0, 0.0), yaw, size, "loungeSofa")))
    back = v[v[:, 2] > 0.9 * size[2], :2].mean(axis=0)
    heading = np.array([math.cos(yaw), math.sin(yaw)])
    assert back @ heading < -0.2


@pytest.mark.parametrize("yaw", YAWS)
def test_sofa_surface_is_its_seat_in_front_of_the_back(yaw):
    size = (0.9, 2.0, 0.8) if round(yaw / (math.pi / 2)) % 2 == 0 else (2.0, 0.9, 0.8)
    center = (4.0, 2.0)
    s = support_surface("loungeSofa", size, yaw, center)
    assert s is not None and 0.25 * size[2] < s.z < 0.7 * size[2]
    x0, y0, x1, y1 = s.bounds
    offset = np.array([(x0 + x1) / 2 - center[0], (y0 + y1) / 2 - center[1]])
    assert offset @ np.array([math.cos(yaw), math.sin(yaw)]) > 0.02
    assert s.area > 0.5


def test_table_surface_is_its_top_inside_the_footprint():
    size, center = (0.8, 1.2, 0.75), (1.0, -2.0)
    s = support_surface("table", size, 0.0, center)
    assert s is not None and abs(s.z - size[2]) < 0.02
    x0, y0, x1, y1 = s.bounds
    assert center[0] - 0.4 < x0 < x1 < center[0] + 0.4 and center[1] - 0.6 < y0 < y1 < center[1] + 0.6
    assert s.area > 0.6 * 0.8 * 1.2


def test_support_surface_is_deterministic_and_none_without_flat_area():
    args = ("bedDouble", (2.1, 1.6, 0.6), math.pi, (2.0, 3.0))
    assert support_surface(*args) == support_surface(*args)
    assert support_surface("lampRoundFloor", (0.3, 0.3, 1.5), 0.0, (0.0, 0.0)) is None


@pytest.mark.parametrize("category", sorted(SMALL_OBJECTS))
def test_small_object_fills_its_size_and_has_its_colour(category):
    color = SMALL_OBJECTS[category].colors[0]
    size = (0.14, 0.1, 0.12)
    parts = small_object_parts(SmallObject("o1", category, color, size, category, "f1", (5.0, 5.0, 0.7), 1.0))
    v = _vertices(parts)
    lo, hi = v.min(axis=0), v.max(axis=0)
    np.testing.assert_allclose(lo, (-0.07, -0.05, 0.0), atol=1e-5)
    np.testing.assert_allclose(hi, (0.07, 0.05, 0.12), atol=1e-5)
    assert OBJECT_COLORS[color] in [p.rgba for p in parts]
    for p in parts:
        assert p.vertices.dtype == np.float32 and p.faces.dtype == np.int32
        assert p.faces.min() >= 0 and p.faces.max() < len(p.vertices)


def test_detailed_categories_have_detail_colours():
    for category in ("mug", "bottle", "book", "clock", "remote", "laptop", "plant", "phone", "keys"):
        obj = SmallObject("o1", category, "red", (0.1, 0.1, 0.1), category, "f1", (0.0, 0.0, 0.0), 0.0)
        assert len(small_object_parts(obj)) >= 2, category
