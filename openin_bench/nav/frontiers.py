"""Frontiers of an agent's ``OccupancyMap``: where explored free space meets unknown space.

Unknown means neither explored nor obstacle, so free cells along a seen wall are no frontier.
Frontier cells are clustered 8-connected; tiny clusters (sensor speckle) are dropped.

Two keyword options of ``find_frontiers`` follow VLFM's frontier filtering (bdaiinstitute/vlfm,
``vlfm/mapping/obstacle_map.py`` ``ObstacleMap._get_frontiers``, which calls
naokiyokoyama/frontier_exploration ``frontier_detection.py`` ``detect_frontier_waypoints``):

- ``explored_dilation_m``: the explored area is dilated first (VLFM: a 5 x 5 px kernel at 20 px/m,
  i.e. 0.1 m, "to prevent small gaps between the explored area and the unnavigable area from
  being detected as frontiers"; VLFM then drops the non-navigable cells, so it cannot reach past
  a wall): here grown one cell at a time around obstacle cells, never into or across them;
- ``min_unknown_area``: unknown regions (4-connected, inside the map) smaller than this many
  m^2 count as explored, so no frontier borders them (``filter_out_small_unexplored``, which
  paints unexplored contours of area below ``area_thresh`` into the explored mask; VLFM's
  ``obstacle_map_area_threshold`` is 1.5 m^2). A frontier survives only where the unknown
  region behind it is at least ``min_unknown_area``: pockets behind furniture are dropped.

Both default to 0 (off): the behaviour of the plain frontier mask.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .grid_kernels import (
    bounding_box,
    clusters,
    component_of,
    dilate4,
    fill_small_unknown,
    frontier_cells,
    neighbour_offsets,
)
from .disk_cover import disk_cover, disk_half_widths, squared_reach
from .mapping import OccupancyMap


@dataclass(frozen=True, eq=False)
class Frontier:
    """One cluster: its cells (``(k, 2)`` array of ``(iy, ix)``), centroid in world metres, size in cells."""

    cells: np.ndarray
    centroid: tuple[float, float]

    @property
    def size(self) -> int:
        return len(self.cells)


def frontier_mask(
    occupancy: OccupancyMap, *, min_unknown_area: float = 0.0, explored_dilation_m: float = 0.0
) -> np.ndarray:
    """Explored free cells with a 4-neighbour that is unknown (options as in ``find_frontiers``)."""
    (rows, cols), mask = _frontier_crop(occupancy, min_unknown_area, explored_dilation_m)
    full = np.zeros(occupancy.shape, dtype=bool)
    full[rows, cols] = mask
    return full


def filtered_explored(
    occupancy: OccupancyMap, *, min_unknown_area: float = 0.0, explored_dilation_m: float = 0.0
) -> np.ndarray:
    """The explored mask frontiers are extracted from: dilated by ``explored_dilation_m`` (4-connected
    steps of one cell that never enter, or cross, an obstacle cell), then with every 4-connected unknown region (neither explored nor
    obstacle) of less than ``min_unknown_area`` m^2 filled in."""
    box = _seen_box(occupancy, min_unknown_area, explored_dilation_m)
    full = occupancy.explored.copy()
    full[box] = _filtered_explored(
        occupancy, box, _crop(occupancy.obstacle, box), min_unknown_area, explored_dilation_m
    )
    return full


def _seen_box(occupancy: OccupancyMap, min_unknown_area: float, explored_dilation_m: float) -> tuple[slice, slice]:
    """Where frontiers can be: the box around the explored and obstacle cells, grown by the
    dilation and two cells, so its rim is unknown and outside it nothing changes; the whole map
    when that box reaches the map's edge or leaves too little unknown outside it to be a large
    region (then the rim's region is not known to be large)."""
    whole = (slice(0, occupancy.shape[0]), slice(0, occupancy.shape[1]))
    r0, r1, c0, c1 = bounding_box(occupancy.explored, occupancy.obstacle)
    if r0 < 0:
        return whole
    pad = int(round(explored_dilation_m / occupancy.resolution)) + 2
    (h, w), (y0, y1), (x0, x1) = occupancy.shape, (r0 - pad, r1 + pad + 1), (c0 - pad, c1 + pad + 1)
    outside = h * w - (y1 - y0) * (x1 - x0)
    if y0 < 1 or x0 < 1 or y1 > h - 1 or x1 > w - 1 or outside * occupancy.resolution**2 < min_unknown_area:
        return whole
    return slice(y0, y1), slice(x0, x1)


def _crop(raster: np.ndarray, box: tuple[slice, slice]) -> np.ndarray:
    """A contiguous copy of ``raster`` inside ``box`` (the kernels read it faster than a strided view)."""
    return np.ascontiguousarray(raster[box])


def _filtered_explored(
    occupancy: OccupancyMap,
    box: tuple[slice, slice],
    obstacle: np.ndarray,
    min_unknown_area: float,
    explored_dilation_m: float,
) -> np.ndarray:
    """``filtered_explored`` inside ``box`` (from ``_seen_box``; ``obstacle``: the obstacle raster's ``_crop``
    there). Outside a box smaller than the map lies one unknown ring region, larger than
    ``min_unknown_area``: the box's unknown rim is part of it."""
    explored = _crop(occupancy.explored, box)
    r = int(round(explored_dilation_m / occupancy.resolution))
    if r > 0:  # grown cell by cell around obstacles, so it never jumps a thin wall
        explored = dilate4(explored, ~obstacle, r)
    if min_unknown_area > 0:  # in a box smaller than the map, the rim's region continues outside it
        rim_is_open = explored.shape != occupancy.shape
        explored = fill_small_unknown(explored, obstacle, occupancy.resolution**2, min_unknown_area, rim_is_open)
    return explored


def _frontier_crop(
    occupancy: OccupancyMap, min_unknown_area: float, explored_dilation_m: float
) -> tuple[tuple[slice, slice], np.ndarray]:
    """The box holding every frontier cell and the frontier mask inside it."""
    box = _seen_box(occupancy, min_unknown_area, explored_dilation_m)
    obstacle = _crop(occupancy.obstacle, box)
    explored = _filtered_explored(occupancy, box, obstacle, min_unknown_area, explored_dilation_m)
    return box, frontier_cells(explored, obstacle)


def find_frontiers(
    occupancy: OccupancyMap, min_size: int = 5, *, min_unknown_area: float = 0.0, explored_dilation_m: float = 0.0
) -> list[Frontier]:
    """Frontier clusters of at least ``min_size`` cells, largest first.

    ``explored_dilation_m`` dilates the explored area first; ``min_unknown_area`` (m^2) drops
    frontiers unless the unknown region behind them is at least that large (see the module
    docstring: VLFM's ``ObstacleMap._get_frontiers``). Both 0: the plain frontier mask.
    Worked out in the box around what has been seen (``_seen_box``): the same clusters, in the
    same order, as on the whole map.
    """
    (rows, cols), mask = _frontier_crop(occupancy, min_unknown_area, explored_dilation_m)
    iy, ix, starts = clusters(mask, True)
    n = len(starts) - 1
    if n == 0:
        return []
    cells = np.stack([iy + rows.start, ix + cols.start], axis=1)
    sizes = np.diff(starts)
    # cluster means: integer sums are exact in float64, as in ``ndarray.mean``
    x, y = occupancy.cell_to_world(
        np.add.reduceat(cells[:, 0], starts[:-1]) / sizes, np.add.reduceat(cells[:, 1], starts[:-1]) / sizes
    )
    frontiers = [
        Frontier(cells[starts[k] : starts[k + 1]], (float(x[k]), float(y[k]))) for k in range(n) if sizes[k] >= min_size
    ]
    return sorted(frontiers, key=lambda f: -f.size)


def reachable_area(occupancy: OccupancyMap, robot_xy: tuple[float, float]) -> np.ndarray:
    """Explored navigable cells 8-connected to the robot's cell, or to the navigable cell nearest
    it (the robot may stand within ``robot_radius`` of a wall it has just seen)."""
    nav = occupancy.navigable()
    ry, rx = occupancy.world_to_cell(*robot_xy)
    if not (occupancy.inside(ry, rx) and nav.any()):
        return np.zeros(occupancy.shape, dtype=bool)
    if not nav[ry, rx]:
        ry, rx = ndimage.distance_transform_edt(~nav, return_distances=False, return_indices=True)[:, ry, rx]
    return component_of(nav, int(ry), int(rx), *neighbour_offsets(eight=True))


def approach_point(
    occupancy: OccupancyMap, frontier: Frontier, reachable: np.ndarray, max_distance: float = 1.0
) -> tuple[float, float] | None:
    """The ``reachable`` cell nearest the frontier's centroid among those within ``max_distance``
    of one of its cells (world centre; ``near_frontier``), or None."""
    near = near_frontier(occupancy, frontier, max_distance)
    if near is None:
        return None
    (y0, x0), mask = near
    cy, cx = np.nonzero(reachable[y0 : y0 + mask.shape[0], x0 : x0 + mask.shape[1]] & mask)
    if cy.size == 0:
        return None
    x, y = occupancy.cell_to_world(cy + y0, cx + x0)
    best = np.argmin(np.hypot(x - frontier.centroid[0], y - frontier.centroid[1]))
    return float(x[best]), float(y[best])


def near_frontier(
    occupancy: OccupancyMap, frontier: Frontier, max_distance: float
) -> tuple[tuple[int, int], np.ndarray] | None:
    """The cells within ``max_distance`` of one of the frontier's cells, in the window around it that holds them
    all: (window's first row and column, mask), None when not even the frontier's own cells are. Within:
    ``distance_transform_edt`` of the frontier times the resolution at most ``max_distance``, tested without the
    transform (``disk_cover``)."""
    reach = squared_reach(max_distance, occupancy.resolution)
    if reach < 0:
        return None
    pad = int(np.ceil(max_distance / occupancy.resolution)) + 1
    h, w = occupancy.shape
    y0, x0 = np.maximum(frontier.cells.min(axis=0) - pad, 0)
    y1, x1 = np.minimum(frontier.cells.max(axis=0) + pad + 1, (h, w))
    fy, fx = frontier.cells[:, 0] - y0, frontier.cells[:, 1] - x0
    return (int(y0), int(x0)), disk_cover(int(y1 - y0), int(x1 - x0), fy, fx, disk_half_widths(reach))
