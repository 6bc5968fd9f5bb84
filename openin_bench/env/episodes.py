"""Materialised episodes: a suite -> relocated scenes, start poses and goal sequences.

Deterministic in the suite (seed, homes, mixes). Seeds: for committed scenes, suite seed -> one
SeedSequence child per (scene, sequence); for generated homes, SeedSequence([suite seed, home
seed]) -> one child per sequence, so a home's episodes do not depend on the other seeds of the
suite (or on which were skipped) -> generators for relocation, start pose and goals (DESIGN.md
convention 1).

Where they live: a suite of committed scenes has its episodes beside its YAML
(``tasks/<suite>.json.gz``), committed so everyone runs the same episodes. A suite of generated
homes (``homes:``) has them in the cache, ``$OPENIN_CACHE/episodes/<suite>-v<version>-<key>.json.gz``
with ``key`` a digest of its fingerprint: they are a pure function of the suite, made on first
use (``load_episodes``) under a file lock, written atomically, never committed. A home the
generator cannot make valid (no valid home after ``HOME_TRIES``), with no navigable cell, or
unable to supply a sequence's goals is skipped: that seed gives no episodes and no other seed
replaces it; the file lists the skipped seeds with the reason, and ``episodes generate`` /
``run suite`` say how many.

The file carries a fingerprint (``source``) of what it was made from: the suite fields
generation reads (``EPISODE_FIELDS``; ``homes`` in place of ``scenes`` for generated homes) and
every scene file, each as a sha256 prefix of its canonical JSON, or for generated homes the
generator's version and params (``env.homes.generator_digest``). Loading checks it, so a suite or
scene edited after materialisation, or a copied suite reusing a committed name, is one line
naming what differs, never a run on stale episodes (generated homes' episodes are made again
instead: the key moves with the fingerprint). The fields a run reads instead (camera, detector,
steps) are not in it: editing them needs no regeneration, and ``version`` is
checked on its own. The fingerprint moves no number, so adding it (format 2) left the suites'
versions as they were.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import math
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache, lru_cache
from pathlib import Path

import numpy as np

from ..codec import DecodeError, decode, encode
from ..datadirs import cache_dir, find, shipped_dir
from ..fsutil import OutputError, gzip_json, read_materialised, write_atomic
from ..nav.navgrid import NavGrid
from ..scenes.generators import parse_home_id
from ..scenes.io import SceneFileError, load_scene, scene_to_json
from ..scenes.placement import choose
from ..scenes.relocate import relocate
from ..types import Episode, Goal, Pose2D, Scene, SmallObject
from .goal_state import footprint
from .homes import HomeUnavailable, generated_home, generator_digest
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
    "goal_sampling",
    "success_distance",  # goals are drawn reachable within it (``_goals``)
)  # what ``generate_episodes`` reads (``homes`` in place of ``scenes`` for generated homes)
GOAL_DRAWS = 100  # candidates drawn per goal slot (and start pose) before taking the best


class NoGoalError(SuiteError):
    """A home that cannot supply one of a sequence's goals; one line."""


@dataclass(frozen=True)
class Materialised:
    """A suite's episodes, and the generated homes skipped as (seed, why)."""

    episodes: tuple[Episode, ...]
    skipped: tuple[tuple[int, str], ...] = ()


def scene_file(scene_id: str) -> Path:
    """``<id>.json`` on the scenes search path (``datadirs``), else where the shipped one would be."""
    return find("scenes", f"{scene_id}.json") or shipped_dir("scenes") / f"{scene_id}.json"


@lru_cache(maxsize=16)
def scene_by_id(scene_id: str) -> Scene:
    """A generated home (``gen-<generator>-<seed>``, ``env.homes``) or a scene file (``<id>.json`` on
    the scenes search path, ``datadirs``)."""
    return generated_home(scene_id) if parse_home_id(scene_id) else load_scene(scene_file(scene_id))


def suite_scene(suite: SuiteConfig, index: int) -> Scene:
    """The scene of ``suite.scenes[index]``; a bad or missing file is a ``SuiteError`` naming the suite field."""
    try:
        return scene_by_id(suite.scenes[index].scene)
    except SceneFileError as e:
        raise SuiteError(f"{suite.source}: field scenes.{index}.scene: {e}") from None


