"""The query set of a benchmark: semantic, instance and demand queries over the survey placement.

A query asks about a scene as surveyed (its own objects, no relocation: the offline map is
queried about what it saw). Its target set is every small object that satisfies it, given as
a predicate (``categories``, optional ``color``, optional ``carrier`` kind) that the tests
check against the scene:

- semantic: "Find a cup." -> every cup (``env.instructions.semantic_goal``);
- demand: "I'm thirsty." -> every cup, mug and bottle (``env.instructions.demand_goal``);
- instance, form ``color``: "Find the white cup." where the home also has a cup of another
  colour -> every white cup;
- instance, form ``carrier``: "Find the cup on the dining table." / "Find the red bowl on the
  kitchen island." where an alike instance (same category, and colour if named) stands on a
  carrier of another kind -> every such instance on a carrier of that kind;
- instance, modality ``image``: no text, a studio picture of one instance (``sim.studio``, the
  view ``env.goal_view.goal_view_index(query id, target id)``) -> every instance of that
  category and colour (they look the same); preferably of a category that comes in several
  colours. Modality ``both``: a colour or carrier text plus the picture of one of its targets.

``needs_color`` / ``needs_carrier`` say whether dropping the colour / carrier from the
predicate would add instances: whether the query can be answered without reading them.

Deterministic in the config and the scene files. Seeds: config seed -> one SeedSequence child
for the modality and form assignment, one per scene (DESIGN.md convention 1).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..codec import DecodeError, decode, encode
from ..fsutil import gzip_json, read_materialised, write_atomic
from ..env.episodes import scene_by_id
from ..env.instructions import (
    DEMANDS,
    INSTANCE_ON_TEMPLATE,
    INSTANCE_TEMPLATES,
    available_demands,
    demand_goal,
    semantic_goal,
)
from ..scenes.io import SceneFileError, scene_to_json
from ..types import Scene
from ..vocab import MODALITIES
from .config import INSTANCE_FORMS, QueryBenchConfig, QueryError

QUERIES_FORMAT = 1
CARRIER_TEMPLATE = "Find the {category} on the {carrier}."  # the paper's "a cup on the table", colour unnamed


@dataclass(frozen=True)
class BenchQuery:
    """One query of the benchmark; ``target_ids`` are every instance that satisfies it."""

    id: str  # "<scene>/q<k>"
    scene_id: str
    kind: str  # "semantic" | "instance" | "demand"
    modality: str  # "text" | "image" | "both"
    form: str  # "semantic" | "demand" | "color" | "carrier" | "image"
    text: str  # "" for an image-only query
    categories: tuple[str, ...]  # the asked category, or a demand's serving categories
    color: str | None
    carrier: str | None  # a carrier kind ("dining table")
    target_ids: tuple[str, ...]
    image_target_id: str | None = None  # the instance the query image shows
    needs_color: bool = False
    needs_carrier: bool = False


def satisfying(scene: Scene, categories, color: str | None = None, carrier: str | None = None) -> tuple[str, ...]:
    """Ids of the scene's objects (survey placement) of ``categories`` [in ``color``] [on a ``carrier``]."""
    kinds = {f.id: f.kind for f in scene.furniture}
    return tuple(
        o.id
        for o in scene.objects
        if o.category in categories
        and (color is None or o.color == color)
        and (carrier is None or kinds[o.carrier_id] == carrier)
    )


def _needs(scene: Scene, categories, color, carrier, targets) -> tuple[bool, bool]:
    n = len(targets)
    return (
        color is not None and len(satisfying(scene, categories, None, carrier)) > n,
        carrier is not None and len(satisfying(scene, categories, color, None)) > n,
    )


