"""Shortest paths in the robot's own action lattice: 0.25 m moves along 12 headings.

Turning costs no path length, so the path-length-optimal plan is the one with the fewest
forward moves. A breadth-first search over positions reachable by such moves (one position
kept per 5 cm cell; compiled, in ``lattice_kernel``) finds it. Each move is collision-checked the
way ``NavGrid.move`` checks it (samples every half cell), so following the plan never collides.
Works on any navigable mask: the oracle uses the ground truth, an agent could use its map.
"""

from __future__ import annotations

import math

import numpy as np

from .lattice_kernel import fewest_moves

HEADINGS = 12
EDGE_EPS = 1e-6  # a position this close to a cell edge must be in the goal on both sides


def plan_moves(
    navigable: np.ndarray,
    resolution: float,
    start: tuple[float, float],
    goal: np.ndarray,
    step: float = 0.25,
    max_moves: int = 400,
) -> list[int] | None:
    """Heading indices (k * 30 deg) of the fewest-move path from ``start`` into ``goal``, or None."""
    angles = np.arange(HEADINGS) * (2 * math.pi / HEADINGS)
    moves = step * np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (12, 2)
    samples = max(1, math.ceil(step / (resolution / 2)))
    t = np.arange(1, samples + 1) / samples
    found, plan = fewest_moves(
        np.ascontiguousarray(navigable, dtype=bool),
        np.ascontiguousarray(goal, dtype=bool),
        float(resolution),
        float(start[0]),
        float(start[1]),
        moves,
        t,
        EDGE_EPS,
        int(max_moves),
    )
    return plan.tolist() if found else None
