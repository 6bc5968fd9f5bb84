"""The Carrier-Relationship Scene Graph (paper, Method: "Carrier-Relationship Scene Graph").

Layers, named as in the paper, built over the fused instances O (``maps.instances``):

- building and rooms: the floor plan's rectangles are the prior partition; an instance
  belongs to the room containing its box centre (the nearest room if none does);
- carrier layer: O~ = {O_i : sim(T_F_i, T~) > sigma} with T~ the SBERT feature of
  "furniture for holding objects" (Eq. sbert_sim, sbert_thre); O~_1 = the members of O~
  the LLM calls carriers from their three most frequent captions; O-bar = f(O~_1), the ones
  big enough and standing on the floor (Eq. final_carrier);
- carried layer: h(O_j, O_i) = 1 when O_i is small against carrier O_j, its point cloud
  comes within a contact distance of O_j's, its x-y box lies mostly over O_j's, and it
  stands on O_j's top under it; C(O_j) = {O_i : h(O_j, O_i) = 1} (Eq. smalls_on_carrier),
  each object given to its best carrier; the carried layer is the union of the C(O_j);
- other objects: the rest.

The paper names the criteria but gives no values; every threshold is a ``CRSGParams`` field
with a docstring saying how it was chosen (on scene_1 of smoke-v0 and on hand-made cases,
never on the other committed scenes). Storage: versioned JSON (``{"format": 1, ...}``,
arrays as lists), a PLY point cloud coloured by instance (Open3D) and a top-down PNG.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree

from openin_bench.llm.protocol import LanguageModel
from openin_bench.maps.inputs import FloorPlanRoomLike, SurveyLike, survey_name
from openin_bench.maps.instances import FusionParams, Instance, as_cloud, fuse_survey, nearest_distances
from openin_bench.perception.sbert import TextEncoder, cosines, get_encoder
from openin_bench.types import Rect

CRSG_FORMAT = 1
CARRIER_TEXT = "furniture for holding objects"  # the paper's T~


@dataclass(frozen=True)
class CRSGParams:
    """Every threshold of the CRSG layers. Lengths in metres, heights above the floor (z = 0)."""

    carrier_text: str = CARRIER_TEXT
    """The text whose SBERT feature is the paper's T~."""

    sigma: float = 0.1
    """Carrier-layer SBERT threshold sigma on sim(T_F_i, T~). SBERT alone cannot separate
    carriers here: over hand-made captions ("a <colour> <material> <kind>", 6 colours x 9
    materials) of 14 carrier kinds the lowest similarity is 0.15 (kitchen island), while
    small-object captions reach 0.46 (box, book). So sigma is a recall-first pre-filter and
    the LLM and f() decide. On scene_1 the fused carriers score 0.26-0.51, small objects
    0.08-0.25; 0.1 drops the plants and the sink."""

    llm_captions: int = 3
    """How many of an instance's most frequent captions the LLM sees (the paper: three)."""

    llm_aggregate: str = "mean"
    """How the per-caption ``is_carrier`` probabilities combine: "mean" weights them by the
    captions' counts (the majority decides; a caption confused at range, e.g. "tv stand" for
    a shelf, 3 of 16 views on scene_1, has little weight), "max" lets any one caption
    promote the instance. On scene_1 both give the same carrier layer."""

    llm_threshold: float = 0.5
    """O~_1 keeps instances whose aggregated ``is_carrier`` probability is at least this
    (the LanguageModel protocol's probabilities: 0.5 is "more likely than not")."""

    floor_contact_m: float = 0.2
    """f(): the box bottom must be at most this high (standing on the floor). On scene_1
    every fused furniture instance reaches z <= 0.01 m and every carried object starts at
    >= 0.41 m; 0.2 leaves room for feet hidden behind other furniture."""

    min_extent_m: float = 0.3
    """f(): the larger horizontal side of the box must be at least this long (scene_1's
    smallest carrier, a nightstand, fuses to 0.50 m)."""

    min_height_m: float = 0.3
    """f(): the box top must be at least this high (scene_1's lowest carrier, the coffee
    table, tops at 0.47 m)."""

    max_carried_extent_m: float = 0.8
    """h(): the carried object's larger horizontal side must be at most this (scene_1's
    largest fused small object, a laptop, is 0.48 m)."""

    max_footprint_ratio: float = 0.8
    """h(): the object's x-y box area must be at most this fraction of the carrier's (at
    most 0.14 for the carried objects of scene_1)."""

    max_contact_distance_m: float = 0.1
    """h(): the closest distance between the object's and the carrier's points (Open3D
    KD-tree) must be at most this. On scene_1 carried objects are 0.005-0.016 m from their
    carrier; 0.1 allows for tops seen only partly."""

    min_xy_overlap: float = 0.5
    """h(): at least this fraction of the object's x-y box area must lie inside the carrier's
    x-y box (1.0 for every carried object of scene_1; an object overhanging the edge still
    has half its footprint over it)."""

    support_margin_m: float = 0.1
    """h(): the carrier's local top is taken over its points within the object's x-y box
    grown by this margin (the object hides the top right under itself)."""

    support_tolerance_m: float = 0.05
    """h(): the object's bottom may be at most this far below the carrier's local top (on
    scene_1 the bottoms lie 0.000-0.007 m above it; two voxels of slack)."""

    min_support_height_m: float = 0.2
    """h(): the carrier's local top under the object must be at least this high: something
    on the floor between a table's legs is not on the table (scene_1's lowest carrier
    surface, a sofa seat, is at 0.41 m)."""