def apportion(weights: dict[str, float], n: int, order: tuple[str, ...]) -> list[str]:
    """``n`` labels in the proportions of ``weights`` (largest remainder, ties in ``order``)."""
    keys = [k for k in order if weights.get(k, 0) > 0]
    total = sum(weights[k] for k in keys)
    quotas = {k: n * weights[k] / total for k in keys}
    counts = {k: int(np.floor(q)) for k, q in quotas.items()}
    for k in sorted(keys, key=lambda k: (-(quotas[k] - counts[k]), order.index(k)))[: n - sum(counts.values())]:
        counts[k] += 1
    return [k for k in keys for _ in range(counts[k])]


def _scene(scene_id: str) -> Scene:
    try:
        return scene_by_id(scene_id)
    except SceneFileError as e:
        raise QueryError(f"scene {scene_id!r}: {e}") from None


def generate_queries(config: QueryBenchConfig) -> tuple[BenchQuery, ...]:
    root = np.random.SeedSequence(config.seed)
    assign_seq, *scene_seqs = root.spawn(1 + len(config.scenes))
    assign = np.random.default_rng(assign_seq)
    modalities = apportion(config.modality_mix, sum(s.instance for s in config.scenes), MODALITIES)
    assign.shuffle(modalities)
    forms = apportion(config.instance_forms, sum(m != "image" for m in modalities), INSTANCE_FORMS)
    assign.shuffle(forms)
    slots = []  # (modality, form) per instance query, in scene order
    form_iter = iter(forms)
    for m in modalities:
        slots.append((m, "image" if m == "image" else next(form_iter)))
    queries: list[BenchQuery] = []
    start = 0
    for spec, seq in zip(config.scenes, scene_seqs):
        scene = _scene(spec.scene)
        rng = np.random.default_rng(seq)
        queries += _scene_queries(scene, spec, slots[start : start + spec.instance], rng)
        start += spec.instance
    return tuple(queries)


def _scene_queries(scene: Scene, spec, slots, rng) -> list[BenchQuery]:
    out: list[BenchQuery] = []

    def qid() -> str:
        return f"{scene.id}/q{len(out):02d}"

    categories = sorted({o.category for o in scene.objects})
    if spec.semantic > len(categories):
        raise QueryError(f"scene {scene.id}: {spec.semantic} semantic queries asked, {len(categories)} categories")
    for i in rng.permutation(len(categories))[: spec.semantic]:
        goal = semantic_goal(0, categories[int(i)], scene.objects, rng)
        out.append(
            BenchQuery(
                qid(),
                scene.id,
                "semantic",
                "text",
                "semantic",
                goal.instruction,
                (categories[int(i)],),
                None,
                None,
                goal.target_ids,
            )
        )

    pools = _instance_pools(scene)
    used_predicates: set = set()
    used: set = set()
    for modality, form in slots:
        order = (form,) + tuple(f for f in INSTANCE_FORMS if f != form) if form != "image" else ("image",)
        pick = None
        for f in order:
            fresh = [c for c in pools[f] if c[:3] not in used_predicates]
            unused = [c for c in pools[f] if (c[:3], modality) not in used]
            pool = fresh or unused
            if pool:
                pick = (f, pool[int(rng.integers(len(pool)))])
                break
        if pick is None:
            raise QueryError(f"scene {scene.id}: cannot supply {modality}/{form} instance query {len(out) + 1}")
        f, (category, color, carrier, targets) = pick
        used_predicates.add((category, color, carrier))
        used.add(((category, color, carrier), modality))
        if f == "color":
            text = INSTANCE_TEMPLATES[int(rng.integers(len(INSTANCE_TEMPLATES)))].format(color=color, category=category)
        elif f == "carrier":
            template = INSTANCE_ON_TEMPLATE if color else CARRIER_TEMPLATE
            text = template.format(color=color, category=category, carrier=carrier)
        else:
            text = ""
        shown = targets[int(rng.integers(len(targets)))] if modality != "text" else None
        needs_color, needs_carrier = _needs(scene, (category,), color, carrier, targets)
        out.append(
            BenchQuery(
                qid(),
                scene.id,
                "instance",
                modality,
                f,
                text,
                (category,),
                color,
                carrier,
                targets,
                shown,
                needs_color,
                needs_carrier,
            )
        )

    demands = available_demands(scene.objects)
    if spec.demand > len(demands):
        raise QueryError(f"scene {scene.id}: {spec.demand} demand queries asked, {len(demands)} demands served")
    for i in rng.permutation(len(demands))[: spec.demand]:
        goal = demand_goal(0, demands[int(i)], scene.objects)
        out.append(
            BenchQuery(
                qid(),
                scene.id,
                "demand",
                "text",
                "demand",
                goal.instruction,
                DEMANDS[demands[int(i)]],
                None,
                None,
                goal.target_ids,
            )
        )
    return out


