"""Real SAPIEN rendering on lavapipe: depth, instance ids, object moves, the structure meshes."""

import math
from dataclasses import replace

import numpy as np
import pytest

from openin_bench.scenes.assets import home_finishes, structure_parts, support_surface
from openin_bench.scenes.colors import CEILING_COLOR
from openin_bench.sim import SceneRenderer, renderer as renderer_module, shaders
from openin_bench.sim.bench import bench_render
from openin_bench.types import CameraConfig, Door, Furniture, Pose2D, Room, Scene, SmallObject, Wall

CAMERA = CameraConfig(width=160, height=120)
TABLE_VIEW = (Pose2D(0.7, 2.0, 0.0), -0.3)  # looking at the table from the west, tilted down


def two_rooms() -> Scene:
    """Two 4 x 4 m rooms, a door in the wall between them, a table with three objects, a sofa."""
    t = 0.05
    walls = (
        Wall((-t, -t, 8 + t, t)),
        Wall((-t, 4 - t, 8 + t, 4 + t)),
        Wall((-t, -t, t, 4 + t)),
        Wall((8 - t, -t, 8 + t, 4 + t)),
        Wall((4 - t, -t, 4 + t, 1.55)),
        Wall((4 - t, 2.45, 4 + t, 4 + t)),
    )
    rooms = (Room("r1", "living room", "living room", (0, 0, 4, 4)), Room("r2", "kitchen", "kitchen", (4, 0, 8, 4)))
    doors = (Door("d1", ("r1", "r2"), (4.0, 2.0), 0.9, "y"),)
    table_size, sofa_size = (0.8, 1.2, 0.75), (1.9, 0.9, 0.8)
    table = Furniture(
        "f1",
        "dining table",
        "r1",
        (2.0, 2.0),
        0.0,
        table_size,
        "table",
        support_surface("table", table_size, 0.0, (2.0, 2.0)),
    )
    sofa = Furniture(
        "f2",
        "sofa",
        "r1",
        (2.0, 0.5),
        math.pi / 2,
        sofa_size,
        "loungeSofa",
        support_surface("loungeSofa", sofa_size, math.pi / 2, (2.0, 0.5)),
    )
    z = table.surface.z
    objects = (
        SmallObject("o1", "mug", "red", (0.12, 0.09, 0.1), "mug", "f1", (2.0, 1.65, z), 0.0),
        SmallObject("o2", "book", "blue", (0.22, 0.16, 0.04), "book", "f1", (2.1, 2.3, z), 0.3),
        SmallObject("o3", "bottle", "green", (0.08, 0.08, 0.28), "bottle", "f1", (1.85, 2.0, z), 0.0),
    )
    return Scene("two-rooms", 0, (8.0, 4.0), 2.5, rooms, doors, walls, (table, sofa), objects)


@pytest.fixture(scope="module")
def scene() -> Scene:
    return two_rooms()


@pytest.fixture(scope="module")
def renderer(scene) -> SceneRenderer:
    return SceneRenderer(scene, CAMERA)


@pytest.fixture(autouse=True)
def survey_placement(renderer, scene):
    """Every test starts from the scene's own object placement."""
    renderer.set_objects(scene.objects)


def pixel(pose: Pose2D, pitch: float, point) -> tuple[int, int]:
    """(row, col) of a world point in the robot camera's image (pinhole, square pixels)."""
    cy, sy, cp, sp = math.cos(pose.yaw), math.sin(pose.yaw), math.cos(pitch), math.sin(pitch)
    rel = np.asarray(point) - (pose.x, pose.y, CAMERA.mount_height)
    forward, left, up = (cp * cy, cp * sy, sp), (-sy, cy, 0.0), (-sp * cy, -sp * sy, cp)
    d = rel @ forward
    col = CAMERA.width / 2 - CAMERA.focal_px * (rel @ left) / d
    row = CAMERA.height / 2 - CAMERA.focal_px * (rel @ up) / d
    return int(row), int(col)


def id_at(frame, pose: Pose2D, pitch: float, point) -> str | None:
    """The scene id seen where a world point projects, None for structure and background."""
    index = frame.instance[pixel(pose, pitch, point)]
    return frame.ids[index] if index >= 0 else None


def centre(obj: SmallObject):
    x, y, z = obj.position
    return (x, y, z + obj.size[2] / 2)


