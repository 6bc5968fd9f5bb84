"""Ground-truth navigation grid: occupancy, robot-radius inflation, geodesics, collision.

Owned here: the harness's two geodesics.

- ``distance_field`` / ``geodesic_distance``: **8-connected Dijkstra on the navigable 5 cm cells**
  (edge cost ``res`` for axis moves, ``res * sqrt(2)`` for diagonals; a diagonal move needs both
  adjacent axis cells navigable, so paths never cut a wall corner). One solve gives every cell's
  value, so it serves per-step distance-to-goal and the region test; it overestimates Euclidean
  length by up to ~8 % off-axis and 2-4 % on room-scale paths.
- ``any_angle_distance``: SPL's shortest path ``l`` (DESIGN.md section 4, since suites v1): the
  exact any-angle shortest path in the navigable squares (a visibility graph over the grid's
  reflex corners, exact line of sight, a straight last leg to the region), as Habitat's navmesh
  geodesic is exact on its mesh.

Either choice is fixed per env version (a change moves every SPL and must bump it).

Layout: arrays are indexed ``[iy, ix]`` (row = y); cell ``(iy, ix)`` has its centre at
``((ix + 0.5) * res, (iy + 0.5) * res)`` in world metres. Everything outside the grid is blocked.
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from openin_bench.types import Pose2D, Rect, Scene

from .lattice_kernel import free_steps

# (dy, dx, cost in cells) of the 8 moves
_STEPS = tuple((dy, dx, math.hypot(dy, dx)) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx)


def _rect_cells(rect: Rect, res: float, shape: tuple[int, int]) -> tuple[slice, slice]:
    """Row/column slices of every cell that overlaps the open rectangle."""
    x0, y0, x1, y1 = rect
    eps = 1e-9
    ix0, ix1 = math.floor(x0 / res + eps), math.ceil(x1 / res - eps)
    iy0, iy1 = math.floor(y0 / res + eps), math.ceil(y1 / res - eps)
    clip = lambda v, n: min(max(v, 0), n)  # noqa: E731
    return slice(clip(iy0, shape[0]), clip(iy1, shape[0])), slice(clip(ix0, shape[1]), clip(ix1, shape[1]))


class NavGrid:
    """Occupancy raster of one scene plus the navigable mask after robot-radius inflation."""

    def __init__(self, free: np.ndarray, resolution: float, robot_radius: float, walls: np.ndarray | None = None):
        self.free = np.asarray(free, dtype=bool)
        # cells a goal region cannot see through (walls); furniture does not hide a target on it
        self.walls = np.zeros_like(self.free) if walls is None else np.asarray(walls, dtype=bool)
        self.resolution = float(resolution)
        self.robot_radius = float(robot_radius)
        # distance (cell centres) from each free cell to the nearest blocked cell; the grid border counts as blocked
        clearance = ndimage.distance_transform_edt(np.pad(self.free, 1))[1:-1, 1:-1]
        self.navigable = np.ascontiguousarray(self.free & (clearance * self.resolution > self.robot_radius))
        self._graph = self._build_graph()

    @classmethod
    def from_masks(cls, free_mask: np.ndarray, resolution: float = 0.05, robot_radius: float = 0.18) -> NavGrid:
        return cls(free_mask, resolution, robot_radius)

    @classmethod
    def from_scene(cls, scene: Scene, resolution: float = 0.05, robot_radius: float = 0.18) -> NavGrid:
        """Rooms are free floor; walls and furniture footprints block (small objects stand on furniture)."""
        width = math.ceil(scene.extent[0] / resolution - 1e-6)
        height = math.ceil(scene.extent[1] / resolution - 1e-6)
        xs = (np.arange(width) + 0.5) * resolution
        ys = (np.arange(height) + 0.5) * resolution
        free = np.zeros((height, width), dtype=bool)
        for room in scene.rooms:
            x0, y0, x1, y1 = room.bounds
            free |= ((ys >= y0) & (ys <= y1))[:, None] & ((xs >= x0) & (xs <= x1))[None, :]
        walls = np.zeros_like(free)
        for wall in scene.walls:
            walls[_rect_cells(wall.bounds, resolution, free.shape)] = True
        free &= ~walls
        for f in scene.furniture:
            free[_rect_cells(f.footprint, resolution, free.shape)] = False
        return cls(free, resolution, robot_radius, walls)

    @property
    def shape(self) -> tuple[int, int]:
        return self.navigable.shape

    # ---- coordinates -------------------------------------------------------------------------

    def world_to_cell(self, x: float, y: float) -> tuple[int, int]:
        """(iy, ix) of the cell containing (x, y); may lie outside the grid."""
        return math.floor(y / self.resolution), math.floor(x / self.resolution)

    def cell_to_world(self, iy: int, ix: int) -> tuple[float, float]:
        return (ix + 0.5) * self.resolution, (iy + 0.5) * self.resolution

    def is_navigable(self, x: float, y: float) -> bool:
        return self._cell_navigable(*self.world_to_cell(x, y))

    def _cell_navigable(self, iy: int, ix: int) -> bool:
        h, w = self.shape
        return 0 <= iy < h and 0 <= ix < w and bool(self.navigable[iy, ix])

    @cached_property
    def _nearest_index(self) -> np.ndarray:
        if not self.navigable.any():
            raise ValueError("grid has no navigable cell")
        return ndimage.distance_transform_edt(~self.navigable, return_distances=False, return_indices=True)

    def _nearest_cell(self, x: float, y: float) -> tuple[int, int]:
        """The cell of (x, y) if navigable, else the nearest navigable cell."""
        h, w = self.shape
        iy, ix = self.world_to_cell(x, y)
        iy, ix = min(max(iy, 0), h - 1), min(max(ix, 0), w - 1)
        if self.navigable[iy, ix]:
            return iy, ix
        near = self._nearest_index[:, iy, ix]
        return int(near[0]), int(near[1])

    def nearest_navigable(self, x: float, y: float) -> tuple[float, float]:
        """(x, y) itself if navigable, else the centre of the nearest navigable cell."""
        if self.is_navigable(x, y):
            return x, y
        return self.cell_to_world(*self._nearest_cell(x, y))

    # ---- geodesics ---------------------------------------------------------------------------

    def _build_graph(self) -> csr_matrix:
        """Undirected 8-connected graph over all cells (blocked cells are isolated nodes)."""
        nav = self.navigable
        h, w = nav.shape
        idx = np.arange(h * w).reshape(h, w)
        block = nav[:-1, :-1] & nav[1:, 1:] & nav[1:, :-1] & nav[:-1, 1:]  # 2x2 all navigable: both diagonals ok
        edges = [
            (nav[:, :-1] & nav[:, 1:], idx[:, :-1], idx[:, 1:], 1.0),
            (nav[:-1, :] & nav[1:, :], idx[:-1, :], idx[1:, :], 1.0),
            (block, idx[:-1, :-1], idx[1:, 1:], math.sqrt(2)),
            (block, idx[:-1, 1:], idx[1:, :-1], math.sqrt(2)),
        ]
        src = np.concatenate([a[m] for m, a, _, _ in edges])
        dst = np.concatenate([b[m] for m, _, b, _ in edges])
        cost = np.concatenate([np.full(int(m.sum()), c * self.resolution) for m, _, _, c in edges])
        return csr_matrix((cost, (src, dst)), shape=(h * w, h * w))

    def distance_field(self, target_mask: np.ndarray) -> np.ndarray:
        """Geodesic metres from every cell to the nearest navigable target cell (inf if unreachable)."""
        targets = np.flatnonzero(np.asarray(target_mask, dtype=bool) & self.navigable)
        if targets.size == 0:
            return np.full(self.shape, np.inf, dtype=np.float32)
        dist = dijkstra(self._graph, directed=False, indices=targets, min_only=True)
        return dist.reshape(self.shape).astype(np.float32)

    def geodesic_distance(self, x: float, y: float, field: np.ndarray) -> float:
        """Field value at (x, y)'s cell, or at the nearest navigable cell if (x, y) is blocked."""
        return float(field[self._nearest_cell(x, y)])

    def shortest_path(self, x: float, y: float, field: np.ndarray) -> list[tuple[float, float]]:
        """Cell-centre waypoints from (x, y)'s (nearest navigable) cell down ``field`` to a target.

        Each step takes the neighbour minimising field + edge cost, i.e. a Dijkstra predecessor,
        so the polyline length equals the field value at the start cell.
        """
        iy, ix = self._nearest_cell(x, y)
        if not np.isfinite(field[iy, ix]):
            raise ValueError(f"no path from ({x:.2f}, {y:.2f}): target unreachable")
        nav, (h, w) = self.navigable, self.shape
        path = [self.cell_to_world(iy, ix)]
        while field[iy, ix] > 0:
            best = (math.inf, iy, ix)
            for dy, dx, cost in _STEPS:
                ny, nx = iy + dy, ix + dx
                if not (0 <= ny < h and 0 <= nx < w and nav[ny, nx]):
                    continue
                if dy and dx and not (nav[iy, nx] and nav[ny, ix]):
                    continue
                best = min(best, (float(field[ny, nx]) + cost * self.resolution, ny, nx))
            _, iy, ix = best
            path.append(self.cell_to_world(iy, ix))
        return path

    # ---- any-angle geodesic ------------------------------------------------------------------

    def any_angle_distance(self, x: float, y: float, target_mask: np.ndarray, field: np.ndarray | None = None) -> float:
        """Any-angle geodesic metres from (x, y) to the nearest point of ``target_mask``'s cells.

        SPL's ``l`` (DESIGN.md section 4): the length of ``any_angle_path``, the exact shortest
        path in the union of the navigable 5 cm squares (the inflated grid), as Habitat's navmesh
        geodesic is exact on its mesh. Method: an exact visibility graph. A shortest path in a
        polygonal domain bends only at reflex corners (grid corners with 3 of 4 squares
        navigable), so the nodes are those corners (edges between mutually visible, tangent
        pairs, built once per grid) plus the start; the last leg goes straight from a node to
        the nearest point of a target square it sees, and the path ends there, as soon as it
        is in the region. Pairs are tried in order of a lower bound (graph distance + straight
        distance), so the first visible pair is the optimum.

        Line of sight is exact, not sampled: a segment is tested at one point between each pair
        of consecutive grid-line crossings (the crossing itself where it passes a grid corner),
        so it never enters a blocked square. It may run along a blocked square's edge or touch
        its corner (the limit of paths just inside), but not squeeze between two diagonal
        blocked squares (the Dijkstra's no-corner-cutting rule).

        Guarantees: >= the straight-line distance to the nearest target square; <= the Dijkstra
        value of the start cell plus the start's offset from that cell's centre (<= res/sqrt(2)),
        so <= the Dijkstra value from a cell centre. Error within that domain: none beyond float
        rounding on hand-made cases with known answers (``tests/test_geodesic.py``: open-room
        diagonal, L-corridor corner and inflated chamfer, door; < 1e-6 m), and equal to an
        exhaustive visibility search (no tangent pruning) on 22 random smoke-v0 queries. String
        pulling of the Dijkstra path (tried first) was up to 0.14 m (2 %) long there, mean +0.5 %.
        Against a continuous robot the domain is up to half a cell generous (the centre may be
        anywhere in a navigable square): round an inflated wall corner l is ~4 cm shorter than
        tangents-and-arc round a 0.18 m disc. That is the env's own motion model, so the bound
        "a successful path is never shorter than l" holds up to the oracle's half-cell collision
        sampling.

        ``field`` (the Dijkstra field of ``target_mask``) is only used to tell unreachable
        targets, computed if not given. Raises ValueError if the target is unreachable.
        """
        path = self.any_angle_path(x, y, target_mask, field)
        return float(np.hypot(*np.diff(np.asarray(path), axis=0).T).sum()) if len(path) > 1 else 0.0

    def any_angle_path(
        self, x: float, y: float, target_mask: np.ndarray, field: np.ndarray | None = None
    ) -> list[tuple[float, float]]:
        """Waypoints (world metres) of the path of ``any_angle_distance``: the start, the reflex
        corners it bends at, and a point on the boundary of a target cell (just the start if it is
        already inside)."""
        target = np.asarray(target_mask, dtype=bool) & self.navigable
        res = self.resolution
        sy, sx = self._nearest_cell(x, y)
        start = np.array([x, y]) / res if self.is_navigable(x, y) else np.array([sx + 0.5, sy + 0.5])
        if target[sy, sx]:
            return [(float(start[0] * res), float(start[1] * res))]
        if field is None:
            field = self.distance_field(target)
        bound = float(field[sy, sx]) / res + 1.0  # Dijkstra from the cell centre + offset: an upper bound
        if not math.isfinite(bound):
            raise ValueError(f"no path from ({x:.2f}, {y:.2f}): target unreachable")
        corners, graph = self._corner_graph
        nodes = np.vstack([start, corners])
        # graph distance from the start to every corner
        d = corners - start
        seen = np.flatnonzero((np.hypot(*d.T) < bound) & self._tangent(np.arange(len(corners)), -d))
        seen = seen[self._clear(start, corners[seen])] if seen.size else seen
        n = len(nodes)
        first = csr_matrix(
            (np.hypot(*d[seen].T) + 1e-300, (np.zeros(seen.size, dtype=np.int64), seen + 1)), shape=(n, n)
        )
        rest = csr_matrix((graph.data, graph.indices + 1, np.concatenate([[0], graph.indptr])), shape=(n, n))
        dist, parent = dijkstra(first + rest, directed=True, indices=0, return_predecessors=True, limit=bound)
        # last leg: (node, target cell) pairs in order of their lower bound; the first visible one wins
        reach = np.flatnonzero(np.isfinite(dist))
        inner = ndimage.binary_erosion(target, border_value=0)  # a nearest point lies on the rim
        iy, ix = np.nonzero(target & ~inner)
        near = np.stack([np.clip(nodes[reach, :1], ix, ix + 1), np.clip(nodes[reach, 1:], iy, iy + 1)], axis=-1)
        total = dist[reach, None] + np.hypot(*np.moveaxis(near - nodes[reach][:, None], -1, 0))
        rows, cols = np.nonzero(total < bound)
        order = np.argsort(total[rows, cols], kind="stable")
        lo, chunk = 0, 128
        while lo < order.size:
            sel = order[lo : lo + chunk]
            lo, chunk = lo + chunk, chunk * 2
            r, c = rows[sel], cols[sel]
            node = reach[r]
            ok = np.ones(sel.size, dtype=bool)
            ok[node > 0] = self._tangent(node[node > 0] - 1, near[r, c][node > 0] - nodes[node[node > 0]])
            ok[ok] = self._clear(nodes[node[ok]], near[r[ok], c[ok]])
            if ok.any():
                k = int(np.argmax(ok))
                chain, j = [near[r[k], c[k]]], int(node[k])
                while j >= 0:
                    chain.append(nodes[j])
                    j = int(parent[j]) if j else -1
                return [(float(u * res), float(v * res)) for u, v in chain[::-1]]
        raise AssertionError("no visible target point within the Dijkstra bound")  # cannot happen: the bound is a path

    # cell units below: cell (iy, ix) is the closed square [ix, ix + 1] x [iy, iy + 1]

    @cached_property
    def _nav_padded(self) -> np.ndarray:
        return np.pad(self.navigable, 1)

    @staticmethod
    def _segment_params(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Per segment a[k] -> b[k]: sorted parameters of its ends and grid-line crossings (inf pads rows)."""
        d = b - a
        ts = [np.zeros((len(b), 1)), np.ones((len(b), 1))]
        for axis in (0, 1):
            lo = np.floor(np.minimum(a[:, axis], b[:, axis])) + 1
            n = np.maximum(np.ceil(np.maximum(a[:, axis], b[:, axis])) - lo, 0).astype(np.int64)
            k = int(n.max()) if len(n) else 0
            if k == 0:
                continue
            lines = lo[:, None] + np.arange(k)[None, :]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (lines - a[:, axis : axis + 1]) / d[:, axis : axis + 1]
            ts.append(np.where(np.arange(k)[None, :] < n[:, None], t, np.inf))
        return np.sort(np.concatenate(ts, axis=1), axis=1)

    @staticmethod
    def _squares(u: np.ndarray, v: np.ndarray, padded: np.ndarray):
        """``padded`` at the (1, 2 or 4) closed squares containing each point, as 4 arrays, and
        whether the point is a grid corner. Points must lie within the grid's closed extent."""
        eps = 1e-7
        ru, rv = np.round(u), np.round(v)
        on_x, on_y = np.abs(u - ru) < eps, np.abs(v - rv) < eps
        fu, fv = np.floor(u), np.floor(v)
        c0 = np.where(on_x, ru - 1, fu).astype(np.int64) + 1
        c1 = np.where(on_x, ru, fu).astype(np.int64) + 1
        r0 = np.where(on_y, rv - 1, fv).astype(np.int64) + 1
        r1 = np.where(on_y, rv, fv).astype(np.int64) + 1
        return (padded[r0, c0], padded[r0, c1], padded[r1, c0], padded[r1, c1]), on_x & on_y

    def _clear(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Per segment a[k] -> b[k] (a may be one point): True if it stays in the navigable squares."""
        b = np.atleast_2d(b)
        a = np.broadcast_to(a, b.shape)
        if len(b) == 0:
            return np.zeros(0, dtype=bool)
        out = self._not_surely_blocked(a, b)  # cheap pre-test: a sample deep inside a blocked square
        if not out.any():
            return out
        a, b = a[out], b[out]
        out[out] = self._clear_exact(a, b)
        return out

    def _not_surely_blocked(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """False for segments with a sample (about one per cell) strictly inside a blocked square."""
        d = b - a
        m = max(1, int(np.ceil(np.hypot(*d.T).max())))
        t = (np.arange(m) + 0.5) / m
        u, v = a[:, :1] + t[None, :] * d[:, :1], a[:, 1:] + t[None, :] * d[:, 1:]
        fu, fv = np.floor(u), np.floor(v)
        eps = 1e-6
        deep = (u - fu > eps) & (u - fu < 1 - eps) & (v - fv > eps) & (v - fv < 1 - eps)
        blocked = ~self._nav_padded[fv.astype(np.int64) + 1, fu.astype(np.int64) + 1]
        return ~(blocked & deep).any(axis=1)

    def _clear_exact(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        t = self._segment_params(a, b)
        t = (t[:, :-1] + t[:, 1:]) / 2  # one point per piece between crossings: a square's
        valid = np.isfinite(t)  # interior, an edge (the segment runs along it) or a corner it passes
        t = np.where(valid, t, 0.0)
        d = b - a
        u, v = a[:, :1] + t * d[:, :1], a[:, 1:] + t * d[:, 1:]
        (n00, n01, n10, n11), corner = self._squares(u, v, self._nav_padded)
        count = n00.astype(np.int8) + n01 + n10 + n11
        diagonal = (n00 == n11) & (n01 == n10) & (n00 != n01)
        ok = np.where(corner, (count >= 3) | ((count == 2) & ~diagonal), n00 | n01 | n10 | n11)
        return (ok | ~valid).all(axis=1)

    @cached_property
    def _corner_graph(self) -> tuple[np.ndarray, csr_matrix]:
        """Reflex corners (cell units) and the visibility graph between them (tangent, clear pairs)."""
        p = self._nav_padded  # corner (u, v) touches squares p[v : v + 2, u : u + 2]
        quad = np.stack([p[:-1, :-1], p[:-1, 1:], p[1:, :-1], p[1:, 1:]])  # (u-1,v-1) (u,v-1) (u-1,v) (u,v)
        v, u = np.nonzero(quad.sum(axis=0) == 3)
        corners = np.stack([u, v], axis=1).astype(float)
        blocked = np.argmin(quad[:, v, u], axis=0)  # which square is blocked
        self._blocked_sign = np.stack([np.where(blocked % 2, 1, -1), np.where(blocked // 2, 1, -1)], axis=1)
        n = len(corners)
        i, j = np.triu_indices(n, k=1)
        d = corners[j] - corners[i]
        keep = self._tangent(i, d) & self._tangent(j, -d)
        i, j = i[keep], j[keep]
        ok = np.zeros(i.size, dtype=bool)
        for lo in range(0, i.size, 2048):
            ok[lo : lo + 2048] = self._clear(corners[i[lo : lo + 2048]], corners[j[lo : lo + 2048]])
        i, j = i[ok], j[ok]
        length = np.hypot(*(corners[j] - corners[i]).T)
        graph = csr_matrix(
            (np.concatenate([length, length]), (np.concatenate([i, j]), np.concatenate([j, i]))), shape=(n, n)
        )
        return corners, graph

    def _tangent(self, k: np.ndarray | int, d: np.ndarray) -> np.ndarray:
        """Per corner k and direction d leaving it: True unless d points into the blocked square's
        quadrant or the opposite one (such a segment never lies on a shortest path bending there)."""
        if not hasattr(self, "_blocked_sign"):
            self._corner_graph  # noqa: B018  (sets the signs)
        sign = self._blocked_sign[k]
        d = np.atleast_2d(d)
        return d[:, 0] * d[:, 1] * sign[..., 0] * sign[..., 1] <= 0

    def goal_region(self, footprints: list[Rect], success_distance: float = 1.0) -> np.ndarray:
        """Navigable cells within ``success_distance`` of a footprint rectangle, seeing it past walls.

        A cell counts when its centre is within the distance of the rectangle and the straight
        segment to the rectangle's nearest point crosses no wall cell: a target behind a thin
        wall is not "reached" from the next room.
        """
        h, w = self.shape
        xs = (np.arange(w) + 0.5) * self.resolution
        ys = (np.arange(h) + 0.5) * self.resolution
        region = np.zeros(self.shape, dtype=bool)
        for x0, y0, x1, y1 in footprints:
            dx = np.maximum(np.maximum(x0 - xs, xs - x1), 0.0)
            dy = np.maximum(np.maximum(y0 - ys, ys - y1), 0.0)
            near = (dy[:, None] ** 2 + dx[None, :] ** 2 <= success_distance**2) & self.navigable
            iy, ix = np.nonzero(near)
            visible = self._sees(xs[ix], ys[iy], np.clip(xs[ix], x0, x1), np.clip(ys[iy], y0, y1))
            region[iy[visible], ix[visible]] = True
        return region

    def _sees(self, ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
        """Per segment (a -> b): True if no sample every half cell falls on a wall cell."""
        if ax.size == 0 or not self.walls.any():
            return np.ones(ax.shape, dtype=bool)
        length = np.hypot(bx - ax, by - ay).max()
        t = np.linspace(0.0, 1.0, max(2, int(math.ceil(2 * length / self.resolution)) + 1))
        px = ax[:, None] + (bx - ax)[:, None] * t[None, :]
        py = ay[:, None] + (by - ay)[:, None] * t[None, :]
        h, w = self.shape
        cx = np.clip(np.floor(px / self.resolution).astype(int), 0, w - 1)
        cy = np.clip(np.floor(py / self.resolution).astype(int), 0, h - 1)
        return ~self.walls[cy, cx].any(axis=1)

    # ---- connectivity ------------------------------------------------------------------------

    @cached_property
    def component_labels(self) -> np.ndarray:
        """Component id per cell under the same 8-connectivity as the geodesics; -1 where blocked."""
        _, labels = connected_components(self._graph, directed=False)
        labels = labels.reshape(self.shape)
        return np.where(self.navigable, labels, -1)

    def largest_component(self) -> np.ndarray:
        labels = self.component_labels[self.navigable]
        if labels.size == 0:
            return np.zeros(self.shape, dtype=bool)
        return self.component_labels == np.bincount(labels).argmax()

    def reachable_from(self, mask: np.ndarray) -> np.ndarray:
        """Cells connected to any navigable cell of ``mask``."""
        seeds = np.unique(self.component_labels[np.asarray(mask, dtype=bool) & self.navigable])
        return np.isin(self.component_labels, seeds) & self.navigable

    def unreachable_footprints(
        self, footprints: list[Rect], within: np.ndarray | None = None, success_distance: float = 1.0
    ) -> list[int]:
        """Indices of footprints with no cell of ``within`` (default: the largest component) in reach.

        A scene generator rejects or repairs a home when this is non-empty for its carriers.
        """
        within = self.largest_component() if within is None else within
        return [i for i, fp in enumerate(footprints) if not (self.goal_region([fp], success_distance) & within).any()]

    # ---- motion ------------------------------------------------------------------------------

    def move(self, pose: Pose2D, distance: float) -> tuple[Pose2D, bool]:
        """Move along ``pose.yaw`` in steps <= res/2, stopping at the last navigable sample.

        A step between samples in diagonal cells whose two side cells are both blocked squeezes
        through the zero-width gap where two obstacles meet at a corner; it stops the move too.
        Returns the new pose and whether the robot stopped short (collided).
        """
        n = math.ceil(abs(distance) / (self.resolution / 2))
        if n == 0:
            return pose, False
        sx, sy = distance / n * math.cos(pose.yaw), distance / n * math.sin(pose.yaw)
        k = free_steps(float(pose.x), float(pose.y), sx, sy, n, self.navigable, self.resolution)
        return Pose2D(pose.x + k * sx, pose.y + k * sy, pose.yaw), k < n
