"""The default language model: a STAND-IN for GPT-4o (DESIGN.md section 7, backend ``offline``).

Commonsense comes from the Housekeep human votes (where people would put 268 household
objects) matched to our labels by real SBERT similarity, with plain SBERT similarity as the
fallback for words the table lacks; images are judged from their pixels only (colour). It
reads none of the benchmark generator's tables (carrier weights, demand table), so it is no
oracle of the episodes: it can be wrong where a person or a real LLM would be too.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from openin_bench.llm.appearance import color_words, combine_same_object, dominant_color, with_article
from openin_bench.llm.housekeep import housekeep_for
from openin_bench.llm.protocol import ParsedInstruction
from openin_bench.llm.wording import bare_label, content_words, named_categories, normalize, split_carrier
from openin_bench.perception.sbert import TextEncoder, cosines, get_encoder
from openin_bench.vocab import OBJECT_LABELS

CARRIER_ANCHOR = "furniture for holding objects"  # the paper's carrier-layer text
CARRIER_MIDPOINT, CARRIER_SCALE = 0.3, 0.07  # logistic from carrier evidence to probability
OTHER_ROOM_WEIGHT = 0.8  # the paper's omega_r: a moved object usually stays in its room
CATEGORY_SIMILARITY = 0.75  # a word this close to a category names it ("cellphone" -> phone)
DEMAND_RATIO, DEMAND_FLOOR, DEMAND_TOP = 0.5, 0.2, 3
COLOR_CONFLICT_FACTOR = 0.5  # descriptions naming different colours are rarely one object
NEUTRAL_AREA_SCORE = 0.5  # an area with nothing mapped in it (OpenFMNav's prompt: 0.4 to 0.6)

# What each object is for, written for this model (not the episode generator's demand table).
USES = {
    "cup": "a cup is used for drinking water, juice, tea or coffee",
    "mug": "a mug is used for drinking coffee, tea or water",
    "bowl": "a bowl is used for eating soup, cereal, salad or fruit",
    "bottle": "a bottle holds water or another drink to take a sip from",
    "vase": "a vase holds cut flowers in water as a decoration",
    "book": "a book is used for reading stories or learning something",
    "clock": "a clock shows the time of day and can wake you up with an alarm",
    "remote": "a remote control switches the television on and off and changes the channel or volume",
    "laptop": "a laptop computer is used for working, writing emails and browsing the internet",
    "plant": "a potted house plant with green leaves decorates a room and makes it feel alive",
    "phone": "a mobile phone is used for calling people, sending messages and taking photos",
    "keys": "keys lock and unlock the front door, the car or a drawer",
}


class OfflineModel:
    """Housekeep + SBERT + pixel colour answers to the ``LanguageModel`` questions."""

    def __init__(self, encoder: TextEncoder | None = None, vocabulary: Sequence[str] | None = None) -> None:
        self.encoder = encoder or get_encoder()
        self.housekeep = housekeep_for(self.encoder)
        self.vocabulary = tuple(vocabulary or OBJECT_LABELS)

    def is_carrier(self, label: str) -> float:
        """Anchor similarity plus how readily people use the matched Housekeep receptacle, less
        how much more the label resembles a Housekeep object than a receptacle when it names
        one (a match of CATEGORY_SIMILARITY or more: "cup"; not a shared word: "tv stand" is
        no "phone stand")."""
        bare = bare_label(label)
        anchor = self.encoder.similarity(CARRIER_ANCHOR, bare)
        rec, obj = self.housekeep.match(bare, "receptacles"), self.housekeep.match(bare, "objects")
        usage = rec.best * float(rec.weight @ self.housekeep.capacity[rec.index])
        names_object = obj.best >= CATEGORY_SIMILARITY
        evidence = 0.5 * anchor + 0.5 * usage - (0.5 * max(0.0, obj.best - rec.best) if names_object else 0.0)
        return float(1.0 / (1.0 + np.exp(-(evidence - CARRIER_MIDPOINT) / CARRIER_SCALE)))

    def rank_carriers(
        self, target: str, carriers: Sequence[str], room_of: Mapping[str, str] | None = None
    ) -> list[float]:
        """Housekeep votes blended by match confidence with SBERT target-carrier similarity;
        carriers outside the target's last known room weighted by OTHER_ROOM_WEIGHT."""
        room_of = room_of or {}
        bare_target, bare_carriers = bare_label(target), [bare_label(c) for c in carriers]
        vectors = self.encoder.encode([bare_target, *bare_carriers, *room_of.values()])  # one batch
        target_room = room_of.get(target)
        scores = []
        for carrier, bare, vector in zip(carriers, bare_carriers, vectors[1:]):
            room = room_of.get(carrier)
            votes, confidence = self.housekeep.plausibility(bare_target, bare, room)
            fallback = max(0.0, float(cosines(vectors[0], vector)))
            score = confidence * votes + (1.0 - confidence) * fallback
            if target_room is not None and room is not None and room != target_room:
                score *= OTHER_ROOM_WEIGHT
            scores.append(float(score))
        return scores

    def score_frontiers(self, target: str, areas: Sequence[Sequence[str]]) -> list[float]:
        """OpenFMNav's scoring rules (``vl_prompt/prompt/scoring.py``) with Housekeep commonsense:
        an area holding the target's label scores 1, an empty area ``NEUTRAL_AREA_SCORE`` (the
        prompt's "give a score of 0.4 to 0.6"), any other area the best ``rank_carriers``
        likelihood of ``target`` over its labels (the most telling thing in it)."""
        bare_target = bare_label(target)
        labels = sorted({label for area in areas for label in area if bare_label(label) != bare_target})
        likelihood = dict(zip(labels, self.rank_carriers(target, labels))) if labels else {}
        scores = []
        for area in areas:
            if not area:
                scores.append(NEUTRAL_AREA_SCORE)
            elif any(bare_label(label) == bare_target for label in area):
                scores.append(1.0)
            else:
                scores.append(max(likelihood[label] for label in area))
        return scores

    def parse_instruction(self, text: str, vocabulary: Sequence[str] | None = None) -> ParsedInstruction:
        """Categories named literally or by a near-synonym; none named means a demand, whose
        categories are those whose use best matches the request."""
        vocabulary = tuple(normalize(v) for v in (vocabulary or self.vocabulary))
        carrier, rest = split_carrier(normalize(text))
        colors = color_words(rest)
        color = colors[0] if colors else None
        categories = named_categories(rest, vocabulary) or self._synonym_categories(rest, vocabulary)
        if not categories:  # a demand; "on the computer" in a demand names no carrier
            return ParsedInstruction("demand", self._serving_categories(text, vocabulary), color)
        kind = "instance" if color or carrier else "semantic"
        return ParsedInstruction(kind, categories, color, carrier)

    def _synonym_categories(self, text: str, vocabulary: tuple[str, ...]) -> tuple[str, ...]:
        words = content_words(text)
        if not words:
            return ()
        sims = cosines(self.encoder.encode(words), self.encoder.encode(list(vocabulary)))
        best = np.unravel_index(np.argmax(sims), sims.shape)
        return (vocabulary[best[1]],) if sims[best] >= CATEGORY_SIMILARITY else ()

    def _serving_categories(self, demand: str, vocabulary: tuple[str, ...]) -> tuple[str, ...]:
        uses = [USES.get(c, f"a {c}") for c in vocabulary]
        sims = cosines(self.encoder.encode(uses), self.encoder.encode([demand])[0])
        order = np.argsort(-sims, kind="stable")
        keep = max(DEMAND_RATIO * float(sims[order[0]]), DEMAND_FLOOR)
        chosen = [vocabulary[i] for i in order[:DEMAND_TOP] if sims[i] >= keep]
        return tuple(chosen or [vocabulary[order[0]]])

    def describe_image(self, rgb: np.ndarray, mask: np.ndarray | None = None, detections: object | None = None) -> str:
        """With ``detections`` of the image: "a <colour> <label>" from the most confident one
        (first on ties), its caption's colour word, else the dominant colour of its pixels
        (of ``mask`` if given); the detector's label and colour errors pass through as they
        are. Without detections: "a <colour> object" (pixels do not tell the category)."""
        items = tuple(getattr(detections, "items", None) or ()) if detections is not None else ()
        if not items:
            color = dominant_color(rgb, mask)
            return with_article(f"{color} object") if color else "an object"
        index = max(range(len(items)), key=lambda k: (float(items[k].confidence), -k))
        best = items[index]
        colors = color_words(best.caption)
        if colors:
            color = colors[0]
        else:
            if mask is None:
                label_image = getattr(detections, "label_image", None)
                mask = None if label_image is None else np.asarray(label_image) == index
                if mask is not None and not mask.any():
                    mask = None
            color = dominant_color(rgb, mask)
        label = normalize(best.label) or "object"
        return with_article(f"{color} {label}" if color else label)

    def same_object(
        self, description_a: str, description_b: str, hist_a: np.ndarray | None = None, hist_b: np.ndarray | None = None
    ) -> float:
        """SBERT similarity of the descriptions (halved if they name different colours),
        averaged with the histogram similarity when both histograms are given."""
        p_text = max(0.0, self.encoder.similarity(normalize(description_a), normalize(description_b)))
        colors_a, colors_b = set(color_words(description_a)), set(color_words(description_b))
        if colors_a and colors_b and not colors_a & colors_b:
            p_text *= COLOR_CONFLICT_FACTOR
        return combine_same_object(min(1.0, p_text), hist_a, hist_b)