@dataclass(frozen=True)
class RoomNode:
    """A room of the room layer: floor-plan name, type, bounds, and the ids of its instances."""

    name: str
    type: str
    bounds: Rect
    instances: tuple[int, ...]


@dataclass(frozen=True)
class CarryEvidence:
    """What h(O_j, O_i) measured for one (carrier, object) pair."""

    carried: bool
    footprint_ratio: float
    contact_distance: float
    xy_overlap: float
    support_z: float | None


@dataclass(frozen=True, eq=False)
class CRSG:
    """The scene graph S_G. ``carried`` holds (object id, carrier id) edges, one per object.

    ``name``: the survey's name (the env's opaque home token), "" if it had none.

    ``candidates`` is O~ (SBERT filter) and ``llm_candidates`` O~_1 (after the LLM), kept for
    inspection; ``carriers`` is O-bar; ``others`` the objects neither carrier nor carried.
    """

    name: str
    instances: tuple[Instance, ...]
    rooms: tuple[RoomNode, ...]
    carriers: tuple[int, ...]
    carried: tuple[tuple[int, int], ...]
    others: tuple[int, ...]
    candidates: tuple[int, ...] = ()
    llm_candidates: tuple[int, ...] = ()
    _by_id: dict = field(default=None, init=False, repr=False, compare=False)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        object.__setattr__(self, "_by_id", {inst.id: inst for inst in self.instances})

    def instance(self, instance_id: int) -> Instance:
        return self._by_id[instance_id]

    def carried_by(self, carrier_id: int) -> tuple[int, ...]:
        """C(O_j): the ids of the objects carried by carrier ``carrier_id``."""
        return tuple(o for o, c in self.carried if c == carrier_id)

    def carrier_of(self, object_id: int) -> int | None:
        return next((c for o, c in self.carried if o == object_id), None)

    @property
    def carried_layer(self) -> tuple[int, ...]:
        """The paper's script C: every carried object's id."""
        return tuple(o for o, _ in self.carried)

    def room_of(self, instance_id: int) -> str | None:
        return next((r.name for r in self.rooms if instance_id in r.instances), None)

    def to_ply(self, path: str | Path) -> int:
        """Write all instance points, coloured by instance, as a binary PLY; returns the point count."""
        points, colors = [], []
        for inst in self.instances:
            points.append(inst.points.astype(np.float64))
            colors.append(np.tile(instance_color(inst.id), (len(inst.points), 1)))
        cloud = as_cloud(np.concatenate(points) if points else np.zeros((0, 3)))
        cloud.colors = o3d.utility.Vector3dVector(np.concatenate(colors) if colors else np.zeros((0, 3)))
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        if not o3d.io.write_point_cloud(str(path), cloud, write_ascii=False):
            raise OSError(f"could not write {path}")
        return len(cloud.points)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CRSG):
            return NotImplemented
        return all(
            getattr(self, f) == getattr(other, f)
            for f in ("name", "instances", "rooms", "carriers", "carried", "others", "candidates", "llm_candidates")
        )

    __hash__ = None  # type: ignore[assignment]


