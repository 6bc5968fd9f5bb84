"""Perception: real SBERT, the paper's RGB histogram, the simulated detector's noise model."""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest

from openin_bench.perception import (
    Detection,
    Detections,
    DetectorNoise,
    FrontEnd,
    ObjectFacts,
    Phantom,
    PhantomView,
    TextEncoder,
    detect,
    detect_with_sources,
    detection_masks,
    get_encoder,
    histogram_similarity,
    rgb_histogram,
)
from openin_bench.types import CameraConfig, Frame, Pose2D

# ---------------------------------------------------------------- SBERT


@pytest.fixture(scope="module")
def encoder() -> TextEncoder:
    return get_encoder()


def test_sbert_real_model_semantics(encoder):
    v = encoder.encode(["a black cup", "a dark mug", "a blue sofa"])
    assert v.shape == (3, 384) and v.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-5)
    assert encoder.similarity("a black cup", "a dark mug") > encoder.similarity("a black cup", "a blue sofa") + 0.2
    assert get_encoder() is encoder


def test_sbert_cache_does_not_reencode(encoder, monkeypatch):
    calls: list[list[str]] = []
    real = encoder.model.encode

    def counting(texts, **kw):
        calls.append(list(texts))
        return real(texts, **kw)

    monkeypatch.setattr(encoder.model, "encode", counting)
    texts = ["a teal kettle by a window", "an ochre scarf", "a teal kettle by a window"]
    first = encoder.encode(texts)
    assert calls == [["a teal kettle by a window"], ["an ochre scarf"]]  # misses only, deduplicated, each alone
    second = encoder.encode(["an ochre scarf", "a teal kettle by a window"])
    assert len(calls) == 2
    np.testing.assert_array_equal(second, first[[1, 0]])
    encoder.encode(["an ochre scarf", "a lilac umbrella"])
    assert calls[2] == ["a lilac umbrella"]
    assert encoder.encode([]).shape == (0, 384)


def test_sbert_vector_does_not_depend_on_neighbours_or_threads(encoder):
    """Batched with a longer text (padding) or on more torch threads, the last bits moved (about 1e-7)."""
    import torch

    text, long_neighbour = "a mug", "a bottle of water next to the sink in the kitchen by the window"
    encoder._cache.pop(text, None)
    alone = encoder.encode([text])[0].copy()
    encoder._cache.pop(text, None)
    torch.set_num_threads(2)
    try:
        encoder._cache.pop(long_neighbour, None)
        assert torch.get_num_threads() == 2
        beside = encoder.encode([long_neighbour, text])[1]
        assert torch.get_num_threads() == 2  # the caller's setting is left as it was
    finally:
        torch.set_num_threads(1)
    np.testing.assert_array_equal(beside, alone)


# ---------------------------------------------------------------- histogram


def _patch(color, shape=(20, 30)) -> np.ndarray:
    return np.broadcast_to(np.array(color, np.uint8), (*shape, 3)).copy()


def test_histogram_paper_bins_and_normalisation():
    rgb = np.zeros((2, 2, 3), np.uint8)
    rgb[0, 0] = (0, 31, 32)  # K=8: bins of width 32 -> R bin 0, G bin 0, B bin 1
    rgb[0, 1] = (255, 224, 223)  # R bin 7, G bin 7, B bin 6
    mask = np.array([[True, True], [False, False]])
    h = rgb_histogram(rgb, mask, bins=8)
    assert h.shape == (24,) and h.dtype == np.float32
    assert h.sum() == pytest.approx(1.0)
    expected = np.zeros(24)
    expected[[0, 7, 8 + 0, 8 + 7, 16 + 1, 16 + 6]] = 1 / 6
    np.testing.assert_allclose(h, expected, atol=1e-7)
    assert rgb_histogram(rgb, np.zeros((2, 2), bool)).sum() == 0.0


