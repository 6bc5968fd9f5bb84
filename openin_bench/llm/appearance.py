"""What pixels and colour words say about an object: colour names, the colour-aware same-object score.

Colours are named with a general colour-naming table (``perception.colornames``: the XKCD
survey's names folded to the eleven basic colour terms), not the palette the homes are
painted from.
"""

from __future__ import annotations

import re

import numpy as np

from openin_bench.perception.colornames import name_color
from openin_bench.perception.histogram import histogram_similarity, masked_pixels
from openin_bench.vocab import COLOR_NAMES, COLOR_SYNONYMS

_COLOR_WORD = re.compile(r"\b(" + "|".join(sorted((*COLOR_NAMES, *COLOR_SYNONYMS), key=len, reverse=True)) + r")\b")


def dominant_color(rgb: np.ndarray, mask: np.ndarray | None = None) -> str | None:
    """The basic colour term most of the (masked) sRGB uint8 pixels are called; None if no pixel."""
    return name_color(masked_pixels(rgb, mask))


def color_words(text: str) -> tuple[str, ...]:
    """Basic colour terms named in ``text``, in order, synonyms mapped ("gray" -> "grey")."""
    return tuple(COLOR_SYNONYMS.get(w, w) for w in _COLOR_WORD.findall(text.lower()))


def with_article(words: str) -> str:
    """ "a blue object", "an orange object"."""
    return ("an " if words[:1] in tuple("aeiou") else "a ") + words


def combine_same_object(p_text: float, hist_a: np.ndarray | None, hist_b: np.ndarray | None) -> float:
    """Mean of the description evidence and, when both are given, the histogram similarity."""
    if hist_a is None or hist_b is None:
        return p_text
    return 0.5 * p_text + 0.5 * max(0.0, histogram_similarity(np.asarray(hist_a), np.asarray(hist_b)))