def instance_color(instance_id: int) -> np.ndarray:
    """A fixed RGB colour in [0, 1] per instance id (golden-ratio hues, full saturation)."""
    import colorsys

    return np.array(colorsys.hsv_to_rgb((instance_id * 0.618033988749895) % 1.0, 0.85, 0.95))


# ----------------------------------------------------------------------------- layers


def carrier_similarity(instances: Sequence[Instance], encoder: TextEncoder, text: str = CARRIER_TEXT) -> np.ndarray:
    """sim(T_F_i, T~) per instance (Eq. sbert_sim); T_F and T~ are L2-normalised."""
    anchor = encoder.encode([text])[0]
    if not instances:
        return np.zeros(0)
    feats = np.stack([inst.text_feature for inst in instances]).astype(np.float64)
    norms = np.sqrt((feats * feats).sum(axis=1))
    return cosines(feats / np.where(norms > 0, norms, 1.0)[:, None], anchor)


def o_tilde(instances: Sequence[Instance], encoder: TextEncoder, params: CRSGParams = CRSGParams()) -> tuple[int, ...]:
    """O~: ids of the instances with sim(T_F_i, T~) > sigma (Eq. sbert_thre)."""
    sims = carrier_similarity(instances, encoder, params.carrier_text)
    return tuple(inst.id for inst, s in zip(instances, sims.tolist()) if s > params.sigma)


def llm_carrier_probability(
    instance: Instance, llm: LanguageModel, params: CRSGParams = CRSGParams(), cache: dict[str, float] | None = None
) -> float:
    """The LLM's carrier probability from the instance's most frequent captions, aggregated."""
    top = instance.captions[: params.llm_captions]
    probs, weights = [], []
    for caption, count in top:
        if cache is not None and caption in cache:
            p = cache[caption]
        else:
            p = float(llm.is_carrier(caption))
            if cache is not None:
                cache[caption] = p
        probs.append(p)
        weights.append(count)
    if not probs:
        return 0.0
    if params.llm_aggregate == "max":
        return max(probs)
    if params.llm_aggregate == "mean":
        return float(np.average(probs, weights=weights))
    raise ValueError(f"llm_aggregate must be 'mean' or 'max', got {params.llm_aggregate!r}")


def o_tilde_1(
    instances: Sequence[Instance], candidates: Sequence[int], llm: LanguageModel, params: CRSGParams = CRSGParams()
) -> tuple[int, ...]:
    """O~_1: the members of O~ the LLM judges carriers (probability >= ``llm_threshold``)."""
    by_id = {inst.id: inst for inst in instances}
    cache: dict[str, float] = {}
    return tuple(i for i in candidates if llm_carrier_probability(by_id[i], llm, params, cache) >= params.llm_threshold)


def passes_f(instance: Instance, params: CRSGParams = CRSGParams()) -> bool:
    """f() for one instance: big enough (horizontal extent, height) and standing on the floor."""
    (x0, y0, z0), (x1, y1, z1) = instance.box_min, instance.box_max
    return z0 <= params.floor_contact_m and max(x1 - x0, y1 - y0) >= params.min_extent_m and z1 >= params.min_height_m


def f(instances: Sequence[Instance], params: CRSGParams = CRSGParams()) -> tuple[int, ...]:
    """O-bar = f(O~_1) (Eq. final_carrier): ids of the instances passing ``passes_f``."""
    return tuple(inst.id for inst in instances if passes_f(inst, params))


def _xy_area(lo: Sequence[float], hi: Sequence[float]) -> float:
    return max(0.0, hi[0] - lo[0]) * max(0.0, hi[1] - lo[1])


