"""Running the query benchmark: per scene, the survey, each map built once, every query asked.

Harness side: it reads the scene (ground truth for scoring, the studio picture of an image
query's target); the maps see only the survey and the ``Query`` (text, image, the image's
detections through the same simulated front end and noise as the env's image goals).

Writes into the run directory:
- ``config.json``: the resolved config, the maps, timings;
- ``answers.jsonl``: one line per (map, query): position, instance, searched, success, the
  nearest ground-truth instance and its distance, the distance to the nearest target;
- ``query_sr.csv``: per map, SR overall and per scene / type / modality with bootstrap intervals;
- ``queries.png``: the figure of representative queries (``query.figure``).
"""

from __future__ import annotations

import csv
import difflib
import json
import math
import time
import zlib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..env.survey import cached_survey
from ..fsutil import write_atomic
from ..perception.detector import Detections, DetectorNoise, FrontEnd, detect
from ..types import CameraConfig, Scene
from ..vocab import KINDS, MODALITIES
from .config import QueryBenchConfig, QueryError
from .generate import BenchQuery, _scene, load_queries, queries_path, source_hash
from .scoring import gt_instances, score, sr_row


@dataclass
class RunSummary:
    out: Path
    rows: list[dict]
    seconds: float
    answers: int


def known_maps() -> tuple[str, ...]:
    try:
        from ..maps.query import MAP_NAMES
    except ImportError as e:
        raise QueryError(f"the query maps are not available ({e})") from None
    return tuple(MAP_NAMES)


def parse_maps(spec: str) -> tuple[str, ...]:
    """``"crsg,vlmap-like"`` -> names, each checked against ``maps.query.MAP_NAMES``."""
    known = known_maps()
    names = tuple(dict.fromkeys(n.strip() for n in spec.split(",") if n.strip()))
    if spec.strip() == "all":
        return known
    if not names:
        raise QueryError("--maps: no map named")
    for name in names:
        if name not in known:
            close = difflib.get_close_matches(name, known, n=1)
            hint = f"; did you mean {close[0]}?" if close else ""
            raise QueryError(f"unknown map {name!r}{hint} (known: {', '.join(known)})")
    return names


def noise_of(config: QueryBenchConfig) -> DetectorNoise:
    try:
        return replace(DetectorNoise(), **config.detector.params)
    except TypeError as e:
        raise QueryError(f"field detector.params: {e}") from None


class QueryImages:
    """Studio pictures of image queries' targets and their detections (as ``env.nav_env`` does
    for image goals: same studio views, front end and noise; seeded per (query, target))."""

    def __init__(self, camera: CameraConfig, noise: DetectorNoise):
        self.camera, self.noise = camera, noise
        self._studio = None
        self._fronts: dict[str, FrontEnd] = {}

    def picture(self, scene: Scene, query: BenchQuery) -> tuple[np.ndarray, Detections]:
        from ..env.front_end import front_end
        from ..env.goal_view import goal_view_index
        from ..sim.studio import ObjectStudio

        if self._studio is None:
            self._studio = ObjectStudio(self.camera)
        if scene.id not in self._fronts:
            self._fronts[scene.id] = front_end(scene, scene.objects, self.camera)
        target = next(o for o in scene.objects if o.id == query.image_target_id)
        frame = self._studio.shoot(target, goal_view_index(query.id, target.id))
        facts = replace(self._fronts[scene.id].facts[target.id], position=(0.0, 0.0, target.size[2] / 2))
        rng = np.random.default_rng(zlib.crc32(f"{query.id}/{target.id}".encode()))
        return frame.rgb.copy(), detect(frame, FrontEnd({target.id: facts}, self.camera), rng, self.noise)


def make_query(query: BenchQuery, scene: Scene, images: QueryImages):
    """The ``maps.query.Query`` a map is asked."""
    from ..maps.query import Query

    if query.modality == "text":
        return Query(query.text)
    rgb, dets = images.picture(scene, query)
    return Query(query.text if query.modality == "both" else "", rgb, dets)


def _finite(x: float) -> float | None:
    return None if not math.isfinite(x) else round(float(x), 4)


def answer_line(map_name: str, query: BenchQuery, answer, outcome, seconds: float) -> dict:
    position = [float(v) for v in answer.position]
    return {
        "map": map_name,
        "query_id": query.id,
        "scene": query.scene_id,
        "kind": query.kind,
        "modality": query.modality,
        "form": query.form,
        "text": query.text,
        "target_ids": list(query.target_ids),
        "image_target_id": query.image_target_id,
        "position": [_finite(v) for v in position],
        "instance": None if answer.instance is None else int(answer.instance),
        "searched": str(answer.searched),
        "success": bool(outcome.success),
        "nearest_id": outcome.nearest_id,
        "nearest_distance": _finite(outcome.nearest_distance),
        "target_distance": _finite(outcome.target_distance),
        "seconds": round(seconds, 4),
    }


def groups_of(config: QueryBenchConfig) -> dict[str, tuple[str, str]]:
    """CSV column groups: scenes (config order), query types, modalities."""
    groups = {s.scene: ("scene", s.scene) for s in config.scenes}
    groups.update({k: ("kind", k) for k in KINDS})
    groups.update({m: ("modality", m) for m in MODALITIES})
    return groups


