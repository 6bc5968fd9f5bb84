"""What agents get leaks no ground truth: the probes of ``bench leaks`` sit at chance."""

from __future__ import annotations

import dataclasses

import pytest

from openin_bench.agents.base import EpisodeStart
from openin_bench.env.front_end import FURNITURE_MATERIALS, front_end
from openin_bench.env.leaks import auc, run_probes
from openin_bench.env.survey import Survey
from openin_bench.env.tokens import opaque
from openin_bench.perception.detector import caption
from openin_bench.scenes.catalog import FURNITURE
from openin_bench.scenes.io import load_scene
from openin_bench.types import CameraConfig


@pytest.fixture(scope="module")
def probes():
    return {p.name: p for p in run_probes(("scene_1",), CameraConfig(160, 120), seeds=3)}


def test_auc_is_rank_based():
    assert auc([0, 1, 2], [3, 4]) == 1.0 and auc([3, 4], [0, 1, 2]) == 0.0
    assert auc([1, 1], [1, 1]) == 0.5


def test_room_probes_do_no_better_than_the_majority(probes):
    for name in ("goal image background -> room type", "floor colour -> room type (other homes)"):
        assert probes[name].value <= probes[name].chance + 0.05, probes[name]


def test_confidence_and_caption_form_say_nothing_of_errors(probes):
    for name in ("confidence residual -> confused label", "confidence residual -> false positive"):
        assert abs(probes[name].value - 0.5) < 0.2 and probes[name].samples >= 10, probes[name]
    form = probes["caption form -> object / furniture / phantom"]
    assert form.value <= form.chance + 0.01, form


def test_phantoms_are_not_told_by_their_shape_alone(probes):
    for name in ("mask fill of box -> false positive", "metric height -> false positive"):
        assert abs(probes[name].value - 0.5) < 0.3, probes[name]


def test_materials_never_tell_a_carrier():
    carrier = {m for kind, ms in FURNITURE_MATERIALS.items() if FURNITURE[kind].carrier for m in ms}
    other = {m for kind, ms in FURNITURE_MATERIALS.items() if not FURNITURE[kind].carrier for m in ms}
    assert carrier == other and set(FURNITURE_MATERIALS) == set(FURNITURE)
    words = {True: [], False: []}
    for i in range(1, 6):
        scene = load_scene(f"scenes/scene_{i}.json")
        facts = front_end(scene, scene.objects, CameraConfig()).facts
        for f in scene.furniture:
            fact = facts[f.id]
            text = caption(fact.category, fact.color, fact.material).split()[1 : -len(fact.category.split())]
            words[f.is_carrier].append(set(text))
    vocabulary = set().union(*words[True], *words[False])
    for word in vocabulary:  # no word is in every caption of one class and none of the other
        in_carriers = [word in w for w in words[True]]
        in_others = [word in w for w in words[False]]
        assert not (all(in_carriers) and not any(in_others)) and not (all(in_others) and not any(in_carriers))


def test_agents_get_tokens_not_ids():
    fields = {f.name for f in dataclasses.fields(EpisodeStart)} | {f.name for f in dataclasses.fields(Survey)}
    assert not {"episode_id", "scene_id"} & fields
    assert opaque("scene_1/00") == opaque("scene_1/00") != opaque("scene_1/01")
    assert "scene" not in opaque("scene_1/00")