def xy_overlap_rate(obj: Instance, carrier: Instance) -> float:
    """Fraction of the object's x-y box area inside the carrier's x-y box (1.0 for a point-like box inside)."""
    lo = np.maximum(obj.box_min[:2], carrier.box_min[:2])
    hi = np.minimum(obj.box_max[:2], carrier.box_max[:2])
    inter = float(np.prod(np.clip(hi - lo, 0.0, None)))
    own = _xy_area(obj.box_min, obj.box_max)
    if own <= 1e-9:  # degenerate footprint: inside or not
        cx, cy = obj.center[:2]
        inside = (carrier.box_min[0] <= cx <= carrier.box_max[0]) and (carrier.box_min[1] <= cy <= carrier.box_max[1])
        return 1.0 if inside else 0.0
    return min(1.0, inter / own)


def support_height(carrier: Instance, obj: Instance, params: CRSGParams = CRSGParams()) -> float | None:
    """The carrier's local top under the object: the highest carrier point within the object's
    x-y box (grown by ``support_margin_m``) and not above the object's middle; None if none."""
    m = params.support_margin_m
    p = carrier.points
    mid_z = 0.5 * (obj.box_min[2] + obj.box_max[2])
    sel = (
        (p[:, 0] >= obj.box_min[0] - m)
        & (p[:, 0] <= obj.box_max[0] + m)
        & (p[:, 1] >= obj.box_min[1] - m)
        & (p[:, 1] <= obj.box_max[1] + m)
        & (p[:, 2] <= mid_z)
    )
    if not sel.any():
        return None
    return float(p[sel, 2].max())


def carry_evidence(
    carrier: Instance,
    obj: Instance,
    params: CRSGParams = CRSGParams(),
    carrier_cloud: o3d.geometry.PointCloud | cKDTree | None = None,
) -> CarryEvidence:
    """h(O_j, O_i) with its measurements: dimensions, closest distance, x-y overlap, z support."""
    osz = obj.size
    ratio = _xy_area(obj.box_min, obj.box_max) / max(_xy_area(carrier.box_min, carrier.box_max), 1e-9)
    small = max(osz[0], osz[1]) <= params.max_carried_extent_m and ratio <= params.max_footprint_ratio
    overlap = xy_overlap_rate(obj, carrier)
    if not (small and overlap >= params.min_xy_overlap):
        return CarryEvidence(False, ratio, float("inf"), overlap, None)
    distance = float(
        nearest_distances(obj.points, carrier_cloud if carrier_cloud is not None else carrier.points).min(
            initial=np.inf
        )
    )
    support = support_height(carrier, obj, params)
    on_top = (
        support is not None
        and support >= params.min_support_height_m
        and obj.box_min[2] >= support - params.support_tolerance_m
    )
    carried = distance <= params.max_contact_distance_m and on_top
    return CarryEvidence(carried, ratio, distance, overlap, support)


def h(carrier: Instance, obj: Instance, params: CRSGParams = CRSGParams()) -> bool:
    """The paper's h(O_j, O_i): 1 (True) if carrier O_j carries object O_i."""
    return carry_evidence(carrier, obj, params).carried


def assign_carried(
    instances: Sequence[Instance], carriers: Sequence[int], params: CRSGParams = CRSGParams()
) -> tuple[tuple[int, int], ...]:
    """(object, carrier) edges: every non-carrier object with h = 1 for some carrier, given to the
    carrier with the smallest closest distance (then the larger x-y overlap, then lower id)."""
    by_id = {inst.id: inst for inst in instances}
    carrier_set = set(carriers)
    clouds = {c: as_cloud(by_id[c].points) for c in carriers}
    edges = []
    for obj in instances:
        if obj.id in carrier_set:
            continue
        best = None
        for c in carriers:
            ev = carry_evidence(by_id[c], obj, params, clouds[c])
            if ev.carried:
                key = (ev.contact_distance, -ev.xy_overlap, c)
                best = key if best is None or key < best else best
        if best is not None:
            edges.append((obj.id, best[2]))
    return tuple(edges)


def _rect_distance(x: float, y: float, rect: Rect) -> float:
    x0, y0, x1, y1 = rect
    return float(np.hypot(max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1)))


def room_index(floor_plan: Sequence[FloorPlanRoomLike], x: float, y: float) -> int | None:
    """Index of the room containing (x, y) (first in plan order), else of the nearest room;
    None for an empty plan."""
    if not floor_plan:
        return None
    return int(np.argmin([_rect_distance(x, y, tuple(r.bounds)) for r in floor_plan]))  # 0 inside


