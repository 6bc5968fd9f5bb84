"""The offline-map query benchmark (paper Table I): the query set, the success rule, the CLI, a run."""

from __future__ import annotations

import csv
import gzip
import json
import math
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from openin_bench.cli import app
from openin_bench.env.episodes import scene_by_id
from openin_bench.env.instructions import DEMANDS
from openin_bench.query.config import QueryError, load_query_bench
from openin_bench.query.generate import (
    apportion,
    generate_queries,
    load_queries,
    queries_bytes,
    queries_path,
    save_queries,
)
from openin_bench.query.scoring import GTInstance, bootstrap_interval, gt_instances, score

TASKS = Path(__file__).resolve().parents[1] / "tasks"
MIN_CARRIER_QUERIES = 10  # instance queries that need the carrier relation
MIN_COLOR_QUERIES = 10  # instance queries that need the colour


@pytest.fixture(scope="module")
def bench():
    config, path = load_query_bench("query-v0")
    return config, path, load_queries(config, queries_path(config, path))


def _carrier_kind(scene, obj) -> str:
    return scene.furniture_by_id(obj.carrier_id).kind


# ---------------------------------------------------------------- the query set


def test_the_committed_file_is_what_the_yaml_generates(bench):
    config, path, _ = bench
    assert path == TASKS / "query-v0.yaml"
    assert queries_path(config, path).read_bytes() == queries_bytes(config, generate_queries(config))


def test_counts_follow_the_paper(bench):
    config, _, queries = bench
    assert len(queries) == 85
    kinds = [q.kind for q in queries]
    assert (kinds.count("semantic"), kinds.count("instance"), kinds.count("demand")) == (15, 42, 28)
    assert [s.scene for s in config.scenes] == [f"scene_{i}" for i in range(1, 6)]
    per_scene = [sum(q.scene_id == s.scene for q in queries) for s in config.scenes]
    assert per_scene == [14, 19, 17, 17, 18]  # as many per scene as the paper's Table I
    assert len({q.id for q in queries}) == 85
    instance = [q for q in queries if q.kind == "instance"]
    modalities = [q.modality for q in instance]
    assert (modalities.count("text"), modalities.count("image"), modalities.count("both")) == (25, 9, 8)
    assert all(q.modality == "text" for q in queries if q.kind != "instance")


def test_every_querys_targets_are_exactly_what_satisfies_it(bench):
    _, _, queries = bench
    for q in queries:
        scene = scene_by_id(q.scene_id)
        want = {
            o.id
            for o in scene.objects
            if o.category in q.categories
            and (q.color is None or o.color == q.color)
            and (q.carrier is None or _carrier_kind(scene, o) == q.carrier)
        }
        assert want and set(q.target_ids) == want, q
        if q.kind == "semantic":
            assert len(q.categories) == 1 and q.categories[0] in q.text and q.color is q.carrier is None
        elif q.kind == "demand":
            assert q.categories == DEMANDS[q.text]
        else:
            assert len(q.categories) == 1
            if q.modality == "image":
                assert q.text == "" and q.color is not None and q.carrier is None
            else:
                assert q.categories[0] in q.text
                assert q.color is None or f" {q.color} " in q.text
                assert q.carrier is None or q.text.endswith(f" on the {q.carrier}.")
        # image and both show one of the targets; text shows nothing
        assert (q.image_target_id in q.target_ids) if q.modality != "text" else q.image_target_id is None


def test_instance_queries_need_the_carrier_or_the_colour(bench):
    _, _, queries = bench
    need_carrier = need_color = 0
    for q in queries:
        if q.kind != "instance":
            continue
        scene = scene_by_id(q.scene_id)
        others = [o for o in scene.objects if o.category == q.categories[0] and o.id not in q.target_ids]
        alike_elsewhere = [
            o
            for o in others
            if (q.color is None or o.color == q.color)
            and q.carrier is not None
            and _carrier_kind(scene, o) != q.carrier
        ]
        other_color = [
            o
            for o in others
            if q.color is not None
            and o.color != q.color
            and (q.carrier is None or _carrier_kind(scene, o) == q.carrier)
        ]
        assert q.needs_carrier == bool(alike_elsewhere), q
        assert q.needs_color == bool(other_color), q
        need_carrier += bool(alike_elsewhere) and q.modality != "image"
        need_color += bool(other_color) and q.modality != "image"
        assert q.needs_carrier or q.needs_color, q  # no instance query is answerable by category alone
    assert need_carrier >= MIN_CARRIER_QUERIES
    assert need_color >= MIN_COLOR_QUERIES