def generate_episodes(suite: SuiteConfig) -> tuple[Episode, ...]:
    return generate_suite(suite).episodes


def generate_suite(suite: SuiteConfig) -> Materialised:
    """The suite's episodes, in the order of its scenes or seeds, then sequences."""
    return _generate_homes(suite) if suite.homes is not None else Materialised(_generate_scenes(suite))


def _generate_scenes(suite: SuiteConfig) -> tuple[Episode, ...]:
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
        episodes += _home_episodes(suite, scene, grid, scene_seq.spawn(spec.sequences))
    return tuple(episodes)


def _generate_homes(suite: SuiteConfig) -> Materialised:
    """Episodes of every usable generated home; the others skipped (seed, why), not replaced."""
    homes = suite.homes
    episodes, skipped = [], []
    for seed, scene_id in zip(homes.seeds, homes.scene_ids()):
        try:
            scene = scene_by_id(scene_id)
            grid = NavGrid.from_scene(scene)
            if not grid.largest_component().any():
                raise NoGoalError(f"{scene_id}: no navigable cell")
            seqs = np.random.SeedSequence([suite.seed, seed]).spawn(homes.sequences)
            episodes += _home_episodes(suite, scene, grid, seqs)
        except (HomeUnavailable, NoGoalError) as e:
            skipped.append((seed, str(e)))
    if not episodes:
        raise SuiteError(
            f"{suite.source}: field homes.seeds: none of the {len(homes.seeds)} homes is usable ({skipped[0][1]})"
        )
    return Materialised(tuple(episodes), tuple(skipped))


def _home_episodes(suite: SuiteConfig, scene: Scene, grid: NavGrid, seqs) -> list[Episode]:
    """One episode per sequence seed: relocated objects, goals, a start pose."""
    episodes = []
    for k, seq in enumerate(seqs):
        reloc_rng, start_rng, goal_rng = (np.random.default_rng(s) for s in seq.spawn(3))
        moved = relocate(scene, suite.relocation, reloc_rng)
        goals = _goals(suite, moved.objects, moved, goal_rng, grid)
        first = [o for o in moved.objects if o.id in goals[0].target_ids]
        start = _start_pose(grid, start_rng, first, suite.min_goal_separation)
        episodes.append(
            Episode(
                id=f"{scene.id}/{k:02d}",
                suite=suite.name,
                scene_id=scene.id,
                sequence_index=k,
                start=start,
                objects=moved.objects,
                goals=goals,
            )
        )
    return episodes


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


def _goals(suite: SuiteConfig, objects: tuple[SmallObject, ...], scene: Scene, rng, grid: NavGrid) -> tuple[Goal, ...]:
    """4-5 goals; each one's targets are new, reachable and, where the home allows, far from the
    previous ones.

    A candidate none of whose targets can be reached (its goal region has no cell in the grid's
    largest component, where the start pose and every reachable pose lie; an object on the far
    side of a bed in a pocket) is skipped like a drawn slot with no candidate, after its draws:
    an episode none of whose chosen goals was unreachable is the one it was without the rule.

    A goal whose targets stand next to the previous goal's would start inside or beside its
    region, which measures nothing; so each slot draws up to ``GOAL_DRAWS`` candidates and keeps
    the first whose targets are all ``min_goal_separation`` from the previous targets (or the
    best-separated one).

    ``goal_sampling`` 2 draws the slot's kind once from ``instruction_mix`` and the candidates
    within it, so the suite gets its mix; 1 (smoke-v0, paper-v0) drew a kind per candidate,
    which favours the best-separated kind: single-target instance goals (69 % of paper-v0's
    goals against the mix's 50 %). A kind with no candidate left in the home falls back to 1
    for that slot.
    """
    lo, hi = suite.goals_per_sequence
    n = int(rng.integers(lo, hi + 1))
    carriers = {f.id: f for f in scene.furniture}
    by_id = {o.id: o for o in objects}
    # Instance targets with a same-category distractor first: the benchmark's point.
    contested = [o for o in objects if any(p.category == o.category and p.color != o.color for p in objects)]
    reachable = _reachability(objects, grid, suite.success_distance)
    goals: list[Goal] = []
    used: set[str] = set()
    while len(goals) < n:
        slot_kind = choose(rng, suite.instruction_mix) if suite.goal_sampling >= 2 else None
        best, best_gap = None, -1.0
        for draw in range(2 * GOAL_DRAWS):
            if draw == GOAL_DRAWS:
                if best is not None or slot_kind is None:
                    break
                slot_kind = None  # the slot's kind has no candidate here: any kind
            kind = slot_kind or choose(rng, suite.instruction_mix)
            goal = _draw_goal(suite, kind, len(goals), objects, contested, used, carriers, rng)
            if goal is None or (goals and set(goal.target_ids) & set(goals[-1].target_ids)):
                continue
            if not any(map(reachable, goal.target_ids)):
                continue
            gap = _separation(goal.target_ids, goals[-1].target_ids, by_id) if goals else math.inf
            if gap > best_gap:
                best, best_gap = goal, gap
            if gap >= suite.min_goal_separation:
                break
        if best is None:
            raise NoGoalError(f"suite {suite.name}: scene {scene.id} cannot supply goal {len(goals) + 1}")
        goals.append(best)
        used.update(best.target_ids)
    return tuple(goals)


