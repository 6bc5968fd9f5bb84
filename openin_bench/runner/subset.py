"""``run suite --shard i/n --limit N``: a deterministic part of a suite's episodes.

Episodes are taken in sorted id order. ``--shard i/n`` cuts that order into n contiguous parts of
near-equal size (part i: positions ``(i-1)*E//n`` to ``i*E//n``), so the n shards are disjoint,
their union is the suite, and a home's sequences stay together (a worker builds it once).
``--limit N`` then keeps the first N episodes of that (for every agent). A run directory holds one
subset: its config.json records it, and a rerun into it with another subset is refused.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..types import Episode
from .store import ResultsError


@dataclass(frozen=True)
class Subset:
    shard: tuple[int, int] | None = None  # (i, n), 1 <= i <= n
    limit: int | None = None

    @property
    def whole(self) -> bool:
        return self.shard is None and self.limit is None

    @property
    def label(self) -> str:
        """ "shard 2/8", "limit 10", "shard 2/8, limit 10", or "" for the whole suite."""
        parts = ([f"shard {self.shard[0]}/{self.shard[1]}"] if self.shard else []) + (
            [f"limit {self.limit}"] if self.limit is not None else []
        )
        return ", ".join(parts)

    def select(self, episodes: Sequence[Episode]) -> list[Episode]:
        ordered = sorted(episodes, key=lambda e: e.id)
        if self.shard is not None:
            i, n = self.shard
            ordered = ordered[(i - 1) * len(ordered) // n : i * len(ordered) // n]
        return ordered if self.limit is None else ordered[: self.limit]

    def to_config(self) -> dict | None:
        return None if self.whole else {"shard": list(self.shard) if self.shard else None, "limit": self.limit}

    @classmethod
    def from_config(cls, value: dict | None) -> Subset:
        """The subset a run's config.json records (none: the whole suite, as before subsets existed)."""
        if not value:
            return cls()
        return cls(tuple(value["shard"]) if value.get("shard") else None, value.get("limit"))


def parse_subset(shard: str | None, limit: str | None) -> Subset:
    """``--shard i/n`` and ``--limit N`` (as typed) checked; one ``ResultsError`` line otherwise."""
    if limit is not None:
        if not limit.strip().isdigit() or int(limit) < 1:
            raise ResultsError(f"--limit {limit}: need a positive whole number of episodes")
        limit = int(limit)
    if shard is None:
        return Subset(limit=limit)
    i, sep, n = shard.partition("/")
    if not (sep and i.strip().isdigit() and n.strip().isdigit()):
        raise ResultsError(f"--shard {shard}: need i/n with whole numbers, e.g. 1/4")
    i, n = int(i), int(n)
    if not 1 <= i <= n:
        raise ResultsError(f"--shard {shard}: need 1 <= i <= n")
    return Subset((i, n), limit)