def test_apportioning_keeps_the_total_and_the_proportions():
    labels = apportion({"text": 0.6, "image": 0.2, "both": 0.2}, 42, ("text", "image", "both"))
    assert len(labels) == 42 and labels.count("text") == 25 and {labels.count("image"), labels.count("both")} == {9, 8}
    assert apportion({"color": 1.0, "carrier": 0.0}, 3, ("color", "carrier")) == ["color"] * 3


# ---------------------------------------------------------------- the success rule

CUP_A = GTInstance("o1", "object", "white cup", (1.0, 1.0, 0.80))
CUP_B = GTInstance("o2", "object", "black cup", (3.0, 1.0, 0.80))
TABLE = GTInstance("f1", "furniture", "dining table", (1.0, 1.0, 0.37))
HAND_MADE = (CUP_A, CUP_B, TABLE)


def test_an_answer_on_a_target_succeeds():
    out = score((1.0, 1.0, 0.80), ["o1"], HAND_MADE)
    assert out.success and out.nearest_id == "o1" and out.nearest_distance == 0.0
    assert score((1.2, 1.0, 0.80), ["o1"], HAND_MADE).success  # 0.2 m off


def test_an_answer_0_3_m_from_the_target_fails():
    out = score((1.3, 1.0, 0.80), ["o1"], HAND_MADE)
    assert not out.success and out.nearest_id == "o1" and math.isclose(out.nearest_distance, 0.3)


def test_an_answer_nearest_a_non_target_fails():
    out = score((3.0, 1.0, 0.80), ["o1"], HAND_MADE)  # on the other cup
    assert not out.success and out.nearest_id == "o2" and math.isclose(out.target_distance, 2.0)
    out = score((1.0, 1.0, 0.50), ["o1"], HAND_MADE)  # the table's box centre is nearer than the cup's
    assert not out.success and out.nearest_id == "f1" and out.target_distance < 0.31
    assert not score((math.nan, 1.0, 0.8), ["o1"], HAND_MADE).success


def test_ground_truth_instances_are_objects_and_furniture_box_centres():
    scene = scene_by_id("scene_1")
    gt = {g.id: g for g in gt_instances(scene)}
    assert len(gt) == len(scene.objects) + len(scene.furniture)
    o = scene.objects[0]
    assert gt[o.id].centre == pytest.approx((o.position[0], o.position[1], o.position[2] + o.size[2] / 2))
    f = scene.furniture[0]
    assert gt[f.id].centre == pytest.approx((f.center[0], f.center[1], f.size[2] / 2))
    # an answer at a real object's box centre succeeds for it
    assert score(gt[o.id].centre, [o.id], tuple(gt.values())).success


def test_bootstrap_interval_is_seeded_and_brackets_the_rate():
    s = [True] * 7 + [False] * 3
    lo, hi = bootstrap_interval(s, 1000, seed=3)
    assert (lo, hi) == bootstrap_interval(s, 1000, seed=3)
    assert lo < 0.7 < hi and 0.0 <= lo and hi <= 1.0
    assert bootstrap_interval([True] * 5) == (1.0, 1.0)
    assert all(math.isnan(v) for v in bootstrap_interval([]))


# ---------------------------------------------------------------- files and the command line


def _write_yaml(tmp_path: Path, **changes) -> Path:
    data = yaml.safe_load((TASKS / "query-v0.yaml").read_text())
    data.update(changes)
    path = tmp_path / "query-tiny.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _one_line_error(args, message):
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 2, res.output
    assert message in res.output and len(res.output.strip().splitlines()) == 1, res.output