def sr_rows(config: QueryBenchConfig, maps: tuple[str, ...], answers: list[dict]) -> list[dict]:
    b = config.bootstrap
    return [
        sr_row(m, [a for a in answers if a["map"] == m], groups_of(config), b.resamples, b.seed, b.level) for m in maps
    ]


def write_sr_csv(rows: list[dict], path: Path, extra: dict[str, dict] | None = None) -> None:
    rows = [{**r, **(extra or {}).get(r["map"], {})} for r in rows]
    columns = list(rows[0]) if rows else ["map"]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, columns)
        w.writeheader()
        for r in rows:
            w.writerow(
                {
                    k: (
                        f"{v:.4f}" if isinstance(v, float) and math.isfinite(v) else ("" if isinstance(v, float) else v)
                    )
                    for k, v in r.items()
                }
            )
    tmp.replace(path)


def run_benchmark(
    name_or_path: str,
    maps: str | tuple[str, ...],
    out: Path,
    llm_config: dict | None = None,
    camera: CameraConfig | None = None,
    figure: bool = True,
    console=None,
) -> RunSummary:
    """Run every query of the benchmark on every map; see the module docstring for the outputs."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from .config import load_query_bench

    t0 = time.perf_counter()
    config, yaml_path = load_query_bench(name_or_path)
    queries = load_queries(config, queries_path(config, yaml_path))
    names = parse_maps(maps) if isinstance(maps, str) else parse_maps(",".join(maps))  # before anything is built
    from ..llm import make_language_model
    from ..maps.instances import fuse_survey
    from ..maps.query import build_map
    from ..perception.sbert import get_encoder

    scenes = {s.scene: _scene(s.scene) for s in config.scenes}
    camera = camera or config.camera.config()
    noise = noise_of(config)
    llm = make_language_model(llm_config or {"backend": "offline"})
    encoder = get_encoder()
    images = QueryImages(camera, noise)
    out.mkdir(parents=True, exist_ok=True)
    console = console or Console(stderr=True)

    answers: list[dict] = []
    timings = {m: {"build_s": 0.0, "query_s": 0.0} for m in names}
    survey_s = 0.0
    with (
        Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=console,
            transient=False,
        ) as progress,
        open(out / "answers.jsonl", "w") as sink,
    ):  # streamed; rewritten in map order at the end
        task = progress.add_task(f"{config.name}", total=len(queries) * len(names))
        for scene_id, scene in scenes.items():
            mine = [q for q in queries if q.scene_id == scene_id]
            if not mine:
                continue
            progress.update(task, description=f"{config.name} {scene_id}: survey")
            t = time.perf_counter()
            survey = cached_survey(scene, camera, noise)
            survey_s += time.perf_counter() - t
            gt = gt_instances(scene)
            asked = {q.id: make_query(q, scene, images) for q in mine}
            instances = None  # fused once per scene, shared by the crsg and conceptgraphs-like maps
            for m in names:
                progress.update(task, description=f"{config.name} {scene_id}: build {m}")
                t = time.perf_counter()
                if instances is None and m != "vlmap-like":
                    instances = fuse_survey(survey, encoder)
                qmap = build_map(m, survey, llm, encoder, instances=instances)
                timings[m]["build_s"] += time.perf_counter() - t
                progress.update(task, description=f"{config.name} {scene_id}: {m}")
                for q in mine:
                    t = time.perf_counter()
                    answer = qmap.query(asked[q.id])
                    dt = time.perf_counter() - t
                    timings[m]["query_s"] += dt
                    line = answer_line(
                        m, q, answer, score(answer.position, q.target_ids, gt, config.success_radius), dt
                    )
                    answers.append(line)
                    sink.write(json.dumps(line) + "\n")
                    sink.flush()
                    progress.advance(task)
                del qmap
            del survey
    order = {m: i for i, m in enumerate(names)}
    answers.sort(key=lambda a: order[a["map"]])
    write_atomic(out / "answers.jsonl", "".join(json.dumps(a) + "\n" for a in answers))

    rows = sr_rows(config, names, answers)
    extra = {
        m: {"build_s": round(v["build_s"], 2), "query_ms": round(1000 * v["query_s"] / max(len(queries), 1), 2)}
        for m, v in timings.items()
    }
    write_sr_csv(rows, out / "query_sr.csv", extra)
    if figure:
        from .figure import save_query_figure

        save_query_figure(queries, answers, scenes, names, out / "queries.png")
    seconds = time.perf_counter() - t0
    from ..runner.provenance import provenance

    resolved = {
        "query_set": config.model_dump(mode="json"),
        "yaml": str(yaml_path),
        "maps": list(names),
        "queries_source": source_hash(config),
        **provenance(),
        "camera": {"width": camera.width, "height": camera.height, "hfov_deg": camera.hfov_deg},
        "llm": llm_config or {"backend": "offline"},
        "timings": extra,
        "survey_s": round(survey_s, 2),
        "seconds": round(seconds, 2),
        "queries": len(queries),
    }
    write_atomic(out / "config.json", json.dumps(resolved, indent=1) + "\n")
    return RunSummary(out, rows, seconds, len(answers))