def test_histogram_similarity():
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, (40, 40, 3), dtype=np.uint8)
    mask = rng.random((40, 40)) < 0.5
    assert histogram_similarity(rgb_histogram(img, mask), rgb_histogram(img, mask.copy())) == pytest.approx(1.0)
    red, blue = rgb_histogram(_patch((200, 20, 20))), rgb_histogram(_patch((20, 40, 210)))
    dark_red = rgb_histogram(_patch((210, 25, 30)))  # same bins of width 32 as red
    assert histogram_similarity(red, blue) < 0.5
    assert histogram_similarity(red, dark_red) > 0.9
    assert histogram_similarity(red, np.zeros(24)) == 0.0


# ---------------------------------------------------------------- detector

CUP_COLORS = ("white", "red", "blue", "black", "green", "yellow")
FACTS = {
    "f1": ObjectFacts("coffee table", "brown", "wooden", True),
    "o1": ObjectFacts("cup", "black", "ceramic", colors=CUP_COLORS),
    "o2": ObjectFacts("bottle", "green", "glass"),
    "o3": ObjectFacts("book", "red", "paper"),
    "o4": ObjectFacts("remote", "grey", "plastic"),
}
CAMERA = CameraConfig(320, 240)
SQUARE = Phantom("vase", ("blue", "white"), "ceramic", (PhantomView(0.0, (0.12, 0.3), np.ones((8, 8), bool)),))
CLEAN = DetectorNoise(label_confusion_near=0.0, color_confusion_near=0.0, miss_prob=0.0, lookalike_prob=0.0)


def _front(phantoms=()) -> FrontEnd:
    return FrontEnd(FACTS, CAMERA, tuple(phantoms))


def _frame(regions, shape=(240, 320), background_depth=3.0, pose=Pose2D(0.0, 0.0, 0.0)) -> Frame:
    """regions: (scene id, (x0, y0, x1, y1), depth) painted in order."""
    h, w = shape
    instance = np.full((h, w), -1, np.int32)
    depth = np.full((h, w), background_depth, np.float32)
    rgb = np.full((h, w, 3), 200, np.uint8)
    ids = tuple(dict.fromkeys(r[0] for r in regions))
    for sid, (x0, y0, x1, y1), d in regions:
        instance[y0:y1, x0:x1] = ids.index(sid)
        depth[y0:y1, x0:x1] = d
    return Frame(rgb, depth, instance, ids, pose)


def _single(sid, box, depth, detector_seed, noise=DetectorNoise(), frame_seed=0) -> Detections:
    """One region seen by the detector whose identity is ``detector_seed``."""
    return detect(
        _frame([(sid, box, depth)]),
        _front(),
        np.random.default_rng(frame_seed),
        dataclasses.replace(noise, seed=detector_seed),
    )


