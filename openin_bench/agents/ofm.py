"""``ofm``: an OpenFMNav-like baseline (Kuang et al. 2024) adapted to the simulated perception.

OpenFMNav prompts an LLM to turn the instruction into object categories, runs open-set
detection (Grounding-DINO + SAM) on every frame, writes each detection whose confidence
exceeds a threshold into a semantic grid with one channel per label, goes to the largest
mapped component of the target label, and otherwise lets the LLM score the largest nearby
frontiers described by the objects around them. Here the detector is the benchmark's simulated
one (``perception.detector``) and the LLM the configured ``LanguageModel`` (offline by
default). Citations are to github.com/yxKryptonite/OpenFMNav (files and functions at HEAD).

- **Instruction**: ``parse_instruction(text)`` -> target categories (a demand gives several,
  any of them counts). Text only: an image-only goal has no text, so the agent only explores.
  OpenFMNav works at category level; for an instance goal naming a colour ("the red book") a
  mapped cluster counts as the target only if most of the captions of the detections that
  mapped it name that colour (the captioner is the only colour evidence it has; a majority,
  so one confused caption cannot make a distractor the target for good). The named carrier
  ("on the sofa") is ignored, as OpenFMNav's category-level search does.
- **Semantic map**: an agent-side ``OccupancyMap`` plus, per detection label, a sparse channel
  (its cells in the order first hit, their hit counts, the detections that hit them) at the map's 5 cm cells (OpenFMNav:
  ``arguments.py`` ``--map_resolution 5``). A detection enters only if its confidence >=
  ``threshold`` (tau: 0.4, 0.55 official = OpenFMNav's ``--text_threshold`` default in
  ``arguments.py``, passed to ``GSAM`` in ``agents/sem_exp.py`` and applied to the phrase
  logits in ``Grounded_SAM/grounded_sam_demo.py: get_grounding_output``; 0.7): its mask's
  depth pixels are back-projected (``pointcloud.backproject``'s arithmetic, compiled in
  ``nav.fusion_kernels.labelled_cells``) into its label's channel.
  Memory is kept across the goals of an episode, cleared at episode reset.
- **Goal**: the target's mapped cells are clustered 8-connected (after closing 2-cell gaps: our
  back-projection is strided, OpenFMNav's projected point cloud is dense) and the LARGEST
  cluster (most cells; ties: lowest cell index) whose caption colours agree is the goal, as
  ``main.py: find_big_connect`` (largest ``skimage.measure.label(connectivity=2)`` region of
  the target channel) does; its count-weighted centroid is the goal point. The robot drives
  there with ``PathFollower`` to within ``GOAL_RADIUS_M`` and stops; a goal it cannot reach is
  dropped and the next largest cluster tried.
- **Exploration**: a 360 deg look-around at each goal's start, then frontiers as
  ``main.py: remove_small_points`` selects them: clusters of more than 4 cells
  (``find_frontiers(min_size=5)``) whose geodesic distance from the robot lies within
  ``FRONTIER_MIN_M``-``FRONTIER_MAX_M`` (0.5-5 m: ``dist > 50 and dist < 500`` cm of the FMM
  distance; here the 8-connected geodesic over the optimistic navigable map, to the frontier's
  approach point), ranked by size plus ``NEAR_BONUS_CELLS`` (8) if nearer than
  ``NEAR_BONUS_M`` (3 m), the top ``TOP_FRONTIERS`` (4) kept. Each is described by the labels
  mapped in the ``AREA_HALF_M`` (+-3 m) box around its centroid (``main.py:
  get_frontier_boundaries`` with ``local_w / boundary_coeff`` = 480 / 4 cells of 5 cm) and the
  LLM scores all of them in one question (``LanguageModel.score_frontiers``; ``main.py`` builds
  one query with a "Description i" per frontier, ``agents/llm.py: LLM.choose_frontier``, prompt
  ``vl_prompt/prompt/scoring.py``): the target in the area scores 1, an empty area a neutral
  ~0.5 ("This area contains nothing." -> "a score of 0.4 to 0.6"). The highest score wins, the
  first in rank order on ties (``vl_prompt/p_manager.py: extract_scores``, ``scores.index(max)``).
  The question is asked again every ``REASK_EVERY`` (25) steps (``arguments.py``
  ``--num_local_steps 25``: ``main.py`` re-plans at ``l_step == num_local_steps - 1``) and,
  where OpenFMNav would idle until then, as soon as the chosen frontier is reached, found
  unreachable or gone. Deviation: with no frontier in the 0.5-5 m band OpenFMNav samples a
  random map point; here the band is dropped for that choice (top 4 of all reachable
  frontiers). No frontier left at all: stop.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
from scipy import ndimage

from ..llm.appearance import color_words
from ..nav.follower import MOVING, REACHED, PathFollower
from ..nav.frontiers import Frontier, approach_point, find_frontiers, reachable_area
from ..nav.mapping import OccupancyMap
from ..nav.pathdist import distances_at
from ..nav.fusion_kernels import labelled_cells
from ..nav.pointcloud import as_pose
from ..vocab import STOP, TURN_LEFT
from .base import EpisodeStart
from .ofm_kernels import add_cells, close_square

GOAL_RADIUS_M = 0.8  # stop this close to the goal point (the success region reaches 1.0 m)
GOAL_RADIUS_RETRY_M = 0.95  # a second try when no navigable cell lies within GOAL_RADIUS_M
SEMANTIC_RANGE_M = 6.0  # detections' pixels farther than this are not mapped
SEMANTIC_STRIDE = 2  # every 2nd pixel; the occupancy map is built at this stride and range too
SPIN_TURNS = 12  # 12 x 30 deg: one full look-around at each goal's start
FRONTIER_MIN_CELLS = 5  # main.py remove_small_points: props.area > threshold_point (4)
FRONTIER_MIN_M, FRONTIER_MAX_M = 0.5, 5.0  # remove_small_points: dist > 50 and dist < 500 (cm)
NEAR_BONUS_M, NEAR_BONUS_CELLS = 3.0, 8  # remove_small_points: cost = area + (8 if dist < 300 cm)
TOP_FRONTIERS = 4  # remove_small_points: the loop breaks at i == 3
AREA_HALF_M = 3.0  # get_frontier_boundaries: a (local_w / boundary_coeff) = 120-cell (6 m) box
REASK_EVERY = 25  # arguments.py --num_local_steps: the global policy (and LLM) every 25 steps
FRONTIER_CHECK_EVERY = 8  # steps between checks that the chosen frontier still exists
VISITED_M = 0.5  # a frontier whose approach point lies this close to a visited one is skipped


_FOUR = ndimage.generate_binary_structure(2, 1)


def _room(buffers: tuple[np.ndarray, ...], used: int, need: int) -> tuple[np.ndarray, ...]:
    """``buffers`` (int64, equal lengths, the first ``used`` entries kept) with room for ``need``: doubled when full."""
    if need <= len(buffers[0]):
        return buffers
    size = max(need, 2 * len(buffers[0]))
    return tuple(np.concatenate([b[:used], np.empty(size - used, np.int64)]) for b in buffers)


class _Channel:
    """One label's mapped cells: their flat indices in the order they were first hit (``cells``) and hit
    counts (``counts``: the detection pixels that fell in each), and per detection (its id: its index in
    ``colors``, its caption's colour or None) the positions of the cells it hit. Kept in buffers that
    double when full, with the cells ascending beside them (the index ``add`` looks cells up in)."""

    __slots__ = ("n", "_cells", "_counts", "_ascending", "_position", "_hits", "_hit", "_hit_by", "colors")

    def __init__(self) -> None:
        self.n = 0  # cells
        self._cells, self._counts, self._ascending, self._position = (np.empty(0, np.int64) for _ in range(4))
        self._hits = 0  # (detection, cell) pairs
        self._hit, self._hit_by = np.empty(0, np.int64), np.empty(0, np.int64)  # cell positions, detection ids
        self.colors: list[str | None] = []

    @property
    def cells(self) -> np.ndarray:
        return self._cells[: self.n]

    @property
    def counts(self) -> np.ndarray:
        return self._counts[: self.n]

    def add(self, cells: np.ndarray, hits: np.ndarray, color: str | None) -> None:
        """One detection hitting the distinct ascending flat ``cells`` ``hits`` times each."""
        cells, hits = np.asarray(cells, np.int64), np.asarray(hits, np.int64)
        k = len(cells)
        buffers = (self._cells, self._counts, self._ascending, self._position)
        self._cells, self._counts, self._ascending, self._position = _room(buffers, self.n, self.n + k)
        self.n, position = add_cells(self._ascending, self._position, self._cells, self._counts, self.n, cells, hits)
        self._hit, self._hit_by = _room((self._hit, self._hit_by), self._hits, self._hits + k)
        self._hit[self._hits : self._hits + k] = position
        self._hit_by[self._hits : self._hits + k] = len(self.colors)
        self._hits += k
        self.colors.append(color)

    def detections_hitting(self, inside: np.ndarray) -> np.ndarray:
        """Ids (ascending) of the detections that hit a cell whose position is True in ``inside``."""
        ids = self._hit_by[: self._hits][inside[self._hit[: self._hits]]]  # ascending: pairs are kept by detection
        return ids[np.flatnonzero(np.diff(ids, prepend=-1))]


def majority_color_is(votes: Counter, color: str) -> bool:
    """Whether ``color`` is the most frequent caption colour among ``votes`` (ties kept)."""
    return votes.get(color, 0) > 0 and votes[color] >= max(votes.values())


def geodesic_at(
    passable: np.ndarray, start: tuple[int, int], cells: np.ndarray, max_cells: float, scale: float, bound: float
) -> np.ndarray:
    """8-connected geodesic distance in cells from ``start`` over ``passable`` to each (iy, ix) of ``cells``:
    inf beyond ``max_cells``, where unreachable, or where ``distance * scale >= bound``; searched in the
    window ``max_cells`` can reach (``pathdist.distances_at``)."""
    h, w = passable.shape
    r = int(math.ceil(max_cells)) + 1
    y0, x0 = max(start[0] - r, 0), max(start[1] - r, 0)
    y1, x1 = min(start[0] + r + 1, h), min(start[1] + r + 1, w)
    win = passable[y0:y1, x0:x1].copy()
    sy, sx = start[0] - y0, start[1] - x0
    win[sy, sx] = True
    return distances_at(win, (sy, sx), np.asarray(cells) - [y0, x0], scale, bound, limit=float(max_cells))


class OFMAgent:
    """OpenFMNav-like: thresholded semantic grid, largest target component as goal, LLM-scored frontiers."""

    name = "ofm"
    privileged = False
    uses_survey = False

    def __init__(self, threshold: float = 0.55, llm=None):
        if not 0.0 <= float(threshold) <= 1.0:
            raise ValueError(f"threshold must lie in [0, 1], got {threshold}")
        self.threshold = float(threshold)
        self._llm = llm
        self._parsed: dict[str, tuple[tuple[str, ...], str | None]] = {}
        self.llm_questions = 0  # score_frontiers calls (one per target category per re-ask)

    @property
    def llm(self):
        if self._llm is None:
            from ..llm import make_language_model

            self._llm = make_language_model(None)
        return self._llm

    # ---------------------------------------------------------------- protocol

    def reset(self, start: EpisodeStart) -> None:
        self.camera = start.camera
        self.occ: OccupancyMap | None = None
        self.follower: PathFollower | None = None
        self.semantic: dict[str, _Channel] = {}
        self._clusters: tuple[tuple, list[tuple[float, float]]] | None = None  # goal_clusters' last (key, answer)
        self.steps = 0
        self.goal_index = -1

    def act(self, observation: dict) -> int:
        pose = as_pose(observation["pose"])
        if self.occ is None:
            self.occ = OccupancyMap(self.camera, pose, stride=SEMANTIC_STRIDE, max_range=SEMANTIC_RANGE_M)
            self.follower = PathFollower(self.occ)
        self.steps += 1
        self.occ.update(observation["depth"], pose)
        self.integrate(observation, pose)
        if int(observation["goal_index"]) != self.goal_index:
            self._begin_goal(int(observation["goal_index"]), observation["instruction"])
        if self._spin_left > 0:
            self._spin_left -= 1
            return TURN_LEFT
        return self._navigate(pose)

    def state_picture(self, observation: dict) -> np.ndarray | None:
        """The semantic grid, goal and frontier after acting on ``observation`` (``agents.pictures``)."""
        from .pictures import draw_ofm

        return draw_ofm(self, observation) if getattr(self, "goal_index", -1) >= 0 else None

    # ---------------------------------------------------------------- semantic map

    def integrate(self, observation: dict, pose) -> int:
        """Write this frame's detections with confidence >= threshold into their label's channel (the cells of
        their every ``SEMANTIC_STRIDE``-th pixel within ``SEMANTIC_RANGE_M``); returns how many detections
        entered."""
        occ, pose = self.occ, as_pose(pose)
        labels_img, depth, detections = observation["detection_labels"], observation["depth"], observation["detections"]
        accepted = [k for k, det in enumerate(detections) if float(det["confidence"]) >= self.threshold]
        if not accepted:
            return 0
        if depth.shape != (self.camera.height, self.camera.width):
            raise ValueError(
                f"depth shape {depth.shape} does not match the camera ({self.camera.height}, {self.camera.width})"
            )
        slot_of_label = np.full(len(detections), -1, np.int64)
        slot_of_label[accepted] = np.arange(len(accepted))
        bounds, cells, hits = labelled_cells(
            labels_img, slot_of_label, len(accepted), occ.shape, np.ascontiguousarray(depth), SEMANTIC_STRIDE,
            np.float32(SEMANTIC_RANGE_M), occ.geometry(pose),
        )  # fmt: skip
        entered = 0
        for slot, k in enumerate(accepted):
            a, b = bounds[slot], bounds[slot + 1]
            if a == b:  # no pixel in range, or none inside the map
                continue
            det = detections[k]
            colors = color_words(str(det["caption"]))
            self.semantic.setdefault(str(det["label"]), _Channel()).add(
                cells[a:b], hits[a:b], colors[0] if colors else None
            )
            entered += 1
        return entered

    def channel(self, label: str) -> np.ndarray:
        """Dense bool grid (the map's shape) of the cells mapped for ``label``."""
        grid = np.zeros(self.occ.shape, dtype=bool)
        ch = self.semantic.get(label)
        if ch is not None:
            grid.flat[ch.cells] = True
        return grid

    def mapped_cells(self) -> int:
        """Cells mapped over all labels (a cell counted once per label)."""
        return sum(len(ch.cells) for ch in self.semantic.values())

    # ---------------------------------------------------------------- goals

    def _begin_goal(self, index: int, instruction: str) -> None:
        self.goal_index = index
        self.targets, self.color = self._parse(instruction)
        self._spin_left = SPIN_TURNS
        self._goal_point: tuple[float, float] | None = None
        self._goal_radius = GOAL_RADIUS_M
        self._failed_goals: list[tuple[float, float]] = []
        self._frontier_point: tuple[float, float] | None = None
        self._frontier_since = 0
        self._asked_at: int | None = None
        self._visited: list[tuple[float, float]] = []

    def _parse(self, instruction: str) -> tuple[tuple[str, ...], str | None]:
        text = (instruction or "").strip()
        if not text:
            return (), None  # image-only goal: OpenFMNav takes text only
        if text not in self._parsed:
            parsed = self.llm.parse_instruction(text)
            color = parsed.color if parsed.kind == "instance" else None
            self._parsed[text] = (tuple(parsed.categories), color)
        return self._parsed[text]

    def goal_clusters(self) -> list[tuple[float, float]]:
        """World centroids of the target's mapped clusters, largest first (ties: lowest cell
        index); for a colour goal only the clusters whose captions' majority colour it is. Kept until a
        target's channel gains a detection (or the targets change)."""
        channels = [self.semantic[label] for label in self.targets if label in self.semantic]
        key = (self.targets, self.color, tuple(len(ch.colors) for ch in channels))
        if self._clusters is None or self._clusters[0] != key:
            self._clusters = key, self._clusters_of(channels)
        return list(self._clusters[1])

    def _clusters_of(self, channels: list[_Channel]) -> list[tuple[float, float]]:
        """``goal_clusters`` worked out from the targets' ``channels`` (a label named twice, twice)."""
        occ = self.occ
        if not any(len(ch.cells) for ch in channels):
            return []
        cells = np.concatenate([ch.cells for ch in channels])  # target by target, each in its insertion order
        weight = np.concatenate([ch.counts for ch in channels]).astype(float)
        starts = np.cumsum([0] + [len(ch.cells) for ch in channels])
        iy, ix = np.divmod(cells, occ.shape[1])
        y0, x0 = iy.min() - 2, ix.min() - 2
        box = np.zeros((iy.max() - y0 + 3, ix.max() - x0 + 3), dtype=bool)
        box[iy - y0, ix - x0] = True
        labels, n = ndimage.label(close_square(box, 2) | box, structure=np.ones((3, 3)))
        which = labels[iy - y0, ix - x0]
        clusters = []
        for j in range(1, n + 1):
            sel = np.flatnonzero(which == j)
            if sel.size == 0:
                continue
            if self.color is not None and not majority_color_is(self._cluster_votes(channels, starts, sel), self.color):
                continue
            w = weight[sel]
            x, y = occ.cell_to_world((iy[sel] * w).sum() / w.sum(), (ix[sel] * w).sum() / w.sum())
            clusters.append(((-len(sel), int(cells[sel].min())), (float(x), float(y))))
        return [p for _, p in sorted(clusters)]

    def _cluster_votes(self, channels: list[_Channel], starts: np.ndarray, sel: np.ndarray) -> Counter:
        """Caption colours of the distinct detections that mapped the cells ``sel`` of ``goal_clusters``'
        concatenation of ``channels`` (channel i's cells at ``starts[i]:starts[i + 1]``)."""
        inside = {}  # per distinct channel (a label named twice is one channel), its cells in the cluster
        for ch, a, b in zip(channels, starts[:-1], starts[1:]):
            mask = inside.setdefault(id(ch), (ch, np.zeros(len(ch.cells), bool)))[1]
            mask[sel[(sel >= a) & (sel < b)] - a] = True
        votes: Counter = Counter()
        for ch, mask in inside.values():
            votes.update(ch.colors[d] for d in ch.detections_hitting(mask).tolist() if ch.colors[d] is not None)
        return votes

    def _pick_goal(self) -> tuple[float, float] | None:
        for p in self.goal_clusters():
            if all(math.hypot(p[0] - q[0], p[1] - q[1]) > VISITED_M for q in self._failed_goals):
                return p
        return None

    # ---------------------------------------------------------------- acting

    def _navigate(self, pose) -> int:
        for _ in range(8):  # a few re-choices per step when a target turns out unreachable
            goal = self._pick_goal() if self.targets else None
            if goal is not None:
                if goal != self._goal_point:
                    self._goal_point, self._goal_radius = goal, GOAL_RADIUS_M
                step = self.follower.step(pose, goal, self._goal_radius)
                if step.status == REACHED:
                    return STOP
                if step.status == MOVING:
                    return step.action
                if self._goal_radius < GOAL_RADIUS_RETRY_M:
                    self._goal_radius = GOAL_RADIUS_RETRY_M
                else:
                    self._failed_goals.append(goal)
                continue
            target = self._frontier_target(pose)
            if target is None:
                return STOP
            step = self.follower.step(pose, target, 0.25)
            if step.status == MOVING:
                return step.action
            self._visited.append(target)
            self._frontier_point = None
        return STOP

    def _frontier_target(self, pose) -> tuple[float, float] | None:
        """The chosen frontier's approach point; re-chosen (the LLM asked again) every
        REASK_EVERY steps, or when none is chosen, or when the chosen one is gone."""
        due = self._asked_at is None or self.steps - self._asked_at >= REASK_EVERY
        if self._frontier_point is not None and not due:
            self._frontier_since += 1
            if self._frontier_since % FRONTIER_CHECK_EVERY or self._frontier_still_there():
                return self._frontier_point
        candidates = self.frontier_candidates(pose)
        self._frontier_point, self._frontier_since = None, 0
        if not candidates:
            return None
        scores = self.score_candidates([f for f, _ in candidates])
        self._asked_at = self.steps
        best = int(np.argmax(scores))  # the first of equal maxima: extract_scores' scores.index(max)
        self._frontier_point = candidates[best][1]
        return self._frontier_point

    def frontier_candidates(self, pose) -> list[tuple[Frontier, tuple[float, float]]]:
        """(frontier, approach point) of the top TOP_FRONTIERS frontiers by size (+ the near
        bonus) within FRONTIER_MIN_M-FRONTIER_MAX_M geodesic metres; if none lies in that band,
        the top ones of all reachable frontiers."""
        pose = as_pose(pose)
        occ = self.occ
        reachable = reachable_area(occ, (pose.x, pose.y))
        found = []
        for f in find_frontiers(occ, min_size=FRONTIER_MIN_CELLS):
            point = approach_point(occ, f, reachable)
            if point is None or any(math.hypot(point[0] - q[0], point[1] - q[1]) <= VISITED_M for q in self._visited):
                continue
            found.append((f, point))
        if not found:
            return []
        ry, rx = occ.world_to_cell(pose.x, pose.y)
        ry, rx = int(np.clip(ry, 0, occ.shape[0] - 1)), int(np.clip(rx, 0, occ.shape[1] - 1))
        cells = np.array([occ.world_to_cell(*point) for _, point in found], np.int64)
        # the band and the bonus only ask whether dist < FRONTIER_MAX_M (and NEAR_BONUS_M < FRONTIER_MAX_M):
        # farther points may stay inf
        field = geodesic_at(
            occ.navigable(optimistic=True) | reachable,
            (ry, rx),
            cells,
            (FRONTIER_MAX_M + 1.0) / occ.resolution,
            occ.resolution,
            FRONTIER_MAX_M,
        )
        inside, outside = [], []
        for (f, point), d in zip(found, field.tolist()):
            dist = d * occ.resolution
            cost = f.size + (NEAR_BONUS_CELLS if dist < NEAR_BONUS_M else 0)
            item = ((-cost, int(f.cells[0, 0]), int(f.cells[0, 1])), f, point)
            (inside if FRONTIER_MIN_M < dist < FRONTIER_MAX_M else outside).append(item)
        pool = inside or outside
        return [(f, p) for _, f, p in sorted(pool, key=lambda t: t[0])[:TOP_FRONTIERS]]

    def score_candidates(self, frontiers: list[Frontier]) -> list[float]:
        """The LLM's score of each frontier's area (max over the target categories); 0 for all
        when there is no text target (an image-only goal: rank order alone decides)."""
        if not self.targets:
            return [0.0] * len(frontiers)
        areas = [sorted(self.labels_in_area(f)) for f in frontiers]
        best = [0.0] * len(frontiers)
        for target in self.targets:
            self.llm_questions += 1
            best = [max(b, float(s)) for b, s in zip(best, self.llm.score_frontiers(target, areas))]
        return best

    def labels_in_area(self, frontier: Frontier) -> set[str]:
        """Labels with a mapped cell in the +-AREA_HALF_M box around the frontier's centroid."""
        occ = self.occ
        cy, cx = occ.world_to_cell(*frontier.centroid)
        pad = math.ceil(AREA_HALF_M / occ.resolution)
        w = occ.shape[1]
        out = set()
        for label, ch in self.semantic.items():
            iy, ix = np.divmod(ch.cells, w)
            if ((np.abs(iy - cy) <= pad) & (np.abs(ix - cx) <= pad)).any():
                out.add(label)
        return out

    def _frontier_still_there(self) -> bool:
        """Whether a frontier cell remains within ~1 m of the chosen approach point."""
        occ = self.occ
        iy, ix = occ.world_to_cell(*self._frontier_point)
        r = math.ceil(1.0 / occ.resolution) + 1
        h, w = occ.shape
        win = (slice(max(iy - r, 0), min(iy + r + 1, h)), slice(max(ix - r, 0), min(ix + r + 1, w)))
        explored, obstacle = occ.explored[win], occ.obstacle[win]
        unknown = ~explored & ~obstacle
        mask = explored & ~obstacle & ndimage.binary_dilation(unknown, structure=_FOUR)
        return bool(mask[1:-1, 1:-1].any())
