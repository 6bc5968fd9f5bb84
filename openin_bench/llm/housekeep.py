"""Housekeep human votes (Kant et al. 2022, MIT) as a dense table, matched to free labels by SBERT.

``votes[o, m, r]`` = (n_correct + 0.5 n_misplaced) / 10 for object o on receptacle r in room
m (NaN where Housekeep has no such room-receptacle pair): the fraction of annotators who
would look for the object there, misplaced counting half.

Our labels ("dining table", "a black mug", "office") are not Housekeep's names
("table", "mug", "home_office"): a label is matched to the names by SBERT cosine similarity,
a sharp softmax over the TOP_K nearest, with a confidence that is 1 for a near-exact name and 0
below MATCH_LO, so callers can fall back to plain SBERT similarity for words the table lacks.
"""

from __future__ import annotations

import csv
import functools
from dataclasses import dataclass
from importlib import resources

import numpy as np

from openin_bench.perception.sbert import TextEncoder, cosines

TOP_K = 3
SOFTMAX_T = 0.05
MATCH_LO, MATCH_HI = 0.5, 0.85


@dataclass(frozen=True)
class Match:
    """Indices of the nearest names, their weights (sum 1), the best similarity, the confidence in [0, 1]."""

    index: np.ndarray
    weight: np.ndarray
    best: float
    confidence: float


@functools.lru_cache(maxsize=1)
def load_votes() -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...], np.ndarray]:
    """(objects, rooms, receptacles, votes) from the packaged CSV, names with spaces for underscores."""
    text = resources.files("openin_bench.data").joinpath("housekeep", "housekeep_votes.csv").read_text()
    rows = list(csv.DictReader(text.splitlines()))
    names = [sorted({r[col] for r in rows}) for col in ("object", "room", "receptacle")]
    index = [{n: i for i, n in enumerate(ns)} for ns in names]
    votes = np.full(tuple(len(ns) for ns in names), np.nan)
    for r in rows:
        at = tuple(ix[r[col]] for ix, col in zip(index, ("object", "room", "receptacle")))
        votes[at] = (int(r["n_correct"]) + 0.5 * int(r["n_misplaced"])) / 10
    votes.setflags(write=False)
    objects, rooms, receptacles = (tuple(n.replace("_", " ") for n in ns) for ns in names)
    return objects, rooms, receptacles, votes


class Housekeep:
    """The vote table with SBERT embeddings of its names (build once per process: ``housekeep_for``)."""

    def __init__(self, encoder: TextEncoder) -> None:
        self.encoder = encoder
        self.objects, self.rooms, self.receptacles, self.votes = load_votes()
        self._emb = {kind: encoder.encode(list(getattr(self, kind))) for kind in ("objects", "rooms", "receptacles")}
        # How readily people put anything on a receptacle, 0..1 (1 for the most used one).
        capacity = np.nanmean(self.votes, axis=(0, 1))
        self.capacity = capacity / capacity.max()
        # answers by their arguments: both are functions of the strings alone (fixed table and encoder)
        self._matches: dict[tuple[str, str], Match] = {}
        self._plausibility: dict[tuple[str, str, str | None], tuple[float, float]] = {}

    def match(self, label: str, kind: str) -> Match:
        """``label``'s nearest names of ``kind`` ("objects", "rooms" or "receptacles"); its arrays are shared, read only."""
        if (label, kind) not in self._matches:
            self._matches[(label, kind)] = self._match(label, kind)
        return self._matches[(label, kind)]

    def _match(self, label: str, kind: str) -> Match:
        sims = cosines(self._emb[kind], self.encoder.encode([label])[0])
        top = np.argsort(-sims, kind="stable")[:TOP_K]
        weight = np.exp((sims[top] - sims[top[0]]) / SOFTMAX_T)
        confidence = float(np.clip((sims[top[0]] - MATCH_LO) / (MATCH_HI - MATCH_LO), 0.0, 1.0))
        weight /= weight.sum()
        top.setflags(write=False)
        weight.setflags(write=False)
        return Match(top, weight, float(sims[top[0]]), confidence)

    def plausibility(self, target: str, carrier: str, room: str | None) -> tuple[float, float]:
        """(vote score, confidence) that ``target`` belongs on ``carrier`` (in ``room`` if given).

        Averages over the matched rooms; where Housekeep has no such pair in those rooms (a bed
        in a kitchen), over every room. Confidence 0 when no matched pair has votes.
        """
        if (target, carrier, room) not in self._plausibility:
            self._plausibility[(target, carrier, room)] = self._plausible(target, carrier, room)
        return self._plausibility[(target, carrier, room)]

    def _plausible(self, target: str, carrier: str, room: str | None) -> tuple[float, float]:
        obj, rec = self.match(target, "objects"), self.match(carrier, "receptacles")
        room_sets = [None] if room is None else [self.match(room, "rooms"), None]
        for rooms in room_sets:
            if rooms is None:
                sub = self.votes[np.ix_(obj.index, np.arange(len(self.rooms)), rec.index)]
                room_w = np.ones(len(self.rooms))
            else:
                sub = self.votes[np.ix_(obj.index, rooms.index, rec.index)]
                room_w = rooms.weight
            w = obj.weight[:, None, None] * room_w[None, :, None] * rec.weight[None, None, :]
            w = np.where(np.isnan(sub), 0.0, w)
            if w.sum() > 0:
                return float(np.nansum(w * sub) / w.sum()), obj.confidence * rec.confidence
        return 0.0, 0.0


@functools.lru_cache(maxsize=None)
def housekeep_for(encoder: TextEncoder) -> Housekeep:
    """The process-wide ``Housekeep`` of an encoder (its name embeddings computed once)."""
    return Housekeep(encoder)
