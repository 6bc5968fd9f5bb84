"""Paint: the RGBA of the colour names (``vocab.COLOR_NAMES``) small objects come in, and the
finishes of the structure (linear RGBA, 0..1)."""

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

# Floor and wall finishes a home draws from (``assets.home_finishes``): seeded per home and
# independent of the room type, so the floor does not tell which room a picture shows.
FLOOR_FINISHES: tuple[tuple[float, float, float, float], ...] = (
    (0.62, 0.48, 0.34, 1.0),  # oak
    (0.40, 0.27, 0.17, 1.0),  # walnut
    (0.74, 0.62, 0.46, 1.0),  # maple
    (0.55, 0.32, 0.22, 1.0),  # cherry
    (0.78, 0.76, 0.72, 1.0),  # light grey tile
    (0.82, 0.84, 0.86, 1.0),  # white tile
    (0.76, 0.68, 0.56, 1.0),  # beige tile
    (0.36, 0.38, 0.40, 1.0),  # slate
    (0.62, 0.34, 0.24, 1.0),  # terracotta
    (0.55, 0.50, 0.46, 1.0),  # taupe carpet
    (0.45, 0.48, 0.56, 1.0),  # blue-grey carpet
    (0.66, 0.56, 0.44, 1.0),  # sand carpet
)
WALL_FINISHES: tuple[tuple[float, float, float, float], ...] = (
    (0.90, 0.88, 0.84, 1.0),  # warm white
    (0.86, 0.88, 0.90, 1.0),  # cool white
    (0.82, 0.86, 0.78, 1.0),  # sage
    (0.80, 0.85, 0.90, 1.0),  # pale blue
    (0.88, 0.82, 0.72, 1.0),  # beige
    (0.78, 0.78, 0.78, 1.0),  # light grey
)
CEILING_COLOR = (0.96, 0.96, 0.95, 1.0)
DOOR_FRAME_COLOR = (0.40, 0.28, 0.18, 1.0)