def room_layer(instances: Sequence[Instance], floor_plan: Sequence[FloorPlanRoomLike]) -> tuple[RoomNode, ...]:
    """Rooms with their instances: the room containing the box centre (``room_index``); an
    empty plan gives no rooms."""
    members: list[list[int]] = [[] for _ in floor_plan]
    for inst in instances:
        k = room_index(floor_plan, inst.center[0], inst.center[1])
        if k is not None:
            members[k].append(inst.id)
    return tuple(
        RoomNode(r.name, r.type, tuple(float(v) for v in r.bounds), tuple(m))  # type: ignore[arg-type]
        for r, m in zip(floor_plan, members)
    )


def build_crsg(
    instances: Sequence[Instance],
    floor_plan: Sequence[FloorPlanRoomLike],
    llm: LanguageModel,
    encoder: TextEncoder | None = None,
    params: CRSGParams = CRSGParams(),
    name: str = "",
) -> CRSG:
    """The CRSG of a fused instance map: rooms, O~, O~_1, O-bar = f(O~_1), C(O_j), others."""
    encoder = encoder or get_encoder()
    instances = tuple(instances)
    by_id = {inst.id: inst for inst in instances}
    candidates = o_tilde(instances, encoder, params)
    llm_candidates = o_tilde_1(instances, candidates, llm, params)
    carriers = f([by_id[i] for i in llm_candidates], params)
    carried = assign_carried(instances, carriers, params)
    taken = set(carriers) | {o for o, _ in carried}
    others = tuple(inst.id for inst in instances if inst.id not in taken)
    return CRSG(
        name, instances, room_layer(instances, floor_plan), carriers, carried, others, candidates, llm_candidates
    )


def crsg_from_survey(
    survey: SurveyLike,
    llm: LanguageModel,
    encoder: TextEncoder | None = None,
    fusion: FusionParams = FusionParams(),
    params: CRSGParams = CRSGParams(),
) -> CRSG:
    """Fuse the survey's frames into instances, then build the CRSG on its floor plan."""
    encoder = encoder or get_encoder()
    instances = fuse_survey(survey, encoder, fusion)
    return build_crsg(instances, survey.floor_plan, llm, encoder, params, survey_name(survey))


# ----------------------------------------------------------------------------- storage


def _instance_to_json(inst: Instance) -> dict:
    return {
        "id": inst.id,
        "captions": [[c, n] for c, n in inst.captions],
        "labels": [[c, n] for c, n in inst.labels],
        "text_feature": inst.text_feature.astype(np.float32).tolist(),
        "histogram": inst.histogram.astype(np.float32).tolist(),
        "crop_shape": list(inst.crop.shape),
        "crop": inst.crop.astype(np.uint8).reshape(-1).tolist(),
        "best_view": list(inst.best_view),
        "points": inst.points.astype(np.float32).tolist(),
        "box_min": list(inst.box_min),
        "box_max": list(inst.box_max),
        "n_views": inst.n_views,
        "mean_confidence": inst.mean_confidence,
        "mean_depth": inst.mean_depth,
        "frames": list(inst.frames),
    }


def _instance_from_json(d: dict) -> Instance:
    return Instance(
        id=int(d["id"]),
        captions=tuple((str(c), int(n)) for c, n in d["captions"]),
        labels=tuple((str(c), int(n)) for c, n in d["labels"]),
        text_feature=np.asarray(d["text_feature"], np.float32),
        histogram=np.asarray(d["histogram"], np.float32),
        crop=np.asarray(d["crop"], np.uint8).reshape(tuple(d["crop_shape"])),
        best_view=(int(d["best_view"][0]), int(d["best_view"][1])),
        points=np.asarray(d["points"], np.float32).reshape(-1, 3),
        box_min=tuple(float(v) for v in d["box_min"]),  # type: ignore[arg-type]
        box_max=tuple(float(v) for v in d["box_max"]),  # type: ignore[arg-type]
        n_views=int(d["n_views"]),
        mean_confidence=float(d["mean_confidence"]),
        mean_depth=float(d["mean_depth"]),
        frames=tuple(int(v) for v in d["frames"]),
    )


