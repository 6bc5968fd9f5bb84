"""The ofm agent's array semantic map (``agents.ofm_kernels``) against the dict channel it replaced."""

from __future__ import annotations

import numpy as np
import pytest

from scipy import ndimage

from openin_bench.agents.ofm import _Channel
from openin_bench.agents.ofm_kernels import close_square


class DictChannel:
    """The channel as it was: flat cell -> hit count and -> ids of the detections that hit it, in insertion order."""

    def __init__(self) -> None:
        self.counts: dict[int, int] = {}
        self.dets: dict[int, list[int]] = {}
        self.colors: list[str | None] = []

    def add(self, cells, hits, color) -> None:
        det = len(self.colors)
        self.colors.append(color)
        for c, n in zip(cells.tolist(), hits.tolist()):
            if c in self.counts:
                self.counts[c] += n
                self.dets[c].append(det)
            else:
                self.counts[c], self.dets[c] = n, [det]


def same(channel: _Channel, ref: DictChannel) -> bool:
    """Same cells in the same order, same counts, same detections per cell, same colours."""
    dets: dict[int, list[int]] = {}
    for p, det in zip(channel._hit[: channel._hits].tolist(), channel._hit_by[: channel._hits].tolist()):
        dets.setdefault(int(channel.cells[p]), []).append(det)
    return (
        channel.cells.tolist() == list(ref.counts)
        and channel.counts.tolist() == list(ref.counts.values())
        and dets == ref.dets
        and channel.colors == ref.colors
        and np.array_equal(np.sort(channel.cells), channel._ascending[: channel.n])
    )


@pytest.mark.parametrize("seed", range(30))
def test_channel_matches_the_dict_channel(seed):
    rng = np.random.default_rng(seed)
    span = int(rng.integers(1, 400))
    channel, ref = _Channel(), DictChannel()
    for step in range(int(rng.integers(1, 40))):
        cells = np.flatnonzero(rng.random(span) < rng.random() * 0.3)  # distinct, ascending; some adds empty
        hits = rng.integers(1, 20, len(cells))
        color = rng.choice([None, "red", "blue"])
        channel.add(cells, hits, color)
        ref.add(cells, hits, color)
        assert same(channel, ref), step


def test_channel_refuses_cells_out_of_order():
    channel = _Channel()
    with pytest.raises(ValueError, match="ascending"):
        channel.add(np.array([5, 3]), np.array([1, 1]), None)
    with pytest.raises(ValueError, match="ascending"):
        channel.add(np.array([3, 3]), np.array([1, 1]), None)


def test_detections_hitting_a_set_of_cells():
    channel = _Channel()
    channel.add(np.array([1, 2, 3]), np.ones(3, np.int64), "red")  # detection 0
    channel.add(np.array([3, 9]), np.ones(2, np.int64), None)  # detection 1
    channel.add(np.array([7]), np.ones(1, np.int64), "blue")  # detection 2
    inside = np.zeros(channel.n, bool)
    inside[channel.cells.tolist().index(9)] = True
    assert channel.detections_hitting(inside).tolist() == [1]
    inside[channel.cells.tolist().index(1)] = True
    assert channel.detections_hitting(inside).tolist() == [0, 1]
    assert channel.detections_hitting(np.zeros(channel.n, bool)).tolist() == []


@pytest.mark.parametrize("seed", range(40))
def test_close_square_matches_binary_closing(seed):
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(1, 40, 2))
    grid = rng.random((h, w)) < rng.choice([0.0, 0.02, 0.1, 0.3, 0.7, 1.0])
    for r in (1, 2, 3):
        ref = ndimage.binary_closing(grid, structure=np.ones((3, 3)), iterations=r)
        assert np.array_equal(close_square(grid, r), ref), r
