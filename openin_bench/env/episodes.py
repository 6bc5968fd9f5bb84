"""Materialised episodes: a suite -> relocated scenes, start poses and goal sequences.

Deterministic in the suite (seed, scenes, mixes); written beside the suite's YAML
(``tasks/<suite>.json.gz``) and committed so everyone runs the same episodes. Seeds: suite seed
-> one SeedSequence child per (scene, sequence) -> generators for relocation, start pose and
goals (DESIGN.md convention 1).

The file carries a fingerprint (``source``) of what it was made from: the suite fields
generation reads (``EPISODE_FIELDS``) and every scene file, each as a sha256 prefix of its
canonical JSON. Loading checks it, so a suite or scene edited after materialisation, or a
copied suite reusing a committed name, is one line naming what differs, never a run on stale
episodes. The fields a run reads instead (camera, detector, steps, success distance) are not in
it: editing them needs no regeneration, and ``version`` is checked on its own. The fingerprint
moves no number, so adding it (format 2) left the suites' versions as they were.
"""

from __future__ import annotations

import hashlib
import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..codec import DecodeError, decode, encode
from ..datadirs import find, shipped_dir
from ..fsutil import DamagedFileError, gzip_json, read_gzip_json, write_atomic
from ..nav.navgrid import NavGrid
from ..scenes.io import SceneFileError, load_scene, scene_to_json
from ..scenes.placement import choose
from ..scenes.relocate import relocate
from ..types import Episode, Goal, Pose2D, Scene, SmallObject
from .instructions import available_demands, demand_goal, instance_goal, semantic_goal
from .suite import SuiteConfig, SuiteError

EPISODES_FORMAT = 2  # 2: the ``source`` fingerprint
EPISODE_FIELDS = (
    "name",
    "seed",
    "scenes",
    "goals_per_sequence",
    "instruction_mix",
    "modality_mix",
    "relocation",
    "min_goal_separation",
    "instruction_grammar",
)  # what ``generate_episodes`` reads
GOAL_DRAWS = 100  # candidates drawn per goal slot (and start pose) before taking the best


def scene_file(scene_id: str) -> Path:
    """``<id>.json`` on the scenes search path (``datadirs``), else where the shipped one would be."""
    return find("scenes", f"{scene_id}.json") or shipped_dir("scenes") / f"{scene_id}.json"


@lru_cache(maxsize=16)
def scene_by_id(scene_id: str) -> Scene:
    """A scene file (``<id>.json`` on the scenes search path, ``datadirs``)."""
    return load_scene(scene_file(scene_id))


def suite_scene(suite: SuiteConfig, index: int) -> Scene:
    """The scene of ``suite.scenes[index]``; a bad or missing file is a ``SuiteError`` naming the suite field."""
    try:
        return scene_by_id(suite.scenes[index].scene)
    except SceneFileError as e:
        raise SuiteError(f"{suite.source}: field scenes.{index}.scene: {e}") from None


def generate_episodes(suite: SuiteConfig) -> tuple[Episode, ...]:
    episodes = []
    root = np.random.SeedSequence(suite.seed)
    scene_seqs = root.spawn(len(suite.scenes))
    for i, (spec, scene_seq) in enumerate(zip(suite.scenes, scene_seqs)):
        scene = suite_scene(suite, i)
        grid = NavGrid.from_scene(scene)
        if not grid.largest_component().any():
            raise SuiteError(
                f"{scene_file(spec.scene)}: no navigable cell (the robot's "
                f"{grid.robot_radius} m footprint fits nowhere): suite {suite.ref} cannot use it"
            )
        for k, seq in enumerate(scene_seq.spawn(spec.sequences)):
            reloc_rng, start_rng, goal_rng = (np.random.default_rng(s) for s in seq.spawn(3))
            moved = relocate(scene, suite.relocation, reloc_rng)
            goals = _goals(suite, moved.objects, moved, goal_rng)
            first = [o for o in moved.objects if o.id in goals[0].target_ids]
            start = _start_pose(grid, start_rng, first, suite.min_goal_separation)
            episodes.append(
                Episode(
                    id=f"{spec.scene}/{k:02d}",
                    suite=suite.name,
                    scene_id=scene.id,
                    sequence_index=k,
                    start=start,
                    objects=moved.objects,
                    goals=goals,
                )
            )
    return tuple(episodes)


