"""What pixels and colour words say about an object: colour names, the colour-aware same-object score.

Colour naming compares pixels with the scene palette (``OBJECT_COLORS``) in CIELAB, a
perceptual space, with lightness down-weighted because shading darkens a surface without
changing what colour a person would call it.
"""

from __future__ import annotations

import re

import numpy as np

from openin_bench.perception.histogram import histogram_similarity, masked_pixels
from openin_bench.scenes.colors import OBJECT_COLORS

LIGHTNESS_WEIGHT = 0.5
COLOR_SYNONYMS = {"gray": "grey"}
_COLOR_WORD = re.compile(r"\b(" + "|".join(sorted((*OBJECT_COLORS, *COLOR_SYNONYMS), key=len, reverse=True)) + r")\b")


def _linear_to_lab(rgb: np.ndarray) -> np.ndarray:
    """CIELAB (D65) of linear RGB values in 0..1, shape (..., 3)."""
    m = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
    xyz = rgb @ m.T / np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.stack([116 * f[..., 1] - 16, 500 * (f[..., 0] - f[..., 1]), 200 * (f[..., 1] - f[..., 2])], -1)


def _srgb_to_linear(rgb8: np.ndarray) -> np.ndarray:
    c = rgb8.astype(np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


_NAMES = tuple(OBJECT_COLORS)
_PALETTE_LAB = _linear_to_lab(np.array([OBJECT_COLORS[n][:3] for n in _NAMES]))


def dominant_color(rgb: np.ndarray, mask: np.ndarray | None = None) -> str | None:
    """The palette colour most of the (masked) sRGB uint8 pixels are nearest to; None if no pixel."""
    pixels = masked_pixels(rgb, mask)
    if len(pixels) == 0:
        return None
    colors, counts = np.unique(pixels, axis=0, return_counts=True)  # shading repeats values: name each once
    diff = _linear_to_lab(_srgb_to_linear(colors))[:, None, :] - _PALETTE_LAB[None]
    diff[..., 0] *= LIGHTNESS_WEIGHT
    nearest = np.argmin((diff**2).sum(-1), axis=1)
    return _NAMES[int(np.argmax(np.bincount(nearest, weights=counts, minlength=len(_NAMES))))]


def color_words(text: str) -> tuple[str, ...]:
    """Palette colours named in ``text``, in order, synonyms mapped ("gray" -> "grey")."""
    return tuple(COLOR_SYNONYMS.get(w, w) for w in _COLOR_WORD.findall(text.lower()))


def with_article(words: str) -> str:
    """ "a blue object", "an orange object"."""
    return ("an " if words[:1] in tuple("aeiou") else "a ") + words


def combine_same_object(p_text: float, hist_a: np.ndarray | None, hist_b: np.ndarray | None) -> float:
    """Mean of the description evidence and, when both are given, the histogram similarity."""
    if hist_a is None or hist_b is None:
        return p_text
    return 0.5 * p_text + 0.5 * max(0.0, histogram_similarity(np.asarray(hist_a), np.asarray(hist_b)))