def test_frame_types_and_images_not_blank(renderer, scene):
    frame = renderer.render(*TABLE_VIEW)
    assert frame.rgb.shape == (120, 160, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == (120, 160) and frame.depth.dtype == np.float32
    assert frame.instance.shape == (120, 160) and frame.instance.dtype == np.int32
    assert frame.rgb.std() > 10
    assert len(np.unique(frame.rgb.reshape(-1, 3), axis=0)) > 20
    assert frame.pose == TABLE_VIEW[0]


def test_depth_of_a_wall_straight_ahead(renderer):
    frame = renderer.render(Pose2D(1.0, 3.0, math.pi / 2))  # north wall's inner face at y = 3.95
    assert abs(frame.depth[60, 80] - 0.95) < 0.02
    assert np.all(np.abs(frame.depth[50:70, 70:90] - 0.95) < 0.02)


def test_depth_of_the_floor_from_camera_height(renderer):
    frame = renderer.render(Pose2D(0.5, 3.0, 0.0))  # clear floor ahead along y = 3
    row = CAMERA.height - 1
    tan_down = (row + 0.5 - CAMERA.height / 2) / CAMERA.focal_px
    assert abs(frame.depth[row, 80] - CAMERA.mount_height / tan_down) < 0.02


def test_instance_ids_match_the_scene(renderer, scene):
    pose, pitch = TABLE_VIEW
    frame = renderer.render(pose, pitch)
    for obj in scene.objects:
        assert id_at(frame, pose, pitch, centre(obj)) == obj.id
    table = scene.furniture_by_id("f1")
    assert id_at(frame, pose, pitch, (1.7, 2.5, table.surface.z)) == "f1"
    visible = {frame.ids[i] for i in np.unique(frame.instance) if i >= 0}
    assert visible <= {f.id for f in scene.furniture} | {o.id for o in scene.objects}
    assert frame.instance[0, 0] == -1  # wall


def test_set_objects_moves_hides_and_adds_without_rebuilding(renderer, scene):
    pose, pitch = TABLE_VIEW
    mug = scene.objects[0]
    entities = renderer.entity_count
    moved = replace(mug, position=(1.75, 1.5, mug.position[2]))
    renderer.set_objects((moved,) + scene.objects[1:])
    frame = renderer.render(pose, pitch)
    assert id_at(frame, pose, pitch, centre(moved)) == mug.id
    assert id_at(frame, pose, pitch, centre(mug)) != mug.id
    assert renderer.entity_count == entities

    renderer.set_objects(scene.objects[1:])
    frame = renderer.render(pose, pitch)
    assert mug.id not in frame.ids and renderer.entity_count == entities
    assert id_at(frame, pose, pitch, centre(mug)) is None  # the wall behind it

    cup = SmallObject("o9", "cup", "yellow", (0.09, 0.09, 0.11), "cup", "f1", (1.72, 2.4, mug.position[2]), 0.0)
    renderer.set_objects(scene.objects + (cup,))
    frame = renderer.render(pose, pitch)
    assert renderer.entity_count == entities + 1
    assert id_at(frame, pose, pitch, centre(cup)) == "o9"
    assert id_at(frame, pose, pitch, centre(mug)) == mug.id


def test_render_at_any_viewpoint_looks_down_on_the_table(renderer, scene):
    frame = renderer.render_at((2.0, 2.0, 2.2), 0.0, -math.pi / 2 + 1e-3)
    assert frame.ids[frame.instance[60, 80]] == "f1"
    assert abs(frame.depth[60, 80] - (2.2 - scene.furniture_by_id("f1").surface.z)) < 0.02
    assert {"o1", "o2", "o3", "f1"} <= {frame.ids[i] for i in np.unique(frame.instance) if i >= 0}


def test_structure_is_merged_per_material(scene):
    parts = structure_parts(scene)
    floor_colors, wall_color = home_finishes(scene)
    assert len(parts) == len(set(floor_colors.values()) | {wall_color}) + 2  # floors, walls, ceilings, door frames
    walls = [p for p in parts if p.rgba == wall_color]
    assert len(walls) == 1 and walls[0].vertices[:, 2].max() == pytest.approx(scene.wall_height)
    ceilings = [p for p in parts if p.rgba == CEILING_COLOR]
    assert len(ceilings) == 1 and ceilings[0].vertices[:, 2].min() == pytest.approx(scene.wall_height)
    floors = [p for p in parts if p.rgba in floor_colors.values()]
    assert all(p.vertices[:, 2].max() == pytest.approx(0.0) for p in floors)


def test_bench_reports_both_loops():
    result = bench_render(two_rooms(), CAMERA, n_frames=20, warmup=2)
    assert result["fps_sim"] > 0 and result["fps_bare"] > 0
    assert result["ratio"] == pytest.approx(result["fps_sim"] / result["fps_bare"])


def test_shader_pack_without_brdf_table_renders_the_same_pixels(renderer, scene, monkeypatch):
    """The derived pack (no BRDF lookup table, no 9 s first frame) against SAPIEN's own minimal pack."""
    assert "samplerBRDFLUT" not in open(f"{shaders.minimal_shader_dir()}/gbuffer.frag").read()
    monkeypatch.setattr(renderer_module, "minimal_shader_dir", lambda: str(shaders.STOCK_MINIMAL))
    stock = SceneRenderer(scene, CAMERA)
    for pose, pitch in (TABLE_VIEW, (Pose2D(6.0, 2.0, math.pi), 0.0)):
        ours, theirs = renderer.render(pose, pitch), stock.render(pose, pitch)
        assert ours.rgb.std() > 0
        np.testing.assert_array_equal(ours.rgb, theirs.rgb)
        np.testing.assert_array_equal(ours.depth, theirs.depth)