def crsg_to_json(crsg: CRSG) -> dict:
    """A JSON-ready dict, ``{"format": 1, ...}``; numpy arrays become (nested) lists."""
    return {
        "format": CRSG_FORMAT,
        "name": crsg.name,
        "instances": [_instance_to_json(i) for i in crsg.instances],
        "rooms": [
            {"name": r.name, "type": r.type, "bounds": list(r.bounds), "instances": list(r.instances)}
            for r in crsg.rooms
        ],
        "carriers": list(crsg.carriers),
        "carried": [list(e) for e in crsg.carried],
        "others": list(crsg.others),
        "candidates": list(crsg.candidates),
        "llm_candidates": list(crsg.llm_candidates),
    }


def crsg_from_json(data: dict) -> CRSG:
    """The inverse of ``crsg_to_json``; an unknown format is a one-line ValueError."""
    if data.get("format") != CRSG_FORMAT:
        raise ValueError(f"CRSG format {data.get('format')!r} is not supported (expected {CRSG_FORMAT})")
    ints = lambda xs: tuple(int(x) for x in xs)  # noqa: E731
    return CRSG(
        name=str(data["name"]),
        instances=tuple(_instance_from_json(d) for d in data["instances"]),
        rooms=tuple(
            RoomNode(
                str(r["name"]),
                str(r["type"]),
                tuple(float(v) for v in r["bounds"]),  # type: ignore[arg-type]
                ints(r["instances"]),
            )
            for r in data["rooms"]
        ),
        carriers=ints(data["carriers"]),
        carried=tuple((int(o), int(c)) for o, c in data["carried"]),
        others=ints(data["others"]),
        candidates=ints(data.get("candidates", ())),
        llm_candidates=ints(data.get("llm_candidates", ())),
    )


def save_crsg(crsg: CRSG, path: str | Path) -> None:
    """Write the JSON form atomically (a temporary file, then a rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(json.dumps(crsg_to_json(crsg)))
    os.replace(tmp, path)


def load_crsg(path: str | Path) -> CRSG:
    return crsg_from_json(json.loads(Path(path).read_text()))


# ----------------------------------------------------------------------------- picture


def draw_topdown(crsg: CRSG, path: str | Path, dpi: int = 120) -> None:
    """A top-down PNG: floor-plan rooms, carrier boxes, carried objects with lines to their
    carrier, other objects as grey crosses."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    fig = Figure(figsize=(8, 8))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for room in crsg.rooms:
        x0, y0, x1, y1 = room.bounds
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor="0.3", linewidth=1.5))
        ax.text(0.5 * (x0 + x1), y1 - 0.15, room.name, ha="center", va="top", fontsize=8, color="0.3")
    for c in crsg.carriers:
        inst = crsg.instance(c)
        (x0, y0, _), (x1, y1, _) = inst.box_min, inst.box_max
        ax.add_patch(
            Rectangle(
                (x0, y0), x1 - x0, y1 - y0, facecolor=(0.2, 0.5, 0.9, 0.25), edgecolor=(0.1, 0.3, 0.8), linewidth=1.0
            )
        )
        ax.text(0.5 * (x0 + x1), 0.5 * (y0 + y1), inst.label, ha="center", va="center", fontsize=6)
    for o, c in crsg.carried:
        (ox, oy, _), (cx, cy, _) = crsg.instance(o).center, crsg.instance(c).center
        ax.plot([ox, cx], [oy, cy], color=(0.9, 0.4, 0.1), linewidth=0.8)
        ax.plot([ox], [oy], "o", color=(0.9, 0.4, 0.1), markersize=3)
        ax.text(ox, oy, crsg.instance(o).label, fontsize=5, color=(0.6, 0.2, 0.0))
    for o in crsg.others:
        ox, oy, _ = crsg.instance(o).center
        ax.plot([ox], [oy], "x", color="0.5", markersize=3)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(
        f"CRSG {crsg.name}: {len(crsg.carriers)} carriers, {len(crsg.carried)} carried, {len(crsg.others)} others",
        fontsize=9,
    )
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(str(path), dpi=dpi)
