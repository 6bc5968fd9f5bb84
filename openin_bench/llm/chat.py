"""The typed questions as JSON chat prompts, their strict reply parsers, and the reply cache lookup.

Shared by the OpenAI-compatible backend (a cache miss asks the endpoint) and the replay
backend (a cache miss is an error): both build identical messages and parameters, so a cache
written by one is read by the other.
"""

from __future__ import annotations

import base64
import io
import json
import re
from collections.abc import Callable, Mapping, Sequence
from typing import TypeVar

import numpy as np
from PIL import Image

from openin_bench.llm.appearance import combine_same_object
from openin_bench.llm.cache import ReplyCache, cache_key
from openin_bench.llm.protocol import LLMReplyError, ParsedInstruction
from openin_bench.vocab import KINDS

T = TypeVar("T")

SYSTEM = (
    "You are the commonsense and vision module of a household robot that searches for small "
    "objects. Answer with a single JSON object and nothing else."
)
MASK_MARGIN_PX = 4
_FENCE = re.compile(r"^```(?:json)?\s*(.*?)\s*```$", re.DOTALL)


def request_params(json_mode: bool, max_tokens: int | None) -> dict:
    """Sampling parameters sent with every request (and hashed into cache keys): temperature 0."""
    params: dict = {"temperature": 0}
    if max_tokens is not None:
        params["max_tokens"] = max_tokens
    if json_mode:
        params["response_format"] = {"type": "json_object"}
    return params


