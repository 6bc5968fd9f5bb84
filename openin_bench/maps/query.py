"""Queries on the offline maps (paper, Experiments: "Multi-type Query on the Offline Map").

Owns the query interface every map answers (``Query`` -> ``QueryAnswer``, the
``QueryableMap`` protocol), the map registry ``build_map`` / ``MAP_NAMES``, the shared
reading of image queries (``query_text``) and the CRSG's own query (``CRSGMap``). The two
comparison maps live in ``maps.conceptgraphs`` (``conceptgraphs-like``) and ``maps.vlmap``
(``vlmap-like``).

A query is text, an image, or both (paper, "Navigation Strategy for a Displaced Object"):
an image alone is first described by the language model (the paper's text_1, GPT-4o there;
``LanguageModel.describe_image`` with the image's detections here), then searched as text;
with both, the text is searched, with the description's colour added when the text names
none. All three maps share this step, so they differ only in what they search.

Where the three maps differ:

- ``crsg`` (ours, the paper): fused 3D instances with caption lists and SBERT text features
  T_F, plus the carrier relation. The instruction is parsed (kind, categories, colour,
  carrier); only object instances (carried layer and small other objects) are candidates,
  ranked by sim(T_F_i, T) against "a <colour> <category>" (Eq. sbert_sim), with colour
  agreement of the captions counted, and a named carrier decides between alike candidates
  through carrier_of (the carried layer C(O_j)). So "the cup on the table" finds a cup, and
  the one on the table.
- ``conceptgraphs-like``: the same fused instances, one fused feature and one caption each,
  no carrier layer, no parsing: the instance most similar to the whole query text wins (as
  ConceptGraphs retrieves by CLIP similarity to the full query). "the cup on the table" may
  answer the table.
- ``vlmap-like``: a 2D top-down grid of per-cell label features (top surface wins), queried
  by one category word against a fixed label vocabulary; the answer is the largest region of
  that label. Small objects under larger ones vanish from the grid, colour and carrier are
  not queryable, and alike instances are not told apart.

Maps are built from survey frames only (agent side, DESIGN.md section 8).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from openin_bench.llm.appearance import color_words, with_article
from openin_bench.llm.protocol import LanguageModel, ParsedInstruction
from openin_bench.maps.crsg import CRSG, CRSGParams, build_crsg
from openin_bench.maps.inputs import SurveyLike, survey_name
from openin_bench.maps.instances import FusionParams, Instance, fuse_survey
from openin_bench.perception.sbert import TextEncoder, cosines, get_encoder

Vec3 = tuple[float, float, float]

MAP_NAMES = ("crsg", "conceptgraphs-like", "vlmap-like")


@dataclass(frozen=True, eq=False)
class Query:
    """What to find: ``text`` ("" for an image-only query), optionally a goal ``image``
    (sRGB uint8 (H, W, 3)) with its ``image_detections`` (a ``DetectionsLike`` of that image)."""

    text: str
    image: np.ndarray | None = None
    image_detections: object | None = None


@dataclass(frozen=True)
class QueryAnswer:
    """Where the map points: ``position`` (world metres), the map's own ``instance`` id (None
    for grid maps) and the text finally ``searched`` (after describing an image)."""

    position: Vec3
    instance: int | None
    searched: str


@runtime_checkable
class QueryableMap(Protocol):
    """An offline map that answers queries."""

    name: str

    def query(self, q: Query) -> QueryAnswer: ...


# ----------------------------------------------------------------------------- shared


def query_text(q: Query, llm: LanguageModel) -> str:
    """The text a map searches for ``q``.

    Text only: the text. Image only: text_1, the language model's description of the image
    (with its detections). Both: the text, plus the description's colour when the text names
    no colour (", the red one"). A query with neither is a ValueError.
    """
    text = q.text.strip()
    if q.image is None:
        if not text:
            raise ValueError("a query needs text, an image or both")
        return text
    text_1 = llm.describe_image(np.asarray(q.image), detections=q.image_detections)
    if not text:
        return text_1
    if color_words(text):
        return text
    colors = color_words(text_1)
    return f"{text.rstrip(' .')}, the {colors[0]} one" if colors else text


def target_phrase(category: str, color: str | None = None) -> str:
    """ "a red cup", "a cup": what a target instance's captions should resemble."""
    return with_article(f"{color} {category}" if color else category)


