"""Agent-side offline maps built from survey frames only (never the ground-truth Scene).

Owns the 3D instance map fused from RGB-D frames and their detections (``instances``: Open3D
point clouds, ConceptGraphs-style association) and the paper's Carrier-Relationship Scene
Graph on top of it (``crsg``: building / room / carrier / carried layers, JSON, PLY and a
top-down picture). Inputs are structural (``SurveyLike``, ``FrameLike``): the env's ``Survey``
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

__all__ = [
    "CRSG",
    "CRSGParams",
    "FrameLike",
    "FusionParams",
    "Instance",
    "RoomNode",
    "SurveyLike",
    "build_crsg",
    "crsg_from_json",
    "crsg_from_survey",
    "crsg_to_json",
    "draw_topdown",
    "fuse_instances",
    "fuse_survey",
    "load_crsg",
    "save_crsg",
]