def _start_pose(
    grid: NavGrid, rng: np.random.Generator, first_targets: list[SmallObject], min_separation: float
) -> Pose2D:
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
        return instance_goal(
            index, pool[int(rng.integers(len(pool)))], objects, choose(rng, suite.modality_mix), carriers, rng
        )
    if kind == "semantic":
        categories = sorted({o.category for o in objects})
        return semantic_goal(
            index, categories[int(rng.integers(len(categories)))], objects, rng, suite.instruction_grammar
        )
    demands = available_demands(objects)
    return demand_goal(index, demands[int(rng.integers(len(demands)))], objects)


def _separation(ids_a, ids_b, by_id: dict[str, SmallObject]) -> float:
    """Smallest floor distance between an object of ``ids_a`` and one of ``ids_b``."""
    return min(math.dist(by_id[a].position[:2], by_id[b].position[:2]) for a in ids_a for b in ids_b)


def episodes_path(suite: SuiteConfig) -> Path:
    """The materialised file beside the suite's YAML: ``tasks/smoke-v0.yaml`` -> ``tasks/smoke-v0.json.gz``."""
    return suite.source.with_name(f"{suite.source.stem}.json.gz")


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def fingerprint(suite: SuiteConfig) -> dict:
    """What the episodes are a function of: the suite's generation fields and each scene file."""
    fields = json.dumps(suite.model_dump(mode="json", include=set(EPISODE_FIELDS)), sort_keys=True)
    return {
        "suite": _digest(fields),
        "scenes": {s.scene: _digest(scene_to_json(suite_scene(suite, i))) for i, s in enumerate(suite.scenes)},
    }


def save_episodes(suite: SuiteConfig, episodes: tuple[Episode, ...], path: Path | None = None) -> Path:
    """Deterministic gzip (mtime 0) so regenerating an unchanged suite gives identical bytes."""
    path = path or episodes_path(suite)
    payload = {
        "format": EPISODES_FORMAT,
        "suite": suite.name,
        "version": suite.version,
        "source": fingerprint(suite),
        "episodes": [encode(e) for e in episodes],
    }
    write_atomic(path, gzip_json(payload))
    return path


def load_episodes(suite: SuiteConfig, path: Path | None = None) -> tuple[Episode, ...]:
    """The materialised episodes; a missing, damaged or stale file is one ``SuiteError`` line."""
    path = path or episodes_path(suite)
    regen = f"run `openin-bench episodes generate {suite.ref}`"
    if not path.exists():
        raise SuiteError(f"{path}: missing; {regen}")
    try:
        payload = read_gzip_json(path)
    except DamagedFileError as e:
        raise SuiteError(f"{path}: unreadable ({e}); {regen}") from None
    if not isinstance(payload, dict) or payload.get("format") != EPISODES_FORMAT:
        found = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise SuiteError(f"{path}: field format: {found!r}, this harness reads {EPISODES_FORMAT}; {regen}")
    if payload.get("version") != suite.version:
        raise SuiteError(f"{path}: field version: {payload.get('version')!r} != suite version {suite.version}; {regen}")
    _check_source(path, payload.get("source"), suite, regen)
    try:
        return tuple(decode(Episode, e, f"episodes[{i}]") for i, e in enumerate(payload["episodes"]))
    except (DecodeError, KeyError, TypeError) as e:
        raise SuiteError(f"{path}: field {e}") from None


def _check_source(path: Path, source, suite: SuiteConfig, regen: str) -> None:
    """One line naming the first input the file was not made from (the suite, then scene by scene)."""
    now = fingerprint(suite)
    source = source if isinstance(source, dict) else {}
    if source.get("suite") != now["suite"]:
        raise SuiteError(
            f"{path} was made from another {suite.source.name} (one of {', '.join(EPISODE_FIELDS)} differs): {regen}"
        )
    made = source.get("scenes") if isinstance(source.get("scenes"), dict) else {}
    for scene_id, digest in now["scenes"].items():
        if made.get(scene_id) != digest:
            raise SuiteError(f"{path} was made from another {scene_id}.json: {regen}")
