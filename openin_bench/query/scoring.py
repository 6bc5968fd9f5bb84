"""Query SR (DESIGN.md section 4; paper, Table I): pure functions over answers and the scene.

A query returns one 3D position. It succeeds when the ground-truth instance nearest to that
position is one of the query's targets and lies within ``radius`` (0.25 m) of it.

Ground-truth instances are every small object AND every furniture piece of the scene (survey
placement); the distance is the 3D Euclidean distance from the answer to the instance's
axis-aligned box centre: a small object's is its bottom-face ``position`` raised by half its
height, a furniture piece's is its footprint centre at half its height. (Box centres, not
distances to the boxes: an answer on a cup's bottom touches the table's box, and the table
must not win that.) Exact ties go to small objects, then to the lower id.

SR intervals: percentile bootstrap over queries (resampled with replacement, seeded), per
group over that group's queries.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..types import Scene, Vec3


@dataclass(frozen=True)
class GTInstance:
    id: str
    kind: str  # "object" | "furniture"
    label: str  # "white cup" | "dining table"
    centre: Vec3


@dataclass(frozen=True)
class Outcome:
    success: bool
    nearest_id: str | None
    nearest_distance: float  # to the nearest GT instance (inf for a non-finite answer)
    target_distance: float  # to the nearest target


def gt_instances(scene: Scene) -> tuple[GTInstance, ...]:
    """Every small object and furniture piece with its box centre (objects first)."""
    objects = tuple(
        GTInstance(o.id, "object", o.description, (o.position[0], o.position[1], o.position[2] + o.size[2] / 2))
        for o in scene.objects
    )
    furniture = tuple(
        GTInstance(f.id, "furniture", f.kind, (f.center[0], f.center[1], f.size[2] / 2)) for f in scene.furniture
    )
    return objects + furniture


def score(
    position: Sequence[float], targets: Iterable[str], instances: Sequence[GTInstance], radius: float = 0.25
) -> Outcome:
    """The success rule on one answer."""
    targets = set(targets)
    p = np.asarray(position, dtype=float)
    if p.shape != (3,) or not np.isfinite(p).all():
        return Outcome(False, None, math.inf, math.inf)
    centres = np.array([g.centre for g in instances], dtype=float)
    dists = np.linalg.norm(centres - p, axis=1)
    order = sorted(range(len(instances)), key=lambda i: (dists[i], instances[i].kind != "object", instances[i].id))
    nearest = instances[order[0]]
    d = float(dists[order[0]])
    target_d = min((float(dists[i]) for i, g in enumerate(instances) if g.id in targets), default=math.inf)
    return Outcome(nearest.id in targets and d <= radius, nearest.id, d, target_d)


def bootstrap_interval(
    successes: Sequence[bool], resamples: int = 1000, seed: int = 0, level: float = 0.95
) -> tuple[float, float]:
    """Percentile-bootstrap interval of the success rate (NaN, NaN for no queries)."""
    s = np.asarray(successes, dtype=float)
    if s.size == 0:
        return math.nan, math.nan
    draws = np.random.default_rng(seed).integers(0, s.size, size=(resamples, s.size))
    rates = s[draws].mean(axis=1)
    lo, hi = np.percentile(rates, [50 * (1 - level), 50 * (1 + level)])
    return float(lo), float(hi)


def sr_row(
    map_name: str,
    answers: Sequence[dict],
    groups: dict[str, tuple[str, str]],
    resamples: int = 1000,
    seed: int = 0,
    level: float = 0.95,
) -> dict:
    """One CSV row: overall SR and per group (column name -> (answer field, value)), each with
    its count, successes and bootstrap interval."""
    row: dict = {"map": map_name}

    def add(prefix: str, picked: list[bool]) -> None:
        lo, hi = bootstrap_interval(picked, resamples, seed, level)
        row.update(
            {
                f"{prefix}n": len(picked),
                f"{prefix}successes": int(sum(picked)),
                f"{prefix}SR": (sum(picked) / len(picked)) if picked else math.nan,
                f"{prefix}SR_lo": lo,
                f"{prefix}SR_hi": hi,
            }
        )

    add("", [bool(a["success"]) for a in answers])
    for name, (field, value) in groups.items():
        add(f"{name}_", [bool(a["success"]) for a in answers if a[field] == value])
    return row