def _many_instances(n=15) -> Frame:
    regions = [("f1", (0, 150, 320, 240), 2.0)]
    for k in range(n - 1):
        sid = f"o{k + 1}"
        FACTS.setdefault(sid, ObjectFacts(("cup", "mug", "bowl", "vase", "book")[k % 5], "blue", "ceramic"))
        x, y = 10 + (k % 7) * 44, 20 + (k // 7) * 60
        regions.append((sid, (x, y, x + 30, y + 40), 1.0 + 0.4 * k))
    return _frame(regions)


def _auc(low, high) -> float:
    """P(a draw of ``high`` exceeds a draw of ``low``)."""
    low, high = np.asarray(low)[:, None], np.asarray(high)[None, :]
    return float((high > low).mean() + 0.5 * (high == low).mean())


def test_confidence_falls_with_distance_and_small_area():
    big = (100, 80, 160, 160)
    near = [d.confidence for s in range(200) for d in _single("o1", big, 1.0, s).items]
    far = [d.confidence for s in range(200) for d in _single("o1", big, 6.0, s).items]
    tiny = [d.confidence for s in range(200) for d in _single("o1", (100, 80, 105, 86), 1.0, s).items]
    assert np.mean(near) > np.mean(far) + 0.2
    assert np.mean(near) > np.mean(tiny) + 0.2
    assert 0 < min(near + far + tiny) and max(near + far + tiny) < 1
    tiny_far = [d for s in range(200) for d in _single("o1", (100, 80, 105, 86), 6.0, s).items]
    assert len(tiny_far) < 0.8 * len(near)  # low confidence (small and far) is missed
    assert _single("o1", (100, 80, 104, 84), 1.0, 0).items == ()  # 16 px < min_area_px


def test_confusions_grow_with_distance_stay_plausible_and_carry_no_confidence_penalty():
    def detections(depth):
        return [d for s in range(400) for d in _single("o1", (100, 80, 160, 160), depth, s).items]

    near, far = detections(1.0), detections(6.0)
    label_near, label_far = (np.mean([d.label != "cup" for d in ds]) for ds in (near, far))
    color_near, color_far = (np.mean(["black" not in d.caption for d in ds]) for ds in (near, far))
    assert label_far > label_near + 0.15 and color_far > color_near + 0.15
    assert {d.label for d in far} <= {"cup", "mug", "bowl"}  # labels that exist in the homes
    assert {d.caption.split()[1] for d in far} <= {"black", "blue"}  # neighbour hues a cup comes in
    confused = [d.confidence for d in far if d.label != "cup"]
    correct = [d.confidence for d in far if d.label == "cup"]
    assert 0.4 < _auc(confused, correct) < 0.6  # right and wrong labels overlap


def test_errors_persist_per_view_bin_and_differ_across_bins():
    facts = dict(FACTS, o9=ObjectFacts("cup", "black", "ceramic", False, (3.0, 0.0, 0.8), CUP_COLORS))
    front = FrontEnd(facts, CAMERA)
    noise = dataclasses.replace(DetectorNoise(), label_confusion_near=0.5, color_confusion_near=0.5)

    def seen(pose, frame_seed):
        dets = detect(
            _frame([("o9", (100, 80, 160, 160), 2.0)], pose=pose), front, np.random.default_rng(frame_seed), noise
        )
        return [(d.label, d.caption) for d in dets.items]

    same_bin = [seen(Pose2D(1.6 + 0.05 * k, -0.02 * k, 0.0), k) for k in range(8)]  # one sector, one octave
    assert all(s == same_bin[0] for s in same_bin)  # nearby views repeat the same error
    around = {
        tuple(seen(Pose2D(3.0 + 1.5 * np.cos(a), 1.5 * np.sin(a), 0.0), 0))
        for a in np.linspace(0.2, 2 * np.pi, 8, endpoint=False)
    }
    assert len(around) > 1  # other sides of the object are judged afresh


def test_phantoms_are_metric_silhouettes_on_carrier_tops():
    noise = dataclasses.replace(CLEAN, phantom_prob=1.0, phantom_bias=3.0)
    steep = PhantomView(45.0, (0.5, 0.5), np.ones((4, 4), bool))  # not the elevation of this view
    phantom = Phantom("vase", ("blue", "white"), "ceramic", (SQUARE.views[0], steep))
    heights = {}
    for depth in (1.5, 3.0):
        frame = _frame([("f1", (40, 150, 280, 240), depth)], background_depth=6.0)
        dets, sources = detect_with_sources(frame, _front([phantom]), np.random.default_rng(0), noise)
        (k,) = [i for i, s in enumerate(sources) if s is None]
        det, mask = dets.items[k], dets.label_image == k
        assert det.label == "vase" and det.caption in ("a blue ceramic vase", "a white ceramic vase")
        ys, _ = np.nonzero(mask)
        assert ys.min() >= 150 and (frame.instance[mask] == 0).all()  # on the carrier, nowhere else
        heights[depth] = det.box[3] - det.box[1]
        assert heights[depth] == pytest.approx(0.3 * CAMERA.focal_px / depth, abs=1.5)
    assert heights[1.5] == pytest.approx(2 * heights[3.0], abs=2)


def test_phantom_confidence_is_cut_like_any_detection():
    frame = _frame([("f1", (40, 150, 280, 240), 5.0)], background_depth=8.0)
    confidences = []
    for seed in range(300):
        noise = dataclasses.replace(CLEAN, seed=seed, phantom_prob=1.0)
        dets, sources = detect_with_sources(frame, _front([SQUARE]), np.random.default_rng(seed), noise)
        confidences += [d.confidence for d, s in zip(dets.items, sources) if s is None]
    assert 20 < len(confidences) < 300  # some fall under min_confidence and are not reported
    assert min(confidences) >= CLEAN.min_confidence


def test_false_positive_confidence_has_a_tail_above_every_threshold():
    """The reference setting of the detector's docstring: phantoms reach 0.55 and 0.7 at the
    documented rates, overlapping a real object of about the same size at the same depth."""
    frame = _frame([("f1", (0, 140, 320, 240), 3.5), ("o1", (150, 125, 157, 139), 3.5)], background_depth=8.0)
    phantom, cup = [], []
    for seed in range(400):
        noise = dataclasses.replace(DetectorNoise(), seed=seed, phantom_prob=1.0)
        dets, sources = detect_with_sources(frame, _front([SQUARE]), np.random.default_rng(seed), noise)
        phantom += [d.confidence for d, s in zip(dets.items, sources) if s is None]
        cup += [d.confidence for d, s in zip(dets.items, sources) if s == "o1"]
    phantom, cup = np.array(phantom), np.array(cup)
    assert len(phantom) == 400 and len(cup) == 389
    rates = [float((phantom >= tau).mean()) for tau in (0.4, 0.55, 0.7)]
    assert rates == pytest.approx([0.87, 0.645, 0.28], abs=0.03)
    assert [float((cup >= tau).mean()) for tau in (0.4, 0.55, 0.7)] == pytest.approx([0.84, 0.55, 0.22], abs=0.03)


def test_caption_grammar_is_the_same_for_every_kind():
    det = _single("o1", (100, 80, 160, 160), 1.0, 3, CLEAN).items
    assert [(d.caption, d.label) for d in det] == [("a black ceramic cup", "cup")]
    table = _single("f1", (0, 150, 320, 240), 1.0, 3, CLEAN).items
    assert table[0].caption in {"a brown wooden coffee table", "a brown wooden side table", "a brown wooden nightstand"}


def test_seeded_determinism_and_shuffle():
    frame = _many_instances()
    a = detect(frame, _front(), np.random.default_rng(7))
    b = detect(frame, _front(), np.random.default_rng(7))
    assert a.items == b.items and np.array_equal(a.label_image, b.label_image)
    c = detect(frame, _front(), np.random.default_rng(8))
    assert [d.box for d in a.items] != [d.box for d in c.items]


def test_no_ground_truth_leaks():
    assert {f.name for f in dataclasses.fields(Detection)} == {"caption", "label", "confidence", "box", "area_px"}
    assert {f.name for f in dataclasses.fields(Detections)} == {"label_image", "items"}
    frame = _many_instances()
    for seed in range(20):
        dets = detect(frame, _front(), np.random.default_rng(seed))
        for d in dets.items:
            for value in dataclasses.astuple(d):
                text = str(value)
                assert not any(sid in text.split() for sid in frame.ids), text


def test_label_image_indexes_items():
    frame = _many_instances()
    noise = dataclasses.replace(CLEAN, phantom_prob=1.0, phantom_bias=3.0, min_confidence=0.0)
    dets, sources = detect_with_sources(frame, _front([SQUARE]), np.random.default_rng(1), noise)
    assert dets.label_image.dtype == np.int16 and dets.label_image.shape == frame.instance.shape
    masks = detection_masks(dets)
    assert len(masks) == len(dets.items) == len(frame.ids) + 1  # every instance and one phantom
    phantom = masks[sources.index(None)]
    for mask, det, sid in zip(masks, dets.items, sources):
        assert int(mask.sum()) == det.area_px
        ys, xs = np.nonzero(mask)
        assert det.box == (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1)
        if sid is not None:
            np.testing.assert_array_equal(mask, (frame.instance == frame.ids.index(sid)) & ~phantom)
    assert detect(_frame([]), _front(), np.random.default_rng(0)).label_image.max() <= 0


def test_detector_is_fast():
    frame = _many_instances()
    rng = np.random.default_rng(0)
    front = _front([SQUARE])
    detect(frame, front, rng)
    t = time.perf_counter()
    for _ in range(20):
        detect(frame, front, rng)
    assert (time.perf_counter() - t) / 20 < 0.05


def test_instance_stats_match_a_per_instance_reference():
    """Index, area, median depth (mean of the two middle values) and box of every instance with
    enough pixels, against plain per-instance numpy; the counts as ``detect`` passes them."""
    from openin_bench.perception.detector import _instance_stats
    from openin_bench.perception.pixel_stats import row_runs

    rng = np.random.default_rng(3)
    instance = rng.integers(-1, 6, (30, 40)).astype(np.int32)
    instance[5:9, 10:30] = 6  # one large instance, one with too few pixels
    instance[instance == 2] = -1
    instance[0, 0] = 2
    depth = rng.uniform(0.5, 6.0, instance.shape).astype(np.float32)
    counts = np.bincount(instance.ravel() + 1, minlength=8)
    stats = _instance_stats(row_runs(instance), depth, 20, counts)
    expected = [k for k in range(7) if (instance == k).sum() >= 20]
    assert stats["index"].tolist() == expected and 2 not in expected
    for j, k in enumerate(expected):
        ys, xs = np.nonzero(instance == k)
        d = np.sort(depth[instance == k])
        assert stats["area"][j] == len(d)
        assert stats["depth"][j] == np.float32(0.5) * (d[(len(d) - 1) // 2] + d[len(d) // 2])
        assert stats["box"][j].tolist() == [xs.min(), ys.min(), xs.max() + 1, ys.max() + 1]


def _numpy_raster(tris: np.ndarray, px: int) -> np.ndarray:
    """Every pixel centre against every triangle's three edge functions (row 0 at the bottom)."""
    gx, gy = np.meshgrid(np.arange(px) + 0.5, np.arange(px) + 0.5)
    qx, qy = gx.ravel()[:, None], gy.ravel()[:, None]
    a, b, c = tris[None, :, 0], tris[None, :, 1], tris[None, :, 2]
    d = [
        (v[..., 0] - u[..., 0]) * (qy - u[..., 1]) - (v[..., 1] - u[..., 1]) * (qx - u[..., 0])
        for u, v in ((a, b), (b, c), (c, a))
    ]
    negative = (d[0] < 0) | (d[1] < 0) | (d[2] < 0)
    positive = (d[0] > 0) | (d[1] > 0) | (d[2] > 0)
    return (~(negative & positive)).any(axis=1).reshape(px, px)


def test_silhouette_raster_equals_every_pixel_against_every_triangle():
    """The compiled raster tests each triangle's box only: the same pixels as testing them all, on
    random triangles (slivers, off-raster corners, shared vertices) and on the phantoms of a home."""
    from openin_bench.env import front_end
    from openin_bench.env.episodes import scene_by_id

    rng = np.random.default_rng(5)
    for size in (1, 7, 60):
        tris = rng.uniform(-4, 36, (size, 3, 2))
        tris[: size // 2, 2] = tris[: size // 2, 0] + 1e-7 * (tris[: size // 2, 1] - tris[: size // 2, 0])  # slivers
        tris[-1, 1] = tris[0, 1]
        assert np.array_equal(front_end.raster_triangles(tris, 32), _numpy_raster(tris, 32))
    seen = []
    original = front_end.raster_triangles
    front_end._phantom.cache_clear()
    try:
        front_end.raster_triangles = lambda tris, px: seen.append((tris, px)) or original(tris, px)
        front_end.phantoms(scene_by_id("scene_1"))
    finally:
        front_end.raster_triangles = original
        front_end._phantom.cache_clear()
    assert len(seen) >= 16
    for tris, px in seen:
        assert np.array_equal(original(tris, px), _numpy_raster(tris, px))
