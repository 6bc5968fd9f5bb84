"""Perception front end every agent shares.

Owns the simulated open-vocabulary detector + captioner (a seeded noise model over the
renderer's instance segmentation, standing in for the paper's CropFormer + Tokenize Anything),
the real SBERT text encoder (all-MiniLM-L6-v2, offline) and the paper's RGB histogram feature.
"""

from openin_bench.perception.detector import (
    Detection,
    Detections,
    DetectorNoise,
    FrontEnd,
    ObjectFacts,
    Phantom,
    PhantomView,
    detect,
    detect_with_sources,
    detection_masks,
)
from openin_bench.perception.histogram import histogram_similarity, rgb_histogram
from openin_bench.perception.sbert import TextEncoder, get_encoder

__all__ = [
    "Detection",
    "Detections",
    "DetectorNoise",
    "FrontEnd",
    "ObjectFacts",
    "Phantom",
    "PhantomView",
    "TextEncoder",
    "detect",
    "detect_with_sources",
    "detection_masks",
    "get_encoder",
    "histogram_similarity",
    "rgb_histogram",
]