def test_a_bad_yaml_field_is_one_line_naming_file_and_field(tmp_path):
    path = _write_yaml(tmp_path, modalities={"text": 1.0})
    _one_line_error(["query", "generate", str(path)], f"{path}: field modalities: Extra inputs are not permitted")
    path = _write_yaml(tmp_path, scenes=[{"scene": "scene_1", "semantic": -1}])
    _one_line_error(["query", "generate", str(path)], "field scenes.0.semantic")
    with pytest.raises(QueryError, match="unknown query set 'query-v9'"):
        load_query_bench("query-v9")


def test_a_missing_scene_is_one_line(tmp_path):
    path = _write_yaml(tmp_path, scenes=[{"scene": "scene_9", "semantic": 1}])
    _one_line_error(["query", "generate", str(path)], "scene 'scene_9'")


def test_an_unknown_map_is_one_line(tmp_path):
    _one_line_error(
        ["query", "run", "query-v0", "--maps", "crsg,vlmap", "--out", str(tmp_path / "run")],
        "unknown map 'vlmap'; did you mean vlmap-like?",
    )
    assert not (tmp_path / "run").exists()


def test_a_damaged_or_stale_query_file_is_one_line(tmp_path):
    path = _write_yaml(tmp_path)
    config, _ = load_query_bench(str(path))
    target = save_queries(config, generate_queries(config), queries_path(config, path))
    good = target.read_bytes()
    target.write_bytes(good[: len(good) // 2])
    _one_line_error(["query", "run", str(path), "--maps", "crsg", "--out", str(tmp_path / "run")], "unreadable")
    target.write_bytes(gzip.compress(b'{"format": 1, "name": "query-v0", "version": 0, "source": "x"}'))
    with pytest.raises(QueryError, match="field source: .*stale file"):
        load_queries(config, target)
    target.unlink()
    with pytest.raises(QueryError, match="missing; run `openin-bench query generate query-v0`"):
        load_queries(config, target)


# ---------------------------------------------------------------- a small end-to-end run


def test_a_small_run_writes_answers_table_and_figure(tmp_path):
    from openin_bench.maps.query import MAP_NAMES

    path = _write_yaml(
        tmp_path,
        scenes=[{"scene": "scene_1", "semantic": 1, "instance": 2, "demand": 1}],
        camera={"width": 160, "height": 120},
        bootstrap={"resamples": 200, "seed": 1},
    )
    res = CliRunner().invoke(app, ["query", "generate", str(path)])
    assert res.exit_code == 0, res.output
    config, _ = load_query_bench(str(path))
    queries = load_queries(config, queries_path(config, path))
    assert [q.kind for q in queries] == ["semantic", "instance", "instance", "demand"]
    assert any(q.modality == "image" for q in queries)  # the image path (studio + detections) runs too
    out = tmp_path / "run"
    res = CliRunner().invoke(app, ["query", "run", str(path), "--maps", ",".join(MAP_NAMES), "--out", str(out)])
    assert res.exit_code == 0, res.output
    lines = [json.loads(s) for s in (out / "answers.jsonl").read_text().splitlines()]
    assert len(lines) == len(MAP_NAMES) * len(queries)
    assert {(a["map"], a["query_id"]) for a in lines} == {(m, q.id) for m in MAP_NAMES for q in queries}
    for a in lines:
        assert len(a["position"]) == 3 and isinstance(a["success"], bool) and "searched" in a
        if a["success"]:
            assert a["nearest_id"] in a["target_ids"] and a["nearest_distance"] <= 0.25
    with open(out / "query_sr.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["map"] for r in rows] == list(MAP_NAMES)
    for group in ("", "scene_1_", "semantic_", "instance_", "demand_", "text_", "image_", "both_"):
        for col in ("n", "successes", "SR", "SR_lo", "SR_hi"):
            assert f"{group}{col}" in rows[0], f"{group}{col}"
    for r in rows:
        assert int(r["n"]) == len(queries)
        ok = sum(a["success"] for a in lines if a["map"] == r["map"])
        assert int(r["successes"]) == ok and float(r["SR"]) == pytest.approx(ok / len(queries), abs=1e-4)
        assert float(r["SR_lo"]) <= float(r["SR"]) <= float(r["SR_hi"])
    assert (out / "queries.png").stat().st_size > 10_000
    assert json.loads((out / "config.json").read_text())["camera"]["width"] == 160
