"""``crsg build / show`` and the harness-side CRSG quality score on a committed scene."""

from __future__ import annotations

import json

import open3d as o3d
import pytest
from typer.testing import CliRunner

from openin_bench.cli import app
from openin_bench.env.episodes import scene_by_id
from openin_bench.env.map_quality import match_instances, score
from openin_bench.maps.crsg import load_crsg


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("crsg")
    res = CliRunner().invoke(app, ["crsg", "build", "scene_1", "--out", str(out), "--width", "160", "--height", "120"])
    assert res.exit_code == 0, res.output
    return out, res.output


def test_build_writes_graph_cloud_and_picture(built):
    out, output = built
    crsg = load_crsg(out / "crsg.json")
    assert json.loads((out / "crsg.json").read_text())["format"] >= 1
    cloud = o3d.io.read_point_cloud(str(out / "crsg.ply"))
    assert len(cloud.points) == sum(len(i.points) for i in crsg.instances) > 0
    assert (out / "crsg.png").stat().st_size > 10_000
    assert f"{len(crsg.instances)} instances" in output


def test_quality_on_scene_1_reaches_the_readme_floors(built):
    crsg = load_crsg(built[0] / "crsg.json")
    scene = scene_by_id("scene_1")
    q = score(crsg, scene)
    assert q["carrier_precision"] >= 0.8 and q["carrier_recall"] >= 0.8, q
    assert q["carried_precision"] >= 0.8 and q["carried_recall"] >= 0.6, q
    assert q["object_recall"] >= 0.8 and q["furniture_recall"] >= 0.9, q
    matched = match_instances(crsg, scene)
    assert len(set(matched.values())) == len(matched)  # one to one


def test_score_counts_a_wrong_edge_as_wrong(built):
    crsg = load_crsg(built[0] / "crsg.json")
    scene = scene_by_id("scene_1")
    obj, carrier = crsg.carried[0]
    other = next(c for c in crsg.carriers if c != carrier)
    broken = type(crsg)(
        crsg.name, crsg.instances, crsg.rooms, crsg.carriers, ((obj, other),) + crsg.carried[1:], crsg.others
    )
    assert score(broken, scene)["carried_precision"] < score(crsg, scene)["carried_precision"]


def test_show_prints_layers_and_rejects_a_bad_file(built, tmp_path):
    res = CliRunner().invoke(app, ["crsg", "show", str(built[0] / "crsg.json")])
    assert res.exit_code == 0 and "carrier" in res.output and "<-" in res.output
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    res = CliRunner().invoke(app, ["crsg", "show", str(bad)])
    assert res.exit_code == 2 and len(res.output.strip().splitlines()) == 1 and "bad.json" in res.output
    res = CliRunner().invoke(app, ["crsg", "build", "scene_99", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "scene_99" in res.output
