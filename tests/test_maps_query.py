"""Queries on the three offline maps (maps.query, maps.conceptgraphs, maps.vlmap): a hand-made
survey (ray-cast boxes, label images, real ``Detection`` items, real SBERT and the offline
LLM), then the real scene_1 survey at 160x120 against its ground truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from openin_bench.llm import make_language_model
from openin_bench.maps.conceptgraphs import ConceptGraphsLike
from openin_bench.maps.instances import fuse_survey
from openin_bench.maps.query import MAP_NAMES, CRSGMap, Query, QueryableMap, build_map
from openin_bench.maps.vlmap import VLMapLike
from openin_bench.perception.detector import Detection, Detections
from openin_bench.perception.sbert import get_encoder
from synthetic_frames import CAMERA, Box, PlanRoom, Survey, render
from openin_bench.types import Pose2D


TABLE = Box((1.0, 1.0, 0.0), (2.2, 1.8, 0.75), "a brown wooden dining table", "dining table", (120, 80, 40))
RED_CUP = Box((1.54, 1.34, 0.75), (1.66, 1.46, 0.87), "a red ceramic cup", "cup", (200, 30, 30))  # on the table
SHELF = Box((4.0, 1.0, 0.0), (4.4, 1.9, 0.8), "a white wooden shelf", "shelf", (230, 230, 230))
BLUE_CUP = Box((4.14, 1.39, 0.8), (4.26, 1.51, 0.92), "a blue ceramic cup", "cup", (30, 30, 200))  # on the shelf
SLAB = Box((1.0, 3.5, 0.40), (2.0, 4.5, 0.45), "a brown wooden coffee table", "coffee table", (120, 80, 40))
GREEN_CUP = Box((1.44, 3.94, 0.0), (1.56, 4.06, 0.12), "a green ceramic cup", "cup", (30, 160, 30))  # under the slab

POSES = (
    Pose2D(1.6, -0.8, math.pi / 2),
    Pose2D(2.2, -0.9, math.pi / 2 + 0.3),
    Pose2D(3.0, -0.7, math.pi / 2),
    Pose2D(4.2, -0.8, math.pi / 2),
    Pose2D(3.6, -0.6, math.pi / 2 + 0.4),
    Pose2D(-0.5, 4.0, 0.0),
    Pose2D(-0.8, 3.8, 0.1),
    Pose2D(3.4, 4.0, math.pi),
    Pose2D(3.2, 4.3, math.pi - 0.1),
    Pose2D(1.5, 6.2, -math.pi / 2),
    Pose2D(1.3, 6.0, -math.pi / 2 + 0.2),
)
PLAN = (
    PlanRoom("kitchen", "kitchen", (-1.0, -1.0, 5.0, 2.5)),
    PlanRoom("living room", "living room", (-1.0, 2.5, 5.0, 7.0)),
)


def make_survey(boxes: list[Box]) -> Survey:
    return Survey("hand", CAMERA, tuple(render(p, boxes, background=128) for p in POSES), PLAN)


def near(position, box: Box, tolerance: float = 0.25) -> bool:
    return float(np.linalg.norm(np.array(position) - box.center)) <= tolerance


@pytest.fixture(scope="module")
def llm():
    return make_language_model({"backend": "offline"})


@pytest.fixture(scope="module")
def hand(llm):
    survey = make_survey([TABLE, RED_CUP, SHELF, BLUE_CUP, SLAB, GREEN_CUP])
    instances = fuse_survey(survey, get_encoder())
    maps = {name: build_map(name, survey, llm, get_encoder(), instances=instances) for name in MAP_NAMES}
    return survey, instances, maps


def test_the_hand_made_survey_fuses_every_box(hand):
    _, instances, maps = hand
    assert sorted(i.label for i in instances if i.label == "cup") == ["cup"] * 3
    for box in (TABLE, RED_CUP, SHELF, BLUE_CUP, SLAB, GREEN_CUP):
        assert any(near(i.center, box, 0.05) for i in instances), box.caption
    crsg = maps["crsg"]
    assert isinstance(crsg, CRSGMap) and isinstance(maps["conceptgraphs-like"], ConceptGraphsLike)
    assert isinstance(maps["vlmap-like"], VLMapLike)
    assert all(isinstance(m, QueryableMap) and m.name == name for name, m in maps.items())
    # the carried layer: each cup on its carrier; the slab does not stand on the floor (f())
    by_caption = {crsg.crsg.instance(i).caption: i for i in crsg.candidates}
    red, blue = by_caption["a red ceramic cup"], by_caption["a blue ceramic cup"]
    assert crsg.crsg.instance(crsg.crsg.carrier_of(red)).label == "dining table"
    assert crsg.crsg.instance(crsg.crsg.carrier_of(blue)).label == "shelf"
    assert crsg.crsg.carrier_of(by_caption["a green ceramic cup"]) is None
    assert crsg.vocabulary == ("cup",)


def test_the_cup_on_the_table(hand):
    _, _, maps = hand
    answer = maps["crsg"].query(Query("the cup on the table"))
    assert near(answer.position, RED_CUP, 0.05) and answer.searched == "the cup on the table"
    assert maps["crsg"].crsg.instance(answer.instance).caption == "a red ceramic cup"
    on_shelf = maps["crsg"].query(Query("Find the cup on the shelf."))
    assert near(on_shelf.position, BLUE_CUP, 0.05)
    # whole-sentence similarity, no carrier layer: SBERT puts "a red ceramic cup" above the
    # table here, but the named carrier changes nothing: both sentences answer the same cup
    cg = maps["conceptgraphs-like"]
    on_table, on_shelf = cg.query(Query("the cup on the table")), cg.query(Query("the cup on the shelf"))
    assert cg.summary[on_table.instance] == "a red ceramic cup"
    assert on_shelf.instance == on_table.instance and not near(on_shelf.position, BLUE_CUP)
    # a category word only: the largest cup region, whichever carrier is named
    vl = maps["vlmap-like"]
    a, b = vl.query(Query("the cup on the table")), vl.query(Query("the cup on the shelf"))
    assert a.instance is None and a.position == b.position
    assert near(a.position, RED_CUP) or near(a.position, BLUE_CUP)


def test_a_named_colour_picks_the_instance(hand):
    _, _, maps = hand
    assert near(maps["crsg"].query(Query("Find the blue cup.")).position, BLUE_CUP, 0.05)
    assert near(maps["crsg"].query(Query("Where is the green cup?")).position, GREEN_CUP, 0.05)
    assert near(maps["conceptgraphs-like"].query(Query("the blue cup")).position, BLUE_CUP, 0.05)


def test_vlmap_loses_the_cup_under_the_coffee_table(hand, llm):
    survey, _, maps = hand
    vl = maps["vlmap-like"]
    assert vl.vocabulary == ("coffee table", "cup", "dining table", "shelf", "other")
    # the green cup was seen (the 3D maps have it), but from above the table top covers it
    seen = sum(
        int((f.detections.label_image >= 0).sum())
        for f in survey.frames
        if any(d.caption == GREEN_CUP.caption for d in f.detections.items)
    )
    assert seen > 0
    green_xy = GREEN_CUP.center[:2]
    cup_cells = vl.cells_of("cup")
    assert len(cup_cells) > 0
    assert np.min(np.linalg.norm(cup_cells - green_xy, axis=1)) > 0.1
    answer = vl.query(Query("Where is the green cup?"))
    assert not near(answer.position, GREEN_CUP, 0.5)
    assert near(answer.position, RED_CUP) or near(answer.position, BLUE_CUP)
    # control: without the table top over it, the same cup is on the grid
    bare = VLMapLike.from_survey(make_survey([TABLE, RED_CUP, SHELF, BLUE_CUP, GREEN_CUP]), llm, get_encoder())
    assert np.min(np.linalg.norm(bare.cells_of("cup") - green_xy, axis=1)) < 0.05
    assert any(
        np.linalg.norm(np.array(bare.cell_center(*np.argwhere(m).mean(0))) - green_xy) < 0.1
        for m in bare.islands("cup")
    )


def goal_image(color: tuple[int, int, int], caption: str, label: str = "cup") -> tuple[np.ndarray, Detections]:
    """An object-centric studio image: the object alone on grey, with its detection."""
    rgb = np.full((60, 60, 3), 128, np.uint8)
    rgb[15:45, 20:40] = color
    label_image = np.full((60, 60), -1, np.int16)
    label_image[15:45, 20:40] = 0
    return rgb, Detections(label_image, (Detection(caption, label, 0.9, (20, 15, 40, 45), 600),))


def test_image_queries_find_the_red_cup(hand):
    _, _, maps = hand
    rgb, dets = goal_image((200, 30, 30), "a red ceramic cup")
    for name in ("crsg", "conceptgraphs-like"):
        answer = maps[name].query(Query("", image=rgb, image_detections=dets))
        assert answer.searched == "a red cup", name
        assert near(answer.position, RED_CUP, 0.05), name
    # text and image: the text is searched, with the image's colour added
    blue_rgb, blue_dets = goal_image((30, 30, 200), "a blue ceramic cup")
    both = maps["crsg"].query(Query("Find the cup.", image=blue_rgb, image_detections=blue_dets))
    assert both.searched == "Find the cup, the blue one" and near(both.position, BLUE_CUP, 0.05)
    # a colour in the text wins over the image's
    text_first = maps["crsg"].query(Query("Find the green cup.", image=blue_rgb, image_detections=blue_dets))
    assert text_first.searched == "Find the green cup." and near(text_first.position, GREEN_CUP, 0.05)
    with pytest.raises(ValueError, match="text, an image or both"):
        maps["crsg"].query(Query(""))


def test_unknown_map_name_is_one_line(hand, llm):
    survey, _, _ = hand
    with pytest.raises(ValueError) as error:
        build_map("nope", survey, llm)
    message = str(error.value)
    assert "\n" not in message and "'nope'" in message
    assert all(name in message for name in MAP_NAMES)


# ----------------------------------------------------------------------------- scene_1 survey

REAL_QUERIES = ("laptop", "bowl", "book", "bottle", "remote", "clock")


def test_scene_1_survey_queries(llm):
    from openin_bench.env.nav_env import OpenINNavEnv
    from openin_bench.env.survey import survey_for

    env = OpenINNavEnv("smoke-v0")
    try:
        env.reset(options={"episode": "scene_1/00"})
        survey = survey_for(env)
        scene = env.w.scene  # the survey placement: ground truth for the test only
    finally:
        env.close()
    assert (survey.camera.width, survey.camera.height) == (160, 120)
    encoder = get_encoder()
    instances = fuse_survey(survey, encoder)
    maps = {name: build_map(name, survey, llm, encoder, instances=instances) for name in MAP_NAMES}
    centres = {o.id: np.array(o.position) + (0.0, 0.0, 0.5 * o.size[2]) for o in scene.objects}

    def nearest(position):
        return min(scene.objects, key=lambda o: float(np.linalg.norm(centres[o.id] - np.asarray(position))))

    def success(position, is_target) -> bool:
        """Query SR (DESIGN.md section 4): the nearest GT object is a target, within 0.25 m."""
        o = nearest(position)
        return is_target(o) and float(np.linalg.norm(centres[o.id] - np.asarray(position))) <= 0.25

    present = {o.category for o in scene.objects}
    assert set(REAL_QUERIES) <= present
    hits = {name: 0 for name in MAP_NAMES}
    for category in REAL_QUERIES:
        for name, m in maps.items():
            hits[name] += success(m.query(Query(f"Find a {category}.")).position, lambda o: o.category == category)
    print(
        f"\nscene_1 semantic queries {REAL_QUERIES}: "
        + ", ".join(f"{n} {hits[n]}/{len(REAL_QUERIES)}" for n in MAP_NAMES)
    )
    # measured: crsg 6/6, conceptgraphs-like 6/6, vlmap-like 4/6 (6/6 on the survey of the
    # previous detector noise: the vlmap-like regions of small objects are a few cells)
    assert hits["crsg"] > len(REAL_QUERIES) / 2
    # instance (colour, carrier) and demand queries; the carrier kind is read from the GT scene
    kind = {f.id: f.kind for f in scene.furniture}
    harder = {
        "Find the grey laptop.": lambda o: (o.category, o.color) == ("laptop", "grey"),
        "Find the red book.": lambda o: (o.category, o.color) == ("book", "red"),
        "Find the plant on the shelf.": lambda o: o.category == "plant" and kind[o.carrier_id] == "shelf",
        "Find the white bottle on the desk.": lambda o: o.category == "bottle" and kind[o.carrier_id] == "desk",
        "I'm thirsty.": lambda o: o.category in ("cup", "mug", "bottle"),
        "What time is it?": lambda o: o.category == "clock",
    }
    hard = {
        name: sum(success(m.query(Query(text)).position, is_target) for text, is_target in harder.items())
        for name, m in maps.items()
    }
    print("scene_1 instance and demand queries: " + ", ".join(f"{n} {hard[n]}/{len(harder)}" for n in MAP_NAMES))
    # measured: crsg 6/6, conceptgraphs-like 4/6, vlmap-like 1/6
    assert hard["crsg"] >= 4 and hard["crsg"] >= max(hard.values())