def color_agreement(instance: Instance, color: str) -> float:
    """Fraction of the instance's caption observations (by count) that name ``color`` (any
    object with (caption, count) ``captions`` will do: the agent's live graph uses it too)."""
    total = sum(n for _, n in instance.captions)
    if total <= 0:
        return 0.0
    return sum(n for c, n in instance.captions if color in color_words(c)) / total


def target_phrases(parsed: ParsedInstruction) -> list[str]:
    """ "a <colour> <category>" per parsed category ("a <colour> object" when none is named)."""
    return [target_phrase(c, parsed.color) for c in parsed.categories] or [target_phrase("object", parsed.color)]


def match_scores(
    features: np.ndarray, objects: Sequence, parsed: ParsedInstruction, encoder: TextEncoder, color_weight: float
) -> np.ndarray:
    """Per object (rows of ``features``, its T_F): max over the parsed categories of
    sim(T_F_i, T("a <colour> <category>")) (a demand's best category), plus ``color_weight`` x
    colour agreement (``objects[i].captions``) if a colour is named."""
    if len(objects) == 0:
        return np.zeros(0)
    sims = cosines(features, encoder.encode(target_phrases(parsed))).max(axis=1)
    if parsed.color:
        sims = sims + color_weight * np.array([color_agreement(o, parsed.color) for o in objects])
    return sims


def _position(values: Sequence[float]) -> Vec3:
    return (float(values[0]), float(values[1]), float(values[2]))


# ----------------------------------------------------------------------------- the CRSG's query


@dataclass(frozen=True)
class CRSGQueryParams:
    """Every threshold of the CRSG query. Similarities are SBERT cosines."""

    small_max_extent_m: float = CRSGParams().max_carried_extent_m
    """Other objects (neither carrier nor carried) are candidates when their larger
    horizontal side is at most this (the carried-layer size bound h() uses, 0.8 m): the paper's
    "other objects" that are small things, not furniture the LLM did not call a carrier. On
    scene_1 this keeps the bowl and cup on the tv stand (which the offline LLM does not call
    a carrier), a clock and a laptop, and also the stove, floor lamp and sink (all < 0.8 m;
    their captions score low against small-object phrases), and drops the tv stand and the
    toilet."""

    color_weight: float = 0.1
    """Added to sim(T_F_i, T) times the caption colour agreement when the instruction names a
    colour. On scene_1 SBERT alone already ranks the named colour first: over the ten
    "a <colour> <category>" phrases of its objects that have a same-category instance of
    another colour, the right one scores 0.13-0.24 above the best wrong one. The term is a
    tie-breaker for instances whose T_F mixes colour-confused views (T_F averages all
    captions, the agreement counts them); on scene_1's 27 test queries every weight in
    0-0.5 gives the same answers, 0.1 keeps it below the category gaps below."""

    carrier_margin: float = 0.1
    """When the instruction names a carrier, candidates scoring within this of the best are
    "alike", and the one whose carrier (carrier_of) best matches the named carrier wins. On
    scene_1, for "a <category>", the best instance of another category scores at least 0.159
    below the best of the asked one (remote; 0.197 cup, >= 0.26 the others), and instances of
    one category spread by at most 0.098 (books; the exception, 0.133, is a phone fused with
    remote captions). 0.1 lies between; with a colour named, wrong-colour instances fall
    >= 0.13 behind, so a named colour is not overruled by a named carrier. On scene_1's
    27 test queries margins 0.03-0.2 give the same answers."""


