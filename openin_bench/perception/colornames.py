"""Naming the colour of pixels with a general colour-naming table, not the homes' palette.

The table is the XKCD colour survey (Munroe 2010; 949 names people gave to sRGB colours,
shipped with matplotlib as ``XKCD_COLORS``). Every survey name whose last word is one of
English's eleven basic colour terms (Berlin & Kay: black, white, grey, red, orange, yellow,
green, blue, purple, pink, brown) becomes a reference colour of that term: 558 references,
"dark red" and "brick red" both say red. Pixels are compared with them in CIELAB with the
lightness down-weighted (shading darkens a surface without changing its name); pixels of low
chroma are achromatic and named by lightness alone, since the survey has few greys.

Nothing here knows the RGB values the scene generator paints objects with: a shaded red cup
is called red because people call such pixels red.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..vocab import COLOR_NAMES, COLOR_SYNONYMS

LIGHTNESS_WEIGHT = 0.5  # of the L* difference in the nearest-reference distance
# Achromatic cut: C* below this is black, grey or white by L*. Chosen on scene_1 survey renders
# (objects of known colour, smoke-v0 camera): the value where black, grey and white objects
# stop being named by a tint of the wall light and saturated ones are not yet called grey.
ACHROMATIC_CHROMA = 14.0
BLACK_BELOW_L, WHITE_ABOVE_L = 30.0, 53.0  # L* cuts of the achromatic terms (same choice; the renderer's light is dim)


def srgb_to_lab(rgb8: np.ndarray) -> np.ndarray:
    """CIELAB (D65) of sRGB uint8 values, shape (..., 3)."""
    c = np.asarray(rgb8, np.float64) / 255.0
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    m = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
    xyz = linear @ m.T / np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.stack([116 * f[..., 1] - 16, 500 * (f[..., 0] - f[..., 1]), 200 * (f[..., 1] - f[..., 2])], -1)


@lru_cache(maxsize=1)
def _references() -> tuple[np.ndarray, np.ndarray]:
    """(Lab of each chromatic reference, index of its basic term)."""
    from matplotlib.colors import XKCD_COLORS, to_rgb

    labs, terms = [], []
    for name, hex_color in sorted(XKCD_COLORS.items()):
        word = name.split(":")[-1].split()[-1]
        last = COLOR_SYNONYMS.get(word, word)
        if last in COLOR_NAMES and last not in ("black", "white", "grey"):
            labs.append(np.round(np.array(to_rgb(hex_color)) * 255))
            terms.append(COLOR_NAMES.index(last))
    return srgb_to_lab(np.array(labs)), np.array(terms)


def term_indices(rgb8: np.ndarray) -> np.ndarray:
    """Index into COLOR_NAMES of each sRGB uint8 colour, shape (N, 3) -> (N,)."""
    lab = srgb_to_lab(rgb8.reshape(-1, 3))
    chroma = np.hypot(lab[:, 1], lab[:, 2])
    ref_lab, ref_term = _references()
    diff = lab[:, None, :] - ref_lab[None]
    diff[..., 0] *= LIGHTNESS_WEIGHT
    chromatic = ref_term[np.argmin((diff**2).sum(-1), axis=1)]
    achromatic = np.where(lab[:, 0] < BLACK_BELOW_L, 0, np.where(lab[:, 0] > WHITE_ABOVE_L, 1, 2))
    return np.where(chroma < ACHROMATIC_CHROMA, achromatic, chromatic)


def name_color(pixels: np.ndarray) -> str | None:
    """The basic colour term most of the sRGB uint8 ``pixels`` (N, 3) are called; None if empty."""
    if len(pixels) == 0:
        return None
    colors, counts = np.unique(pixels.reshape(-1, 3), axis=0, return_counts=True)  # name each value once
    votes = np.bincount(term_indices(colors), weights=counts, minlength=len(COLOR_NAMES))
    return COLOR_NAMES[int(np.argmax(votes))]


def name_linear_rgb(rgba: tuple[float, ...]) -> str:
    """The basic term of a linear-RGB material colour as lit head-on (for captions of meshes)."""
    linear = np.clip(np.asarray(rgba[:3], np.float64), 0.0, 1.0)
    srgb = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)
    return name_color(np.round(srgb * 255).astype(np.uint8)[None])
