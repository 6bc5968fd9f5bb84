"""Scene generation, relocation and scene files (no renderer)."""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
import pytest

from openin_bench.nav.navgrid import NavGrid
from openin_bench.scenes.catalog import ROOM_FURNITURE, ROOM_TYPES, SMALL_OBJECTS
from openin_bench.scenes.config import GENERATOR_CONFIG, load_generator_config
from openin_bench.scenes.generate import GeneratorParams, generate_from_seed
from openin_bench.scenes.io import SceneFileError, load_scene, save_scene, scene_from_json, scene_to_json
from openin_bench.scenes.placement import is_valid_placement
from openin_bench.scenes.relocate import RelocationParams, relocate

PARAMS = GeneratorParams()


@pytest.fixture(scope="module")
def homes():
    return [generate_from_seed(PARAMS, seed, f"home_{seed}") for seed in (1, 2, 3)]


def test_same_seed_equal_scene_different_seeds_differ(homes):
    assert generate_from_seed(PARAMS, 1, "home_1") == homes[0]
    assert homes[0] != homes[1] and homes[0].extent != homes[1].extent


def test_homes_meet_the_spec(homes):
    for scene in homes:
        assert 5 <= len(scene.rooms) <= 8
        assert {r.type for r in scene.rooms} <= set(ROOM_TYPES)
        assert {"living room", "kitchen", "bedroom", "bathroom"} <= {r.type for r in scene.rooms}
        assert scene.wall_height == 2.5 and all(d.width >= 0.9 for d in scene.doors)
        assert len(scene.carriers) >= 8 and len(scene.objects) >= 20
        for room in scene.rooms:  # every room has what makes it that room (a bedroom its bed)
            kinds = {f.kind for f in scene.furniture if f.room_id == room.id}
            assert {label for label, lo, _ in ROOM_FURNITURE[room.type] if lo >= 1} <= kinds, room.name
        same_category = Counter()
        for category in SMALL_OBJECTS:
            same_category[category] = len({o.color for o in scene.objects if o.category == category})
        assert sum(n >= 2 for n in same_category.values()) >= 3  # distractor pairs
        carriers = {c.id: c for c in scene.carriers}
        for o in scene.objects:
            assert is_valid_placement(o, carriers[o.carrier_id], list(scene.objects))


def test_every_room_and_carrier_is_reachable(homes):
    for scene in homes:
        grid = NavGrid.from_scene(scene)
        main = grid.largest_component()
        for room in scene.rooms:
            assert (main & grid.goal_region([room.bounds], 0.0)).any(), room.name
        for carrier in scene.carriers:
            assert (main & grid.goal_region([carrier.footprint], PARAMS.carrier_reach)).any(), carrier.kind


def test_categories_cover_the_paper_items(homes):
    seen = {o.category for scene in homes for o in scene.objects}
    assert len(seen) >= 9
    assert set(SMALL_OBJECTS) >= {
        "cup",
        "mug",
        "bowl",
        "bottle",
        "vase",
        "book",
        "clock",
        "remote",
        "laptop",
        "plant",
        "phone",
        "keys",
    }


def test_relocation_is_deterministic_valid_and_mostly_within_rooms(homes):
    scene = homes[0]
    params = RelocationParams()
    a = relocate(scene, params, np.random.default_rng(5))
    assert a == relocate(scene, params, np.random.default_rng(5))
    assert a != relocate(scene, params, np.random.default_rng(6))
    assert a.furniture == scene.furniture
    carriers = {c.id: c for c in scene.carriers}
    moved_same_room = moved_other = 0
    for seed in range(20):
        moved = relocate(scene, params, np.random.default_rng(seed))
        for o in moved.objects:
            assert is_valid_placement(o, carriers[o.carrier_id], list(moved.objects))
        before = {o.id: o for o in scene.objects}
        for o in moved.objects:
            if o.id in before and o.carrier_id != before[o.id].carrier_id:
                same = carriers[o.carrier_id].room_id == carriers[before[o.id].carrier_id].room_id
                moved_same_room += same
                moved_other += not same
    assert moved_same_room + moved_other > 50
    assert 0.5 < moved_same_room / (moved_same_room + moved_other) < 0.9  # default 0.7


def test_relocation_removes_and_adds():
    scene = generate_from_seed(PARAMS, 4, "home_4")
    params = RelocationParams(move_prob=0.0, remove_prob=0.5, added=(3, 3))
    moved = relocate(scene, params, np.random.default_rng(0))
    old_ids = {o.id for o in scene.objects}
    new_ids = {o.id for o in moved.objects}
    assert len(old_ids - new_ids) > 3 and 1 <= len(new_ids - old_ids) <= 3


def test_json_round_trip(homes, tmp_path):
    path = tmp_path / "home.json"
    save_scene(homes[0], path)
    assert load_scene(path) == homes[0]
    assert scene_from_json(scene_to_json(homes[1])) == homes[1]


def test_committed_scenes_match_their_generator_config():
    config = load_generator_config()
    for scene_id, seed in config.scenes.items():
        committed = load_scene(GENERATOR_CONFIG.parent / f"{scene_id}.json")
        assert committed == generate_from_seed(config.params, seed, scene_id)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d["rooms"][1].update(bounds=[0, 0, 1]), "field rooms[1].bounds: expected 4 values, got 3"),
        (lambda d: d["objects"][0].update(color=3), "field objects[0].color: expected str, got 3"),
        (lambda d: d.update(schema_version=99), "field schema_version: expected 1, got 99"),
        (lambda d: d["furniture"][2].pop("center"), "field furniture[2].center: missing"),
        (lambda d: d["furniture"][0].update(colour="red"), "field furniture[0].colour: unknown field"),
        (lambda d: d["objects"][3].update(carrier_id="f999"), "field objects[3].carrier_id: unknown carrier 'f999'"),
    ],
)
def test_bad_scene_files_name_file_and_field(homes, tmp_path, mutate, message):
    data = json.loads(scene_to_json(homes[0]))
    mutate(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(SceneFileError) as err:
        load_scene(path)
    text = str(err.value)
    assert text.startswith(str(path)) and message in text and "\n" not in text


def test_unreadable_and_non_json_scene_files(tmp_path):
    with pytest.raises(SceneFileError, match="cannot read"):
        load_scene(tmp_path / "missing.json")
    (tmp_path / "x.json").write_text("{not json")
    with pytest.raises(SceneFileError, match="x.json: not valid JSON"):
        load_scene(tmp_path / "x.json")