class CRSGMap:
    """The CRSG answering queries: the paper's target determination O_target on S_G.

    ``vocabulary``: the labels seen on the queryable instances (the carried layer and small
    other objects), given to ``parse_instruction``.
    """

    name = "crsg"

    def __init__(
        self,
        crsg: CRSG,
        llm: LanguageModel,
        encoder: TextEncoder | None = None,
        params: CRSGQueryParams = CRSGQueryParams(),
    ) -> None:
        self.crsg = crsg
        self.llm = llm
        self.encoder = encoder or get_encoder()
        self.params = params
        self.candidates = self._candidates()
        self.vocabulary = tuple(sorted({label for i in self.candidates for label, _ in self.crsg.instance(i).labels}))
        self._features = (
            np.stack([self.crsg.instance(i).text_feature for i in self.candidates]).astype(np.float32)
            if self.candidates
            else np.zeros((0, 0), np.float32)
        )

    def _candidates(self) -> tuple[int, ...]:
        """Carried layer C plus the small other objects; every instance if that is empty."""
        small = tuple(
            o for o in self.crsg.others if max(self.crsg.instance(o).size[:2]) <= self.params.small_max_extent_m
        )
        ids = tuple(sorted(set(self.crsg.carried_layer) | set(small)))
        return ids or tuple(i.id for i in self.crsg.instances)

    def parse(self, text: str) -> ParsedInstruction:
        return self.llm.parse_instruction(text, self.vocabulary or None)

    def scores(self, parsed: ParsedInstruction) -> np.ndarray:
        """``match_scores`` of the candidates."""
        return match_scores(
            self._features,
            [self.crsg.instance(i) for i in self.candidates],
            parsed,
            self.encoder,
            self.params.color_weight,
        )

    def carrier_match(self, object_id: int, carrier: str) -> float:
        """sim(T_F_j, SBERT(carrier words)) of the instance's carrier O_j; -1 if it has none."""
        j = self.crsg.carrier_of(object_id)
        if j is None:
            return -1.0
        return float(cosines(self.crsg.instance(j).text_feature, self.encoder.encode([carrier])[0]))

    def o_target(self, parsed: ParsedInstruction) -> int:
        """The target instance: best score; with a named carrier, among the candidates within
        ``carrier_margin`` of the best, the one carried by the best-matching carrier (ties: score)."""
        scores = self.scores(parsed)
        best = int(np.argmax(scores))
        if not parsed.carrier:
            return self.candidates[best]
        alike = np.flatnonzero(scores >= scores[best] - self.params.carrier_margin)
        ranked = max(
            alike.tolist(), key=lambda k: (self.carrier_match(self.candidates[k], parsed.carrier), float(scores[k]), -k)
        )
        return self.candidates[ranked]

    def query(self, q: Query) -> QueryAnswer:
        text = query_text(q, self.llm)
        target = self.o_target(self.parse(text))
        return QueryAnswer(_position(self.crsg.instance(target).center), target, text)


# ----------------------------------------------------------------------------- registry


def build_map(
    name: str,
    survey: SurveyLike,
    llm: LanguageModel,
    encoder: TextEncoder | None = None,
    *,
    instances: Sequence[Instance] | None = None,
) -> QueryableMap:
    """The map ``name`` (one of ``MAP_NAMES``) built from ``survey``.

    ``instances``: the survey's fused instances (``fuse_survey``) if already computed; the
    ``crsg`` and ``conceptgraphs-like`` maps share them (the vlmap-like map reads frames).
    An unknown name is a one-line ValueError naming the allowed maps.
    """
    if name not in MAP_NAMES:
        raise ValueError(f"unknown map {name!r}; choose one of: {', '.join(MAP_NAMES)}")
    encoder = encoder or get_encoder()
    if name == "vlmap-like":
        from openin_bench.maps.vlmap import VLMapLike

        return VLMapLike.from_survey(survey, llm, encoder)
    if instances is None:
        instances = fuse_survey(survey, encoder, FusionParams())
    if name == "conceptgraphs-like":
        from openin_bench.maps.conceptgraphs import ConceptGraphsLike

        return ConceptGraphsLike(instances, llm, encoder)
    crsg = build_crsg(instances, survey.floor_plan, llm, encoder, CRSGParams(), survey_name(survey))
    return CRSGMap(crsg, llm, encoder)
