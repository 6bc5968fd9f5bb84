"""Agent-side offline maps built from survey frames only (never the ground-truth Scene).

Owns the 3D instance map fused from RGB-D frames and their detections (``instances``: Open3D
point clouds, ConceptGraphs-style association) and the paper's Carrier-Relationship Scene
Graph on top of it (``crsg``: building / room / carrier / carried layers, JSON, PLY and a
top-down picture), the query interface all offline maps answer (``query``: ``Query``,
``QueryAnswer``, ``build_map`` over ``MAP_NAMES``; the CRSG's query) and the two comparison
maps (``conceptgraphs``: conceptgraphs-like, ``vlmap``: vlmap-like). Inputs are structural (``SurveyLike``, ``FrameLike``): the env's ``Survey``
fits without this package importing ``openin_bench.env``.
"""

from openin_bench.maps.inputs import FrameLike, SurveyLike
from openin_bench.maps.instances import (
    FusionParams,
    Instance,
    fuse_instances,
    fuse_survey,
)
from openin_bench.maps.crsg import (
    CRSG,
    CRSGParams,
    RoomNode,
    build_crsg,
    crsg_from_json,
    crsg_from_survey,
    crsg_to_json,
    draw_topdown,
    load_crsg,
    save_crsg,
)
from openin_bench.maps.query import (
    MAP_NAMES,
    CRSGMap,
    CRSGQueryParams,
    Query,
    QueryableMap,
    QueryAnswer,
    build_map,
    query_text,
)
from openin_bench.maps.conceptgraphs import ConceptGraphsLike
from openin_bench.maps.vlmap import VLMapLike, VLMapParams

__all__ = [
    "CRSG",
    "CRSGMap",
    "CRSGParams",
    "CRSGQueryParams",
    "ConceptGraphsLike",
    "FrameLike",
    "FusionParams",
    "Instance",
    "MAP_NAMES",
    "Query",
    "QueryAnswer",
    "QueryableMap",
    "RoomNode",
    "SurveyLike",
    "VLMapLike",
    "VLMapParams",
    "build_crsg",
    "build_map",
    "crsg_from_json",
    "crsg_from_survey",
    "crsg_to_json",
    "draw_topdown",
    "fuse_instances",
    "fuse_survey",
    "load_crsg",
    "query_text",
    "save_crsg",
]