def _reachability(objects: tuple[SmallObject, ...], grid: NavGrid, distance: float) -> Callable[[str], bool]:
    """Whether an object has a cell of the grid's largest component within ``distance`` (its goal
    region reaches it), decided once per object and only for those asked (about 0.6 ms each, most
    of it the region's wall test); a goal is reachable when one of its targets is."""
    main, by_id = grid.largest_component(), {o.id: o for o in objects}

    @cache
    def reachable(object_id: str) -> bool:
        return bool((grid.goal_region([footprint(by_id[object_id])], distance) & main).any())

    return reachable


def _draw_goal(
    suite: SuiteConfig, kind: str, index: int, objects, contested, used: set[str], carriers, rng
) -> Goal | None:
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
    if not demands:  # a home with no object any demand asks for (a drawn slot that fails, as an empty pool)
        return None
    return demand_goal(index, demands[int(rng.integers(len(demands)))], objects)


def _separation(ids_a, ids_b, by_id: dict[str, SmallObject]) -> float:
    """Smallest floor distance between an object of ``ids_a`` and one of ``ids_b``."""
    return min(math.dist(by_id[a].position[:2], by_id[b].position[:2]) for a in ids_a for b in ids_b)


def episodes_path(suite: SuiteConfig) -> Path:
    """The materialised file: beside the suite's YAML (``tasks/smoke-v0.yaml`` -> ``tasks/smoke-v0.json.gz``),
    or for generated homes in the cache, keyed by the suite's version and fingerprint."""
    if suite.homes is None:
        return suite.source.with_name(f"{suite.source.stem}.json.gz")
    key = _digest(json.dumps(fingerprint(suite), sort_keys=True))
    return cache_dir() / "episodes" / f"{suite.name}-v{suite.version}-{key}.json.gz"


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _episode_fields(suite: SuiteConfig) -> tuple[str, ...]:
    return EPISODE_FIELDS if suite.homes is None else tuple("homes" if f == "scenes" else f for f in EPISODE_FIELDS)


def fingerprint(suite: SuiteConfig) -> dict:
    """What the episodes are a function of: the suite's generation fields and each scene file (for
    generated homes: the generator's version and params)."""
    fields = json.dumps(suite.model_dump(mode="json", include=set(_episode_fields(suite))), sort_keys=True)
    if suite.homes is not None:
        return {"suite": _digest(fields), "generator": generator_digest(suite.homes.generator)}
    return {
        "suite": _digest(fields),
        "scenes": {s.scene: _digest(scene_to_json(suite_scene(suite, i))) for i, s in enumerate(suite.scenes)},
    }


def save_episodes(
    suite: SuiteConfig, episodes: tuple[Episode, ...], path: Path | None = None, skipped: tuple = ()
) -> Path:
    """Deterministic gzip (mtime 0) so regenerating an unchanged suite gives identical bytes; a suite of
    generated homes also lists its ``skipped`` seeds."""
    path = path or episodes_path(suite)
    payload = {
        "format": EPISODES_FORMAT,
        "suite": suite.name,
        "version": suite.version,
        "source": fingerprint(suite),
        **({"skipped": [list(s) for s in skipped]} if suite.homes is not None else {}),
        "episodes": [encode(e) for e in episodes],
    }
    write_atomic(path, gzip_json(payload))
    return path


