"""The typed language-model interface agents call, its result type and its errors.

Agents ask typed questions (is this a carrier, where is a cup likely, what does this
instruction ask for), never free prompts, so backends are interchangeable and their answers
can be cached and replayed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from openin_bench.vocab import KINDS


@dataclass(frozen=True)
class ParsedInstruction:
    """What an instruction asks for.

    ``categories``: the named category (semantic, instance) or, for a demand, the categories
    that serve it, best first. ``carrier``: the furniture named as the object's support
    ("on the desk" -> "desk"), as worded.
    """

    kind: str
    categories: tuple[str, ...]
    color: str | None = None
    carrier: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")


@runtime_checkable
class LanguageModel(Protocol):
    """Commonsense and vision-language questions of the OpenIN method (paper, Method section)."""

    def is_carrier(self, label: str) -> float:
        """Probability that a thing so labelled holds small household objects (carrier-layer filter)."""

    def rank_carriers(
        self, target: str, carriers: Sequence[str], room_of: Mapping[str, str] | None = None
    ) -> list[float]:
        """Per entry of ``carriers`` (labels may repeat), the likelihood in [0, 1] that ``target`` is on it.

        ``room_of`` maps a carrier label, or the target itself (its last known room), to a room
        name: the paper's same-room principle.
        """

    def score_frontiers(self, target: str, areas: Sequence[Sequence[str]]) -> list[float]:
        """Per entry of ``areas`` (the labels mapped around one frontier; possibly none), the
        likelihood in [0, 1] that ``target`` lies in that area. One question for all the areas,
        as OpenFMNav asks it (its ``main.py`` lists one "Description i: The area contains ..."
        per frontier in a single query; ``vl_prompt/prompt/scoring.py``): an area containing
        the target scores 1, an area containing nothing a neutral 0.4 to 0.6.
        """

    def parse_instruction(self, text: str, vocabulary: Sequence[str] | None = None) -> ParsedInstruction:
        """Kind, categories (from ``vocabulary`` if given), colour and carrier of an instruction."""

    def describe_image(self, rgb: np.ndarray, mask: np.ndarray | None = None, detections: object | None = None) -> str:
        """A short description of the (masked) object in an sRGB uint8 image, e.g. "a blue clock".

        ``detections``: optionally the front end's detections of this same image (a
        ``DetectionsLike``: ``label_image`` and ``items`` with caption, label, confidence);
        a backend may use them (the offline stand-in does) or look at the pixels only.
        """

    def same_object(
        self, description_a: str, description_b: str, hist_a: np.ndarray | None = None, hist_b: np.ndarray | None = None
    ) -> float:
        """Probability that two observations show the same object (the paper's sim_GPT)."""


class LLMError(RuntimeError):
    """A language-model call failed; the message is one line and never contains a secret."""


class LLMRequestError(LLMError):
    """The endpoint could not be reached or refused the request."""


class LLMReplyError(LLMError):
    """The endpoint replied, but not with the JSON the method asked for."""


class CacheMissError(LLMError):
    """A replay backend was asked something its cache has no reply for."""
