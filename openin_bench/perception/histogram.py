"""The paper's RGB histogram feature (Eq. "histogram") and its cosine similarity sim_RGB.

Each channel's values 0..255 fall into K equal intervals, bin i holding
i*256/K <= C(x, y) < (i+1)*256/K; the three per-channel histograms are concatenated (3K
values) and normalised to sum 1.
"""

from __future__ import annotations

import numpy as np


def masked_pixels(rgb: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """The (N, 3) uint8 pixels of an (H, W, 3) image under ``mask`` (all of them without one)."""
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] < 3:
        raise ValueError(f"rgb must be an (H, W, 3) uint8 image, got {rgb.dtype} {rgb.shape}")
    return rgb[..., :3].reshape(-1, 3) if mask is None else rgb[..., :3][np.asarray(mask, bool)]


def rgb_histogram(rgb: np.ndarray, mask: np.ndarray | None = None, bins: int = 8) -> np.ndarray:
    """Concatenated R, G, B histograms (shape (3*bins,), float32, sum 1) over the masked pixels.

    An empty mask gives all zeros (similar to nothing).
    """
    pixels = masked_pixels(rgb, mask)
    # floor(v * K / 256) is exactly the interval index of the paper's indicator condition.
    index = (pixels.astype(np.int64) * bins) // 256 + np.arange(3) * bins
    hist = np.bincount(index.ravel(), minlength=3 * bins).astype(np.float32)
    total = hist.sum()
    return hist / total if total > 0 else hist


def histogram_similarity(h1: np.ndarray, h2: np.ndarray) -> float:
    """Cosine similarity of two histograms (0.0 if either is empty)."""
    n1, n2 = float(np.linalg.norm(h1)), float(np.linalg.norm(h2))
    if n1 == 0.0 or n2 == 0.0:
        return 0.0
    return float(np.dot(h1, h2) / (n1 * n2))
