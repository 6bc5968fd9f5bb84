"""The CRSG layers (maps.crsg): f() and h() on hand-made boxes, the builder with the real
offline LLM and SBERT, JSON / PLY / PNG output, and the whole pipeline on scene_1's survey."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, replace

import numpy as np
import open3d as o3d
import pytest
from PIL import Image

from openin_bench.llm import make_language_model
from openin_bench.maps.crsg import (
    CRSG,
    CRSGParams,
    build_crsg,
    carry_evidence,
    crsg_from_json,
    crsg_from_survey,
    crsg_to_json,
    draw_topdown,
    f,
    h,
    load_crsg,
    passes_f,
    save_crsg,
)
from openin_bench.maps.instances import Instance
from openin_bench.perception.sbert import get_encoder
from synthetic_frames import box_instance, box_points


@dataclass(frozen=True)
class PlanRoom:
    name: str
    type: str
    bounds: tuple[float, float, float, float]


def make_instance(i: int, lo, hi, caption: str, label: str, n_views: int = 5) -> Instance:
    return box_instance(i, lo, hi, caption, label, get_encoder().encode([caption])[0], n_views=n_views)


TABLE = ((1.0, 1.0, 0.0), (2.2, 1.8, 0.75))
CUP_ON_TABLE = ((1.5, 1.3, 0.75), (1.6, 1.4, 0.87))
CUP_BESIDE = ((3.2, 1.3, 0.0), (3.3, 1.4, 0.12))  # on the floor, 1 m from the table's edge
CUP_BESIDE_HIGH = ((3.2, 1.3, 0.75), (3.3, 1.4, 0.87))  # at table height, 1 m away
CUP_UNDER = ((1.5, 1.3, 0.0), (1.6, 1.4, 0.12))  # on the floor between the legs
FLOATING_CHAIR = ((4.0, 1.0, 0.4), (4.5, 1.5, 1.2))  # chair-sized, not touching the floor


@pytest.fixture(scope="module")
def llm():
    return make_language_model({"backend": "offline"})


def test_f_keeps_big_floor_standing_boxes_only():
    assert passes_f(make_instance(0, *TABLE, "a brown wooden dining table", "dining table"))
    assert not passes_f(make_instance(1, *FLOATING_CHAIR, "a black fabric armchair", "armchair"))
    assert not passes_f(make_instance(2, *CUP_BESIDE, "a red ceramic cup", "cup"))  # on the floor but tiny
    low = make_instance(3, (0.0, 0.0, 0.0), (1.0, 1.0, 0.2), "a rug", "rug")
    assert not passes_f(low)  # too low
    assert passes_f(low, CRSGParams(min_height_m=0.1))
    assert f([make_instance(0, *TABLE, "t", "t"), make_instance(1, *FLOATING_CHAIR, "c", "c")]) == (0,)


def test_h_carries_the_cup_on_the_table_only():
    table = make_instance(0, *TABLE, "a brown wooden dining table", "dining table")
    on = make_instance(1, *CUP_ON_TABLE, "a red ceramic cup", "cup")
    assert h(table, on)
    ev = carry_evidence(table, on)
    assert ev.carried and ev.contact_distance < 0.03 and ev.xy_overlap == pytest.approx(1.0)
    assert ev.support_z == pytest.approx(0.75, abs=1e-4)
    assert not h(table, make_instance(2, *CUP_BESIDE, "a red ceramic cup", "cup"))
    assert not h(table, make_instance(3, *CUP_BESIDE_HIGH, "a red ceramic cup", "cup"))
    assert not h(table, make_instance(4, *CUP_UNDER, "a red ceramic cup", "cup"))
    assert not h(on, table)  # the table is not carried by the cup (size)
    lifted = make_instance(5, (1.5, 1.3, 0.95), (1.6, 1.4, 1.07), "a red ceramic cup", "cup")
    assert not h(table, lifted)  # 20 cm above the top: too far
    assert h(table, lifted, CRSGParams(max_contact_distance_m=0.3))


def test_h_uses_the_local_top_of_a_carrier_with_a_headboard():
    # a bed: mattress top at 0.5, a headboard up to 1.0 along one end
    mattress = box_points((0.0, 0.0, 0.0), (1.4, 2.0, 0.5))
    headboard = box_points((0.0, 1.9, 0.0), (1.4, 2.0, 1.0))
    points = np.concatenate([mattress, headboard])
    bed = make_instance(0, (0, 0, 0), (1, 1, 1), "a grey fabric bed", "bed")
    bed = replace(bed, points=points, box_min=(0.0, 0.0, 0.0), box_max=(1.4, 2.0, 1.0))
    book = make_instance(1, (0.5, 0.8, 0.5), (0.75, 1.1, 0.53), "a blue paper book", "book")
    ev = carry_evidence(bed, book)
    assert ev.carried and ev.support_z == pytest.approx(0.5, abs=1e-4)


def hand_made_crsg(llm) -> CRSG:
    instances = [
        make_instance(0, *TABLE, "a brown wooden dining table", "dining table"),
        make_instance(1, *CUP_ON_TABLE, "a red ceramic cup", "cup"),
        make_instance(2, *CUP_BESIDE, "a red ceramic cup", "cup"),
        make_instance(3, *FLOATING_CHAIR, "a black fabric armchair", "armchair"),
    ]
    plan = (PlanRoom("kitchen", "kitchen", (0.0, 0.0, 3.0, 3.0)), PlanRoom("hall", "hallway", (3.0, 0.0, 6.0, 3.0)))
    return build_crsg(instances, plan, llm, get_encoder(), name="hand")


def test_build_crsg_layers_with_the_offline_llm(llm):
    g = hand_made_crsg(llm)
    assert 0 in g.candidates and 3 in g.candidates  # O~: SBERT near "furniture for holding objects"
    assert set(g.llm_candidates) >= {0, 3}  # O~_1: the LLM calls table and armchair carriers
    assert 1 not in g.llm_candidates and 2 not in g.llm_candidates
    assert g.carriers == (0,)  # O-bar = f(O~_1): the floating armchair fails f()
    assert g.carried == ((1, 0),)
    assert g.carried_by(0) == (1,) and g.carrier_of(1) == 0 and g.carrier_of(2) is None
    assert g.carried_layer == (1,)
    assert g.others == (2, 3)
    assert [r.name for r in g.rooms] == ["kitchen", "hall"]
    assert g.rooms[0].instances == (0, 1) and g.rooms[1].instances == (2, 3)
    assert g.room_of(2) == "hall"


def test_json_round_trip_and_format_check(llm, tmp_path):
    g = hand_made_crsg(llm)
    data = json.loads(json.dumps(crsg_to_json(g)))
    assert data["format"] == 1 and isinstance(data["instances"][0]["points"], list)
    back = crsg_from_json(data)
    assert back == g
    assert back.instances[0].points.dtype == np.float32 and back.instances[0].crop.shape == (3, 4, 3)
    save_crsg(g, tmp_path / "g.json")
    assert load_crsg(tmp_path / "g.json") == g
    changed = crsg_from_json({**data, "carried": []})
    assert changed != g
    with pytest.raises(ValueError, match="format"):
        crsg_from_json({**data, "format": 2})


def test_ply_reads_back_with_every_point(llm, tmp_path):
    g = hand_made_crsg(llm)
    n = g.to_ply(tmp_path / "g.ply")
    cloud = o3d.io.read_point_cloud(str(tmp_path / "g.ply"))
    assert n == len(cloud.points) == sum(len(i.points) for i in g.instances)
    assert len(cloud.colors) == n
    colors = np.asarray(cloud.colors)
    assert len(np.unique(colors.round(3), axis=0)) == len(g.instances)  # one colour per instance


def test_topdown_png(llm, tmp_path):
    draw_topdown(hand_made_crsg(llm), tmp_path / "top.png")
    with Image.open(tmp_path / "top.png") as im:
        assert im.size[0] > 200 and im.size[1] > 200
        assert len(np.unique(np.asarray(im.convert("RGB")).reshape(-1, 3), axis=0)) > 5


# ----------------------------------------------------------------------------- scene_1 survey


def gt_match(points: np.ndarray, scene, pad: float = 0.05) -> str | None:
    """The ground-truth item (small object first, else furniture) holding most of the points."""
    best, best_n = None, 0
    for o in scene.objects:
        r, (x, y, z) = o.radius, o.position
        n = int(
            np.all(
                (points >= (x - r - pad, y - r - pad, z - pad))
                & (points <= (x + r + pad, y + r + pad, z + o.size[2] + pad)),
                axis=1,
            ).sum()
        )
        if n >= 0.5 * len(points):
            return o.id
    for fu in scene.furniture:
        x0, y0, x1, y1 = fu.footprint
        n = int(
            np.all(
                (points >= (x0 - pad, y0 - pad, -pad)) & (points <= (x1 + pad, y1 + pad, fu.size[2] + pad)), axis=1
            ).sum()
        )
        if n > best_n:
            best, best_n = fu.id, n
    return best if best_n >= 0.5 * len(points) else None


@pytest.fixture(scope="module")
def scene_1(llm):
    from openin_bench.env.nav_env import OpenINNavEnv
    from openin_bench.env.survey import survey_for

    env = OpenINNavEnv("smoke-v0")
    env.reset(options={"episode": "scene_1/00"})
    survey = survey_for(env)
    assert (survey.camera.width, survey.camera.height) == (160, 120)
    get_encoder().encode(["warm up"])
    t = time.perf_counter()
    g = crsg_from_survey(survey, llm, get_encoder())
    seconds = time.perf_counter() - t
    yield env.w.scene, survey, g, seconds
    env.close()


def test_scene_1_survey_map_and_carrier_layer(scene_1):
    scene, survey, g, seconds = scene_1
    n_gt = len(scene.objects) + len(scene.furniture)
    match = {i.id: gt_match(i.points, scene) for i in g.instances}
    carriers_gt = {fu.id for fu in scene.furniture if fu.is_carrier}
    hits = [c for c in g.carriers if match[c] in carriers_gt]
    precision = len(hits) / max(1, len(g.carriers))
    recall = len({match[c] for c in hits}) / len(carriers_gt)
    on = {o.id: o.carrier_id for o in scene.objects}
    right = sum(1 for o, c in g.carried if on.get(match[o]) == match[c])
    print(
        f"\nscene_1 160x120: {len(survey.frames)} frames, {sum(len(f.detections.items) for f in survey.frames)} "
        f"detections -> {len(g.instances)} instances (GT {n_gt}) in {seconds:.1f} s (fusion + CRSG); "
        f"carriers {len(g.carriers)}: precision {precision:.2f} recall {recall:.2f}; "
        f"carried edges {len(g.carried)}, correct {right}"
    )
    assert n_gt / 2 <= len(g.instances) <= 2 * n_gt
    assert sum(m is not None for m in match.values()) >= 0.8 * len(g.instances)
    # measured: precision 0.95, recall 0.95 (the offline LLM rejects the tv stand and takes the fridge)
    assert recall >= 0.6 and precision >= 0.6
    # measured: 17 edges, all correct
    assert len(g.carried) >= 8 and right >= 0.7 * len(g.carried)
    assert set(g.carriers) <= set(g.llm_candidates) <= set(g.candidates)
    assert len(set(g.carriers) | set(g.carried_layer) | set(g.others)) == len(g.instances)
    assert sum(len(r.instances) for r in g.rooms) == len(g.instances)


def test_scene_1_crsg_round_trips_through_json_and_ply(scene_1, tmp_path):
    _, _, g, _ = scene_1
    save_crsg(g, tmp_path / "scene_1.json")
    assert load_crsg(tmp_path / "scene_1.json") == g
    n = g.to_ply(tmp_path / "scene_1.ply")
    assert len(o3d.io.read_point_cloud(str(tmp_path / "scene_1.ply")).points) == n
    draw_topdown(g, tmp_path / "scene_1.png")
    assert (tmp_path / "scene_1.png").stat().st_size > 10_000
