"""The 3D instance map (maps.instances) on hand-made frames: synthetic depth from ray-cast
boxes, label images and real ``Detection`` items, the real SBERT encoder and Open3D."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from openin_bench.maps.inputs import FrameLike, SurveyLike
from openin_bench.maps.instances import (
    FusionParams,
    fuse_instances,
    fuse_survey,
    largest_cluster,
    overlap_fraction,
    voxel_down,
)
from openin_bench.perception.detector import Detection, Detections
from openin_bench.perception.sbert import get_encoder
from synthetic_frames import CAMERA, Box, Frame, Survey, render
from openin_bench.types import CameraConfig, Pose2D


def cup(x: float, y: float, caption: str = "a red ceramic cup") -> Box:
    return Box((x - 0.06, y - 0.06, 0.75), (x + 0.06, y + 0.06, 0.87), caption, "cup", (200, 30, 30))


def test_synthetic_render_backprojects_onto_the_box():
    frame = render(Pose2D(0.0, 0.0, 0.0), [cup(1.5, 0.0)])
    assert len(frame.detections.items) == 1
    from openin_bench.nav.pointcloud import backproject

    pts = backproject(frame.depth, frame.pose, CAMERA, mask=frame.detections.label_image == 0)
    assert len(pts) > 20
    assert np.all(pts >= np.array([1.44 - 1e-3, -0.06 - 1e-3, 0.75 - 1e-3]))
    assert np.all(pts <= np.array([1.56 + 1e-3, 0.06 + 1e-3, 0.87 + 1e-3]))


def test_frames_are_structurally_accepted():
    frame = render(Pose2D(0.0, 0.0, 0.0), [cup(1.5, 0.0)])
    assert isinstance(frame, FrameLike)
    assert isinstance(Survey("s", CAMERA, (frame,), ()), SurveyLike)


def test_one_cup_seen_from_two_poses_is_one_instance_with_two_views():
    box = cup(1.5, 0.0)
    f1 = render(Pose2D(0.0, 0.0, 0.0), [box], confidence=0.9)
    f2 = render(Pose2D(1.5, -1.2, math.pi / 2), [box], confidence=0.7)  # from the side, 90 deg apart
    # same object, a different caption in the second view (colour confusion)
    f2 = Frame(
        f2.pose,
        f2.rgb,
        f2.depth,
        Detections(
            f2.detections.label_image,
            tuple(
                Detection("an orange ceramic cup", d.label, d.confidence, d.box, d.area_px) for d in f2.detections.items
            ),
        ),
    )
    instances = fuse_instances([f1, f2], CAMERA, get_encoder())
    assert len(instances) == 1
    inst = instances[0]
    assert inst.n_views == 2 and inst.frames == (0, 1)
    assert dict(inst.captions) == {"a red ceramic cup": 1, "an orange ceramic cup": 1}
    assert inst.labels == (("cup", 2),)
    assert inst.mean_confidence == pytest.approx(0.8)
    assert inst.mean_depth == pytest.approx(1.3, abs=0.1)  # 1.5 m to the box centre, near faces ~1.44
    np.testing.assert_allclose(inst.box_min, box.lo, atol=0.03)
    np.testing.assert_allclose(inst.box_max, box.hi, atol=0.03)
    # T_F: the count-weighted mean of the caption features, L2-normalised
    feats = get_encoder().encode(["a red ceramic cup", "an orange ceramic cup"])
    expected = feats.sum(axis=0) / np.linalg.norm(feats.sum(axis=0))
    np.testing.assert_allclose(inst.text_feature, expected, atol=1e-5)
    assert inst.text_feature.dtype == np.float32
    # best view: the larger mask; its crop has the detection box's shape, its histogram sums to 1
    areas = [f1.detections.items[0].area_px, f2.detections.items[0].area_px]
    best = int(np.argmax(areas))
    assert inst.best_view == (best, areas[best])
    x0, y0, x1, y1 = (f1, f2)[best].detections.items[0].box
    assert inst.crop.shape == (y1 - y0, x1 - x0, 3)
    assert inst.histogram.sum() == pytest.approx(1.0)
    assert inst.histogram.shape == (24,)
    # all mask pixels are (200, 30, 30): R bin 200*8//256 = 6, G and B bin 0 of their channel
    np.testing.assert_allclose(inst.histogram[[6, 8, 16]], 1.0 / 3, atol=1e-6)


def test_two_alike_cups_a_metre_apart_stay_two():
    boxes = [cup(1.5, -0.5), cup(1.5, 0.5)]
    frames = [render(Pose2D(0.0, 0.0, 0.0), boxes), render(Pose2D(0.3, -0.2, 0.2), boxes)]
    assert all(len(f.detections.items) == 2 for f in frames)
    instances = fuse_instances(frames, CAMERA, get_encoder())
    assert len(instances) == 2
    assert [i.n_views for i in instances] == [2, 2]
    ys = sorted(i.center[1] for i in instances)
    np.testing.assert_allclose(ys, [-0.5, 0.5], atol=0.05)
    assert [i.id for i in instances] == [0, 1]


def test_a_different_object_touching_the_cup_is_not_merged_into_it():
    book = Box((1.40, 0.06, 0.75), (1.62, 0.30, 0.79), "a blue paper book", "book", (30, 30, 200))
    frames = [
        render(Pose2D(0.0, 0.0, 0.0), [cup(1.5, 0.0), book]),
        render(Pose2D(0.2, 0.3, -0.1), [cup(1.5, 0.0), book]),
    ]
    instances = fuse_instances(frames, CAMERA, get_encoder())
    assert sorted(i.label for i in instances) == ["book", "cup"]


def test_single_views_are_dropped_unless_allowed():
    frames = [render(Pose2D(0.0, 0.0, 0.0), [cup(1.5, 0.0)])]
    assert fuse_instances(frames, CAMERA, get_encoder()) == ()
    kept = fuse_instances(frames, CAMERA, get_encoder(), FusionParams(min_views=1))
    assert len(kept) == 1 and kept[0].n_views == 1


def test_fuse_survey_reads_any_survey_like_object_and_is_deterministic():
    boxes = [cup(1.5, -0.5), cup(1.5, 0.5, "a white ceramic cup")]
    survey = Survey("hand", CAMERA, (render(Pose2D(0.0, 0.0, 0.0), boxes), render(Pose2D(0.3, -0.2, 0.2), boxes)), ())
    a, b = fuse_survey(survey, get_encoder()), fuse_survey(survey, get_encoder())
    assert len(a) == 2 and a == b
    assert {i.caption for i in a} == {"a red ceramic cup", "a white ceramic cup"}


def test_stride_follows_the_reference_width():
    assert FusionParams().stride(CameraConfig(160, 120)) == 1
    assert FusionParams().stride(CameraConfig(320, 240)) == 2
    assert FusionParams(pixel_stride=3).stride(CameraConfig(320, 240)) == 3


def test_point_cloud_helpers():
    rng = np.random.default_rng(0)
    blob = rng.normal(0.0, 0.02, (400, 3))
    voxels = voxel_down(blob, 0.025)
    assert 10 < len(voxels) < 400 and voxels.dtype == np.float32
    far = rng.normal(0.0, 0.01, (8, 3)) + np.array([3.0, 0.0, 0.0])
    kept = largest_cluster(np.concatenate([blob, far]).astype(np.float32), eps=0.1, min_points=3)
    assert len(kept) == 400 and np.all(kept[:, 0] < 1.0)
    assert overlap_fraction(blob, blob + np.array([0.01, 0, 0]), 0.05) == 1.0
    assert overlap_fraction(blob, blob + np.array([1.0, 0, 0]), 0.05) == 0.0


def test_maps_never_import_the_ground_truth_layers():
    root = Path(__file__).resolve().parents[1] / "openin_bench" / "maps"
    for path in root.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [("." * node.level) + (node.module or "")]
            for name in names:
                assert not any(
                    name.startswith(p)
                    for p in (
                        "openin_bench.sim",
                        "openin_bench.scenes",
                        "openin_bench.env",
                        "..sim",
                        "..scenes",
                        "..env",
                    )
                ), f"{path.name} imports {name}"
