"""Materialised episodes: a suite -> relocated scenes, start poses and goal sequences.

Deterministic in the suite (seed, scenes, mixes); written as ``tasks/<suite>.json.gz`` and
committed so everyone runs the same episodes. Seeds: suite seed -> one SeedSequence child per
(scene, sequence) -> generators for relocation, start pose and goals (DESIGN.md convention 1).
"""

from __future__ import annotations

import gzip
import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..codec import DecodeError, decode, encode
from ..datadirs import find, shipped_dir
from ..nav.navgrid import NavGrid
from ..scenes.io import load_scene
from ..scenes.placement import choose
from ..scenes.relocate import relocate
from ..types import Episode, Goal, Pose2D, Scene, SmallObject
from .instructions import available_demands, demand_goal, instance_goal, semantic_goal
from .suite import SuiteConfig, SuiteError

EPISODES_FORMAT = 1
GOAL_DRAWS = 100  # candidates drawn per goal slot (and start pose) before taking the best


@lru_cache(maxsize=16)
def scene_by_id(scene_id: str) -> Scene:
    """A scene file (``<id>.json`` on the scenes search path, ``datadirs``)."""
    return load_scene(find("scenes", f"{scene_id}.json") or shipped_dir("scenes") / f"{scene_id}.json")


def generate_episodes(suite: SuiteConfig) -> tuple[Episode, ...]:
    episodes = []
    root = np.random.SeedSequence(suite.seed)
    scene_seqs = root.spawn(len(suite.scenes))
    for spec, scene_seq in zip(suite.scenes, scene_seqs):
        scene = scene_by_id(spec.scene)
        grid = NavGrid.from_scene(scene)
        for k, seq in enumerate(scene_seq.spawn(spec.sequences)):
            reloc_rng, start_rng, goal_rng = (np.random.default_rng(s) for s in seq.spawn(3))
            moved = relocate(scene, suite.relocation, reloc_rng)
            goals = _goals(suite, moved.objects, moved, goal_rng)
            first = [o for o in moved.objects if o.id in goals[0].target_ids]
            start = _start_pose(grid, start_rng, first, suite.min_goal_separation)
            episodes.append(Episode(id=f"{spec.scene}/{k:02d}", suite=suite.name, scene_id=scene.id,
                                    sequence_index=k, start=start, objects=moved.objects, goals=goals))
    return tuple(episodes)


def _start_pose(grid: NavGrid, rng: np.random.Generator, first_targets: list[SmallObject],
                min_separation: float) -> Pose2D:
    """A reachable cell (and one of 12 headings), preferably ``min_separation`` from goal 1's targets."""
    cells = np.argwhere(grid.largest_component())
    best, best_gap = None, -1.0
    for _ in range(GOAL_DRAWS):
        iy, ix = cells[int(rng.integers(len(cells)))]
        x, y = grid.cell_to_world(int(iy), int(ix))
        gap = min(math.dist((x, y), o.position[:2]) for o in first_targets)
        if gap > best_gap:
            best, best_gap = (x, y), gap
        if gap >= min_separation:
            break
    yaw = float(rng.integers(12)) * math.pi / 6
    return Pose2D(round(best[0], 3), round(best[1], 3), round(yaw, 6))


def _goals(suite: SuiteConfig, objects: tuple[SmallObject, ...], scene: Scene, rng) -> tuple[Goal, ...]:
    """4-5 goals; each one's targets are new and, where the home allows, far from the previous ones.

    A goal whose targets stand next to the previous goal's would start inside or beside its
    region, which measures nothing; so each slot draws up to ``GOAL_DRAWS`` candidates and keeps
    the first whose targets are all ``min_goal_separation`` from the previous targets (or the
    best-separated one).
    """
    lo, hi = suite.goals_per_sequence
    n = int(rng.integers(lo, hi + 1))
    carriers = {f.id: f for f in scene.furniture}
    by_id = {o.id: o for o in objects}
    # Instance targets with a same-category distractor first: the benchmark's point.
    contested = [o for o in objects if any(p.category == o.category and p.color != o.color for p in objects)]
    goals: list[Goal] = []
    used: set[str] = set()
    while len(goals) < n:
        best, best_gap = None, -1.0
        for _ in range(GOAL_DRAWS):
            goal = _draw_goal(suite, len(goals), objects, contested, used, carriers, rng)
            if goal is None or (goals and set(goal.target_ids) & set(goals[-1].target_ids)):
                continue
            gap = _separation(goal.target_ids, goals[-1].target_ids, by_id) if goals else math.inf
            if gap > best_gap:
                best, best_gap = goal, gap
            if gap >= suite.min_goal_separation:
                break
        if best is None:
            raise SuiteError(f"suite {suite.name}: scene {scene.id} cannot supply goal {len(goals) + 1}")
        goals.append(best)
        used.update(best.target_ids)
    return tuple(goals)


def _draw_goal(suite: SuiteConfig, index: int, objects, contested, used: set[str], carriers, rng) -> Goal | None:
    kind = choose(rng, suite.instruction_mix)
    if kind == "instance":
        pool = [o for o in (contested or objects) if o.id not in used]
        if not pool:
            return None
        return instance_goal(index, pool[int(rng.integers(len(pool)))], objects,
                             choose(rng, suite.modality_mix), carriers, rng)
    if kind == "semantic":
        categories = sorted({o.category for o in objects})
        return semantic_goal(index, categories[int(rng.integers(len(categories)))], objects, rng)
    demands = available_demands(objects)
    return demand_goal(index, demands[int(rng.integers(len(demands)))], objects)


def _separation(ids_a, ids_b, by_id: dict[str, SmallObject]) -> float:
    """Smallest floor distance between an object of ``ids_a`` and one of ``ids_b``."""
    return min(math.dist(by_id[a].position[:2], by_id[b].position[:2]) for a in ids_a for b in ids_b)


def episodes_path(suite: SuiteConfig) -> Path:
    """``<name>.json.gz`` beside the suite's YAML on the suites search path (else in the shipped directory)."""
    found = find("suites", f"{suite.name}.yaml")
    return (found.parent if found else shipped_dir("suites")) / f"{suite.name}.json.gz"


def save_episodes(suite: SuiteConfig, episodes: tuple[Episode, ...], path: Path | None = None) -> Path:
    """Deterministic gzip (mtime 0) so regenerating an unchanged suite gives identical bytes."""
    path = path or episodes_path(suite)
    payload = {"format": EPISODES_FORMAT, "suite": suite.name, "version": suite.version,
               "episodes": [encode(e) for e in episodes]}
    data = json.dumps(payload, separators=(",", ":")).encode()
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as raw, gzip.GzipFile(fileobj=raw, mode="wb", mtime=0, filename="") as gz:
        gz.write(data)
    tmp.replace(path)
    return path


def load_episodes(suite: SuiteConfig, path: Path | None = None) -> tuple[Episode, ...]:
    path = path or episodes_path(suite)
    if not path.exists():
        raise SuiteError(f"{path}: missing; run `openin-bench episodes generate {suite.name}`")
    try:
        payload = json.loads(gzip.decompress(path.read_bytes()))
    except (OSError, ValueError) as e:
        raise SuiteError(f"{path}: unreadable ({e})") from None
    if payload.get("version") != suite.version:
        raise SuiteError(f"{path}: field version: {payload.get('version')!r} != suite version {suite.version}; "
                         f"regenerate with `openin-bench episodes generate {suite.name}`")
    try:
        return tuple(decode(Episode, e, f"episodes[{i}]") for i, e in enumerate(payload["episodes"]))
    except DecodeError as e:
        raise SuiteError(f"{path}: field {e}") from None