def _instance_pools(scene: Scene) -> dict[str, list[tuple]]:
    """Candidates (category, color, carrier, targets) per instance form, in a fixed order."""
    kinds = {f.id: f.kind for f in scene.furniture}
    colors: dict[str, set[str]] = {}
    for o in scene.objects:
        colors.setdefault(o.category, set()).add(o.color)
    pools: dict[str, list[tuple]] = {"color": [], "carrier": [], "image": []}
    for category in sorted(colors):
        several = len(colors[category]) > 1
        for color in sorted(colors[category]):
            targets = satisfying(scene, (category,), color)
            if several:
                pools["color"].append((category, color, None, targets))
            pools["image"].append((category, color, None, targets))
        for color in (None, *sorted(colors[category])):
            alike = satisfying(scene, (category,), color)
            for carrier in sorted({kinds[o.carrier_id] for o in scene.objects if o.id in alike}):
                targets = satisfying(scene, (category,), color, carrier)
                if len(alike) > len(targets):  # an alike instance stands on another kind of carrier
                    pools["carrier"].append((category, color, carrier, targets))
    contested = [c for c in pools["image"] if len(colors[c[0]]) > 1]
    pools["image"] = contested or pools["image"]  # a picture whose colour matters, where the home has one
    return pools


# ---------------------------------------------------------------- storage


def queries_path(config: QueryBenchConfig, yaml_path: Path) -> Path:
    """The materialised file beside the YAML: ``tasks/query-v0.yaml`` -> ``tasks/query-v0.json.gz``."""
    return yaml_path.with_name(f"{yaml_path.stem}.json.gz")


def source_hash(config: QueryBenchConfig) -> str:
    """What the query file is a function of: the config and the scene files it reads."""
    blob = json.dumps([config.model_dump(mode="json"), [scene_to_json(_scene(s.scene)) for s in config.scenes]])
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def queries_bytes(config: QueryBenchConfig, queries: tuple[BenchQuery, ...]) -> bytes:
    """The file's bytes: deterministic gzip (mtime 0, no name), so regeneration is byte-identical."""
    return gzip_json(
        {
            "format": QUERIES_FORMAT,
            "name": config.name,
            "version": config.version,
            "source": source_hash(config),
            "queries": [encode(q) for q in queries],
        }
    )


def save_queries(config: QueryBenchConfig, queries: tuple[BenchQuery, ...], path: Path) -> Path:
    write_atomic(path, queries_bytes(config, queries))
    return path


def load_queries(config: QueryBenchConfig, path: Path) -> tuple[BenchQuery, ...]:
    """The materialised queries; stale or damaged files are one-line errors."""
    regen = f"run `openin-bench query generate {config.name}`"
    payload = read_materialised(path, QUERIES_FORMAT, QueryError, regen)
    for field, want in (("name", config.name), ("version", config.version), ("source", source_hash(config))):
        if payload.get(field) != want:
            raise QueryError(f"{path}: field {field}: {payload.get(field)!r} != {want!r} (stale file); {regen}")
    try:
        return tuple(decode(BenchQuery, q, f"queries[{i}]") for i, q in enumerate(payload.get("queries", ())))
    except DecodeError as e:
        raise QueryError(f"{path}: field {e}") from None
