"""The openin agent's per-frame shortcuts give bit-for-bit what the code they replaced gave.

Each test keeps the replaced code as a reference and compares on random inputs: the per-cell
means of ``largest_cluster`` (``np.add.at``), the KD-tree searches of ``overlap_fraction``
(unpruned) and ``LiveCRSG._match_carrier``'s per-carrier loop.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from openin_bench.maps.adaptation import AdaptParams, LiveCRSG
from openin_bench.maps.crsg import CRSG
from openin_bench.maps.instances import Instance, Observation, cell_means, overlap_fraction
from openin_bench.perception.sbert import cosines
from synthetic_frames import box_instance


def _blobs(rng: np.random.Generator) -> np.ndarray:
    """A few float32 blobs of points, some far apart, some touching."""
    parts = [
        rng.normal(rng.uniform(-3, 3, 3), rng.uniform(0.02, 0.3), (int(rng.integers(1, 400)), 3))
        for _ in range(int(rng.integers(1, 5)))
    ]
    return np.concatenate(parts).astype(np.float32)


def test_cell_means_equal_the_add_at_sums_bit_for_bit():
    """``largest_cluster``'s cell means: the ``np.add.at`` sums they replace, on blobs cut into its cells."""
    rng = np.random.default_rng(10)
    for _ in range(60):
        points = _blobs(rng)
        keys = np.floor(points / float(rng.choice([0.05, 0.083]))).astype(np.int64)
        _, cell, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        cell = cell.reshape(-1)
        want = np.zeros((len(counts), 3))
        np.add.at(want, cell, points)
        want /= counts[:, None]
        got = cell_means(points, cell, counts)
        assert got.dtype == want.dtype and np.array_equal(got, want)


def test_overlap_fraction_on_a_tree_equals_the_unpruned_search():
    rng = np.random.default_rng(11)
    for _ in range(60):
        target, query = _blobs(rng), _blobs(rng)
        query[: len(query) // 3] = target[rng.integers(0, len(target), len(query) // 3)]  # some exact hits
        distance = float(rng.choice([0.05, 0.1, 0.3]))
        tree = cKDTree(target)
        want = float(np.mean(tree.query(np.asarray(query, np.float64))[0] < distance))
        assert overlap_fraction(query, tree, distance) == want


def _match_carrier_loop(graph: LiveCRSG, obs: Observation, sub, features) -> int | None:
    """``LiveCRSG._match_carrier`` as it was: every test per carrier in a Python loop."""
    p = graph.params
    if not graph.is_carrier_label(obs.label):
        return None
    lo, hi = obs.points.min(axis=0), obs.points.max(axis=0)
    centre, extent = 0.5 * (lo + hi), float(max(hi[0] - lo[0], hi[1] - lo[1]))
    best, best_key = None, None
    for c in sub:
        inst = graph.carriers[c]
        cmin, cmax = np.array(inst.box_min), np.array(inst.box_max)
        if np.any(centre < cmin - p.carrier_center_pad_m) or np.any(centre > cmax + p.carrier_center_pad_m):
            continue
        if extent > max(cmax[0] - cmin[0], cmax[1] - cmin[1]) + p.carrier_size_slack_m:
            continue
        sim = float(cosines(inst.text_feature, features[obs.caption]))
        if sim < p.carrier_min_sim:
            continue
        share = float(np.mean(graph._trees[c].query(np.asarray(obs.points, np.float64))[0] < p.overlap_m))
        if share < p.carrier_overlap:
            continue
        key = (share + sim, -c)
        if best_key is None or key > best_key:
            best, best_key = c, key
    return best


def _carrier(i: int, rng: np.random.Generator, feature: np.ndarray) -> Instance:
    """A carrier instance: random points filling a random box on the floor."""
    lo = np.array([rng.uniform(-3, 3), rng.uniform(-3, 3), 0.0])
    points = (lo + rng.random((400, 3)) * rng.uniform(0.2, 1.5, 3)).astype(np.float32)
    return box_instance(i, None, None, f"carrier {i}", "table", feature, n_views=3, points=points)


def _unit(rng: np.random.Generator, base: np.ndarray, noise: float) -> np.ndarray:
    v = base + noise * rng.normal(size=base.shape)
    return (v / np.linalg.norm(v)).astype(np.float32)


def test_match_carrier_equals_the_per_carrier_loop():
    rng = np.random.default_rng(12)
    base = _unit(rng, np.zeros(384), 1.0)
    matched = 0
    for trial in range(25):
        instances = [_carrier(i, rng, _unit(rng, base, 0.05)) for i in range(int(rng.integers(1, 9)))]
        crsg = CRSG("random", tuple(instances), (), tuple(i.id for i in instances), (), ())
        graph = LiveCRSG(crsg, (), lambda label: float(label == "table"), AdaptParams())
        features = {}
        for k in range(20):
            source = instances[int(rng.integers(len(instances)))]
            part = source.points[rng.random(len(source.points)) < rng.uniform(0.05, 1.0)]
            if len(part) < 2:
                continue
            points = (part + rng.normal(0, rng.choice([0.0, 0.02, 0.3]), part.shape)).astype(np.float32)
            if rng.random() < 0.3:  # stretched past the carrier's size (the size test decides)
                points = np.concatenate([points, points[:5] + rng.uniform(-1.0, 1.0, 3).astype(np.float32)])
            caption = f"caption {trial} {k}"
            features[caption] = _unit(rng, base, float(rng.choice([0.01, 0.1, 1.0])))
            label = "table" if rng.random() < 0.9 else "cup"
            sub = [i.id for i in instances if rng.random() < 0.8]
            o = Observation(0, k, points, caption, label, 0.8, 1.5, len(points))
            want = _match_carrier_loop(graph, o, sub, features)
            assert graph._match_carrier(o, sub, features) == want
            matched += want is not None
    assert matched > 50  # the comparison saw real matches, not only rejections


@pytest.mark.parametrize("sub", [[], [0]])
def test_match_carrier_without_candidates_or_with_one(sub):
    inst = box_instance(0, (0.0, 0.0, 0.0), (1.0, 1.0, 0.7), "a table", "table", np.eye(384, dtype=np.float32)[0])
    graph = LiveCRSG(CRSG("one", (inst,), (), (0,), (), ()), (), lambda label: 1.0, AdaptParams())
    o = Observation(0, 0, inst.points[:200], "a table", "table", 0.8, 1.5, 200)
    assert graph._match_carrier(o, sub, {"a table": inst.text_feature}) == (0 if sub else None)