def image_data_url(rgb: np.ndarray, mask: np.ndarray | None = None) -> str:
    """PNG data URL of an sRGB uint8 image; with a mask, cropped to it and grey outside it."""
    rgb = np.ascontiguousarray(np.asarray(rgb)[..., :3])
    if rgb.dtype != np.uint8 or rgb.ndim != 3:
        raise ValueError(f"rgb must be an (H, W, 3) uint8 image, got {rgb.dtype} {rgb.shape}")
    if mask is not None:
        mask = np.asarray(mask, bool)
        rows, cols = np.flatnonzero(mask.any(1)), np.flatnonzero(mask.any(0))
        if len(rows) == 0:
            raise ValueError("describe_image: the mask selects no pixel")
        r0, r1 = max(rows[0] - MASK_MARGIN_PX, 0), rows[-1] + MASK_MARGIN_PX + 1
        c0, c1 = max(cols[0] - MASK_MARGIN_PX, 0), cols[-1] + MASK_MARGIN_PX + 1
        rgb = np.where(mask[..., None], rgb, np.uint8(128))[r0:r1, c0:c1]
    buffer = io.BytesIO()
    Image.fromarray(rgb).save(buffer, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def reply_object(method: str, content: str) -> dict:
    """The JSON object of a reply (a ```json fence around it tolerated); LLMReplyError otherwise."""
    text = content.strip()
    fenced = _FENCE.match(text)
    try:
        value = json.loads(fenced.group(1) if fenced else text)
    except json.JSONDecodeError:
        value = None
    if not isinstance(value, dict):
        raise LLMReplyError(f"{method}: reply is not a JSON object: {text[:120]!r}")
    return value


def _scores_parser(method: str, n: int):
    """A reply parser for {"scores": [n probabilities]}; anything else is an LLMReplyError."""

    def parse(reply: dict) -> list[float]:
        scores = reply.get("scores")
        if not isinstance(scores, list) or len(scores) != n:
            raise LLMReplyError(f"{method}: 'scores' must be a list of {n} numbers, got {scores!r}")
        return [_probability(method, {"score": s}, "score") for s in scores]

    return parse


def _probability(method: str, reply: dict, key: str = "probability") -> float:
    value = reply.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
        raise LLMReplyError(f"{method}: {key!r} must be a number in [0, 1], got {value!r}")
    return float(value)


def _optional_word(method: str, reply: dict, key: str) -> str | None:
    value = reply.get(key)
    if value is None:
        return None
    if not isinstance(value, str):
        raise LLMReplyError(f"{method}: {key!r} must be a string or null, got {value!r}")
    return value.strip().lower() or None


def _listing(labels: Sequence[str]) -> str:
    """ "a, b, and c" as OpenFMNav's object_query_constructor joins names; "nothing" for none."""
    names = [str(label).replace("_", " ") for label in labels]
    if not names:
        return "nothing"
    if len(names) <= 2:
        return " and ".join(names)
    return ", ".join(names[:-1]) + ", and " + names[-1]


class ChatModel:
    """``LanguageModel`` over chat messages; a subclass decides what a cache miss does (``_miss``)."""

    def __init__(self, model: str, cache: ReplyCache, json_mode: bool = True, max_tokens: int | None = 512) -> None:
        self.model = model
        self.cache = cache
        self.params = request_params(json_mode, max_tokens)

    def _ask(self, method: str, user: str | list, parse: Callable[[dict], T]) -> T:
        messages = [{"role": "system", "content": SYSTEM}, {"role": "user", "content": user}]
        key = cache_key(self.model, messages, self.params)
        reply = self.cache.get(key)
        if reply is None:
            return self._miss(method, messages, key, parse)
        try:
            return parse(reply_object(method, reply))
        except LLMReplyError as error:
            return self._damaged(method, messages, key, parse, error)

    def _miss(self, method: str, messages: list[dict], key: str, parse: Callable[[dict], T]) -> T:
        raise NotImplementedError

    def _damaged(
        self, method: str, messages: list[dict], key: str, parse: Callable[[dict], T], error: LLMReplyError
    ) -> T:
        """A cached reply that does not parse (edited, or from an older parser): asked again, and the
        row replaced by what ``_miss`` stores."""
        return self._miss(method, messages, key, parse)

    def is_carrier(self, label: str) -> float:
        user = (
            f"Object label: {json.dumps(label)}.\nIs this a piece of furniture or a surface on which small "
            "household objects (cups, books, phones, keys) are commonly placed, so that a robot looking "
            'for such objects should search it? Reply {"probability": p} with p in [0, 1].'
        )
        return self._ask("is_carrier", user, lambda r: _probability("is_carrier", r))

    def rank_carriers(
        self, target: str, carriers: Sequence[str], room_of: Mapping[str, str] | None = None
    ) -> list[float]:
        if not carriers:
            return []
        room_of = room_of or {}
        listing = [{"index": i, "label": c, "room": room_of.get(c)} for i, c in enumerate(carriers)]
        seen = f" It was last seen in the {room_of[target]}." if target in room_of else ""
        user = (
            f"Target object: {json.dumps(target)}.{seen}\nCarriers (furniture that can hold it):\n"
            f"{json.dumps(listing)}\nFor each carrier, how likely is the target to be found on it now? Use "
            "household commonsense (a cup is unlikely to be placed on a toilet) and prefer carriers in the "
            'room where the target was last seen. Reply {"scores": [s_0, ..., s_n]}: one number in [0, 1] '
            "per carrier, in the given order."
        )

        return self._ask("rank_carriers", user, _scores_parser("rank_carriers", len(carriers)))

    def score_frontiers(self, target: str, areas: Sequence[Sequence[str]]) -> list[float]:
        """OpenFMNav's frontier-scoring rules (``vl_prompt/prompt/scoring.py``: SYSTEM_PROMPT) and
        area descriptions (``vl_prompt/p_manager.py``: object_query_constructor; "This area
        contains nothing." for an empty one, ``main.py``), asked for a JSON list instead of its
        free-text "Answer: [...]"."""
        if not areas:
            return []
        descriptions = [f"- Description {i}: The area contains {_listing(area)}." for i, area in enumerate(areas)]
        user = (
            f"Goal: {json.dumps(target)}\nAreas around the frontiers of the explored map:\n"
            + "\n".join(descriptions)
            + "\nFor each area, how likely is the goal to be in it? Imagine what kind of "
            "room the area is in (a bedroom, a living room, a bathroom, ...) and use household commonsense. If "
            "the goal is already in the description, the score is 1. If an area contains nothing, the goal may "
            "still be there: give it 0.4 to 0.6, higher when the other areas are not likely to contain the goal. "
            'Reply {"scores": [s_0, ..., s_n]}: one number in [0, 1] per area, in the given order.'
        )

        return self._ask("score_frontiers", user, _scores_parser("score_frontiers", len(areas)))

    def parse_instruction(self, text: str, vocabulary: Sequence[str] | None = None) -> ParsedInstruction:
        allowed = None if vocabulary is None else [v.lower() for v in vocabulary]
        choose = (
            f"Object categories (choose only from these): {json.dumps(allowed)}."
            if allowed is not None
            else 'Object categories are short lowercase nouns (e.g. "cup").'
        )
        user = (
            f'Instruction: {json.dumps(text)}\n{choose}\nClassify the instruction: "semantic" asks for any '
            'object of a category, "instance" for a particular object described by its colour or by the '
            'furniture it is on, "demand" states a need without naming the object. Reply {"kind": '
            '"semantic"|"instance"|"demand", "categories": [the named category, or for a demand the '
            'categories that serve it, best first], "color": colour word or null, "carrier": the '
            "furniture the object is said to be on, or null}."
        )

        def parse(reply: dict) -> ParsedInstruction:
            kind, categories = reply.get("kind"), reply.get("categories")
            if kind not in KINDS:
                raise LLMReplyError(f"parse_instruction: 'kind' must be one of {KINDS}, got {kind!r}")
            if not isinstance(categories, list) or not all(isinstance(c, str) and c.strip() for c in categories):
                raise LLMReplyError(f"parse_instruction: 'categories' must be a list of words, got {categories!r}")
            categories = tuple(c.strip().lower() for c in categories)
            if allowed is not None and not set(categories) <= set(allowed):
                raise LLMReplyError(f"parse_instruction: categories {categories} are not all in the vocabulary")
            return ParsedInstruction(
                kind,
                categories,
                _optional_word("parse_instruction", reply, "color"),
                _optional_word("parse_instruction", reply, "carrier"),
            )

        return self._ask("parse_instruction", user, parse)

    def describe_image(self, rgb: np.ndarray, mask: np.ndarray | None = None, detections: object | None = None) -> str:
        """The VLM looks at the pixels only (as GPT-4o does in the paper); ``detections`` are
        ignored, so the messages, and the cache keys of recorded runs, stay the same."""
        del detections
        user = [
            {
                "type": "text",
                "text": "Describe the object in this image (grey pixels are background) in a short "
                'phrase: article, colour, category, e.g. "a blue clock". Reply {"description": phrase}.',
            },
            {"type": "image_url", "image_url": {"url": image_data_url(rgb, mask)}},
        ]

        def parse(reply: dict) -> str:
            description = reply.get("description")
            if not isinstance(description, str) or not description.strip():
                raise LLMReplyError(f"describe_image: 'description' must be a non-empty string, got {description!r}")
            return description.strip()

        return self._ask("describe_image", user, parse)

    def same_object(
        self, description_a: str, description_b: str, hist_a: np.ndarray | None = None, hist_b: np.ndarray | None = None
    ) -> float:
        user = (
            f"Observation A: {json.dumps(description_a)}\nObservation B: {json.dumps(description_b)}\nHow "
            "likely do they show the same physical object (same category and colour; wording may differ)? "
            'Reply {"probability": p} with p in [0, 1].'
        )
        p_text = self._ask("same_object", user, lambda r: _probability("same_object", r))
        return combine_same_object(p_text, hist_a, hist_b)