def load_episodes(suite: SuiteConfig, path: Path | None = None) -> tuple[Episode, ...]:
    """The materialised episodes (generated homes': made on first use); a missing, damaged or stale
    file of committed scenes is one ``SuiteError`` line."""
    return load_suite_episodes(suite, path).episodes


def load_suite_episodes(suite: SuiteConfig, path: Path | None = None) -> Materialised:
    """``load_episodes`` with the skipped homes."""
    if suite.homes is not None and path is None:
        return _cached_homes(suite)
    path = path or episodes_path(suite)
    return _read(path, suite, f"run `openin-bench episodes generate {suite.ref}`")


def _cached_homes(suite: SuiteConfig) -> Materialised:
    """The generated homes' episodes from the cache, else generated and cached. A lock makes a second
    process wait for the first instead of generating too; a damaged file is made again (warning)."""
    path = episodes_path(suite)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        lock = open(path.with_name(f".{path.name}.lock"), "w")
    except OSError as e:
        raise OutputError(f"{path.parent}: cannot hold the episode cache ({e.strerror}); set OPENIN_CACHE") from None
    with lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if path.exists():
            try:
                return _read(path, suite, "it is made again")
            except SuiteError as e:
                warnings.warn(f"damaged episode cache: {e}", RuntimeWarning, stacklevel=3)
        homes = suite.homes
        print(
            f"suite {suite.name}: generating {len(homes.seeds)} homes x {homes.sequences} sequences "
            f"(once; cached in {path})",
            file=sys.stderr,
            flush=True,
        )
        t0 = time.perf_counter()
        made = generate_suite(suite)
        save_episodes(suite, made.episodes, path, made.skipped)
        print(f"suite {suite.name}: {describe(made)} in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
        return made


def describe(made: Materialised) -> str:
    """``N episodes (G goals)``, and for generated homes how many were skipped."""
    goals = sum(len(e.goals) for e in made.episodes)
    homes = len({e.scene_id for e in made.episodes})
    text = f"{len(made.episodes)} episodes ({goals} goals) in {homes} homes"
    if made.skipped:
        seeds = ", ".join(str(seed) for seed, _ in made.skipped[:5]) + (", ..." if len(made.skipped) > 5 else "")
        text += f"; {len(made.skipped)} generated homes skipped (seeds {seeds}: not valid or no goals)"
    return text


def _read(path: Path, suite: SuiteConfig, regen: str) -> Materialised:
    payload = read_materialised(path, EPISODES_FORMAT, SuiteError, regen)
    if payload.get("version") != suite.version:
        raise SuiteError(f"{path}: field version: {payload.get('version')!r} != suite version {suite.version}; {regen}")
    _check_source(path, payload.get("source"), suite, regen)
    try:
        episodes = tuple(decode(Episode, e, f"episodes[{i}]") for i, e in enumerate(payload["episodes"]))
        skipped = tuple((int(seed), str(why)) for seed, why in payload.get("skipped", ()))
    except (DecodeError, KeyError, TypeError, ValueError) as e:
        raise SuiteError(f"{path}: field {e}") from None
    return Materialised(episodes, skipped)


def _check_source(path: Path, source, suite: SuiteConfig, regen: str) -> None:
    """One line naming the first input the file was not made from (the suite, then scene by scene, or
    the generator)."""
    now = fingerprint(suite)
    source = source if isinstance(source, dict) else {}
    if source.get("suite") != now["suite"]:
        raise SuiteError(
            f"{path} was made from another {suite.source.name} (one of {', '.join(_episode_fields(suite))} "
            f"differs): {regen}"
        )
    if "generator" in now and source.get("generator") != now["generator"]:
        raise SuiteError(f"{path} was made by another version or params of generator {suite.homes.generator}: {regen}")
    made = source.get("scenes") if isinstance(source.get("scenes"), dict) else {}
    for scene_id, digest in now.get("scenes", {}).items():
        if made.get(scene_id) != digest:
            raise SuiteError(f"{path} was made from another {scene_id}.json: {regen}")
