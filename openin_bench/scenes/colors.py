"""Named colours of small objects and the materials of the structure (linear RGBA, 0..1)."""

from __future__ import annotations

OBJECT_COLORS: dict[str, tuple[float, float, float, float]] = {
    "red": (0.80, 0.08, 0.08, 1.0),
    "orange": (0.95, 0.45, 0.05, 1.0),
    "yellow": (0.95, 0.85, 0.10, 1.0),
    "green": (0.10, 0.60, 0.15, 1.0),
    "blue": (0.10, 0.25, 0.85, 1.0),
    "purple": (0.50, 0.15, 0.65, 1.0),
    "pink": (0.95, 0.50, 0.70, 1.0),
    "brown": (0.45, 0.28, 0.12, 1.0),
    "black": (0.04, 0.04, 0.04, 1.0),
    "white": (0.93, 0.93, 0.93, 1.0),
    "grey": (0.50, 0.50, 0.50, 1.0),
}

# Hues an observer confuses at range (used by the simulated detector's colour noise).
NEIGHBOUR_COLORS: dict[str, tuple[str, ...]] = {
    "red": ("orange", "pink", "brown"),
    "orange": ("red", "yellow", "brown"),
    "yellow": ("orange", "white"),
    "green": ("blue", "grey"),
    "blue": ("purple", "green", "black"),
    "purple": ("blue", "pink"),
    "pink": ("red", "purple", "white"),
    "brown": ("red", "orange", "black"),
    "black": ("grey", "blue", "brown"),
    "white": ("grey", "yellow"),
    "grey": ("white", "black"),
}

FLOOR_COLORS: dict[str, tuple[float, float, float, float]] = {
    "living room": (0.62, 0.48, 0.34, 1.0),
    "kitchen": (0.78, 0.76, 0.72, 1.0),
    "dining room": (0.58, 0.44, 0.30, 1.0),
    "bedroom": (0.66, 0.56, 0.44, 1.0),
    "bathroom": (0.82, 0.84, 0.86, 1.0),
    "office": (0.55, 0.50, 0.46, 1.0),
    "hallway": (0.70, 0.62, 0.52, 1.0),
}
WALL_COLOR = (0.90, 0.88, 0.84, 1.0)
CEILING_COLOR = (0.96, 0.96, 0.95, 1.0)
DOOR_FRAME_COLOR = (0.40, 0.28, 0.18, 1.0)
