"""``ofm``: an OpenFMNav-like baseline (Kuang et al. 2024) adapted to the simulated perception.

OpenFMNav prompts an LLM to turn the instruction into object categories, runs open-set
detection (Grounding-DINO + SAM) on every frame, writes each detection whose confidence
exceeds a threshold into a semantic grid with one channel per label, goes to the first mapped
cell of the target label, and otherwise lets the LLM choose among frontiers described by the
objects around them. Here the detector is the benchmark's simulated one (``perception.detector``)
and the LLM the configured ``LanguageModel`` (offline by default), so the adaptation is:

- **Instruction**: ``parse_instruction(text)`` -> target categories (a demand gives several,
  any of them counts). Text only: an image-only goal has no text, so the agent only explores.
  OpenFMNav works at category level; for an instance goal naming a colour ("the red book") a
  mapped cell counts as the target only if a detection of the target label whose *caption*
  contained that colour put it there (the captioner is the only colour evidence it has). The
  named carrier ("on the sofa") is ignored, as OpenFMNav's category-level search does.
- **Semantic map**: an agent-side ``OccupancyMap`` plus, per detection label, a sparse channel
  (cell -> count, first step seen, caption colours) at the map's 5 cm cells. A detection enters
  only if its confidence >= ``threshold`` (tau: 0.4, 0.55 official, 0.7): its mask's depth
  pixels are back-projected (``pointcloud.backproject``) into its label's channel. Memory is
  kept across the goals of an episode, cleared at episode reset.
- **Goal**: target cells are clustered (8-connected after closing 2-cell gaps); the cluster
  mapped earliest (ties: lowest cell index, so deterministic) gives the goal point (its
  count-weighted centroid). The robot drives there with ``PathFollower`` to within
  ``GOAL_RADIUS_M`` and stops; a goal it cannot reach is dropped and the next cluster tried.
- **Exploration**: a 360 deg look-around at each goal's start, then frontiers
  (``frontiers.find_frontiers``), each scored by the LLM from the labels mapped within
  ``NEAR_M`` of its bounding box: max of ``rank_carriers(target, [label])`` over those labels
  and the target categories (cached per (target, label)). Scores are compared at 0.1
  resolution, then the nearest frontier (straight-line distance to its approach point) wins.
  The chosen frontier is kept until reached, unreachable or gone. No frontier left: stop.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from ..llm.appearance import color_words
from ..nav.follower import MOVING, REACHED, PathFollower
from ..nav.frontiers import approach_point, find_frontiers, reachable_area
from ..nav.mapping import OccupancyMap
from ..nav.pointcloud import as_pose, backproject
from .base import STOP, TURN_LEFT, EpisodeStart

GOAL_RADIUS_M = 0.8  # stop this close to the goal point (the success region reaches 1.0 m)
GOAL_RADIUS_RETRY_M = 0.95  # a second try when no navigable cell lies within GOAL_RADIUS_M
NEAR_M = 1.5  # labels mapped this close to a frontier describe it to the LLM
SEMANTIC_RANGE_M = 6.0  # detections' pixels farther than this are not mapped
SEMANTIC_STRIDE = 2
SPIN_TURNS = 12  # 12 x 30 deg: one full look-around at each goal's start
FRONTIER_CHECK_EVERY = 8  # steps between checks that the chosen frontier still exists
SCORE_RESOLUTION = 0.1
VISITED_M = 0.5  # a frontier whose approach point lies this close to a visited one is skipped


_FOUR = ndimage.generate_binary_structure(2, 1)


class _Channel:
    """One label's cells: flat cell index -> hit count, first step seen, caption colours."""

    __slots__ = ("counts", "first", "colors")

    def __init__(self) -> None:
        self.counts: dict[int, int] = {}
        self.first: dict[int, int] = {}
        self.colors: dict[int, set[str]] = {}

    def add(self, cells: np.ndarray, hits: np.ndarray, step: int, colors: tuple[str, ...]) -> None:
        for c, n in zip(cells.tolist(), hits.tolist()):
            self.counts[c] = self.counts.get(c, 0) + n
            self.first.setdefault(c, step)
            if colors:
                self.colors.setdefault(c, set()).update(colors)


class OFMAgent:
    """OpenFMNav-like: thresholded semantic grid, first target cell as goal, LLM-scored frontiers."""

    name = "ofm"
    privileged = False
    uses_survey = False

    def __init__(self, threshold: float = 0.55, llm=None):
        if not 0.0 <= float(threshold) <= 1.0:
            raise ValueError(f"threshold must lie in [0, 1], got {threshold}")
        self.threshold = float(threshold)
        self._llm = llm
        self._scores: dict[tuple[str, str], float] = {}  # (target, label) -> LLM likelihood
        self._parsed: dict[str, tuple[tuple[str, ...], str | None]] = {}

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
        self.steps = 0
        self.goal_index = -1

    def act(self, observation: dict) -> int:
        pose = as_pose(observation["pose"])
        if self.occ is None:
            self.occ = OccupancyMap(self.camera, pose)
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

    # ---------------------------------------------------------------- semantic map

    def integrate(self, observation: dict, pose) -> int:
        """Write this frame's detections with confidence >= threshold into their label's channel;
        returns how many detections entered."""
        occ, pose = self.occ, as_pose(pose)
        labels_img, depth = observation["detection_labels"], observation["depth"]
        entered = 0
        for k, det in enumerate(observation["detections"]):
            if float(det["confidence"]) < self.threshold:
                continue
            pts = backproject(depth, pose, self.camera, mask=labels_img == k, stride=SEMANTIC_STRIDE,
                              max_range=SEMANTIC_RANGE_M)
            if len(pts) == 0:
                continue
            iy, ix = occ.world_to_cell(pts[:, 0], pts[:, 1])
            ok = occ.inside(iy, ix)
            if not ok.any():
                continue
            cells, hits = np.unique(iy[ok] * occ.shape[1] + ix[ok], return_counts=True)
            label = str(det["label"])
            self.semantic.setdefault(label, _Channel()).add(cells, hits, self.steps, tuple(color_words(str(det["caption"]))))
            entered += 1
        return entered

    def channel(self, label: str) -> np.ndarray:
        """Dense bool grid (the map's shape) of the cells mapped for ``label``."""
        grid = np.zeros(self.occ.shape, dtype=bool)
        ch = self.semantic.get(label)
        if ch is not None and ch.counts:
            grid.flat[np.fromiter(ch.counts, dtype=np.int64)] = True
        return grid

    def mapped_cells(self) -> int:
        """Cells mapped over all labels (a cell counted once per label)."""
        return sum(len(ch.counts) for ch in self.semantic.values())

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
        """World centroids of the target's mapped cell clusters, earliest mapped first."""
        occ = self.occ
        cells, weight, first = [], [], []
        for label in self.targets:
            ch = self.semantic.get(label)
            if ch is None:
                continue
            for c, n in ch.counts.items():
                if self.color is None or self.color in ch.colors.get(c, ()):
                    cells.append(c)
                    weight.append(n)
                    first.append(ch.first[c])
        if not cells:
            return []
        cells, weight, first = np.array(cells), np.array(weight, float), np.array(first)
        iy, ix = np.divmod(cells, occ.shape[1])
        y0, x0 = iy.min() - 2, ix.min() - 2
        box = np.zeros((iy.max() - y0 + 3, ix.max() - x0 + 3), dtype=bool)
        box[iy - y0, ix - x0] = True
        labels, n = ndimage.label(ndimage.binary_closing(box, structure=np.ones((3, 3)), iterations=2) | box,
                                  structure=np.ones((3, 3)))
        which = labels[iy - y0, ix - x0]
        clusters = []
        for j in range(1, n + 1):
            sel = which == j
            if not sel.any():
                continue
            x, y = occ.cell_to_world((iy[sel] * weight[sel]).sum() / weight[sel].sum(),
                                     (ix[sel] * weight[sel]).sum() / weight[sel].sum())
            clusters.append(((int(first[sel].min()), int(cells[sel].min())), (float(x), float(y))))
        return [p for _, p in sorted(clusters)]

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
        if self._frontier_point is not None:
            self._frontier_since += 1
            if self._frontier_since % FRONTIER_CHECK_EVERY or self._frontier_still_there():
                return self._frontier_point
            self._frontier_point = None
        occ = self.occ
        reachable = reachable_area(occ, (pose.x, pose.y))
        best = None
        label_cells = self._label_cells() if self.targets else {}
        for f in find_frontiers(occ):
            point = approach_point(occ, f, reachable)
            if point is None or any(math.hypot(point[0] - q[0], point[1] - q[1]) <= VISITED_M for q in self._visited):
                continue
            score = round(self._frontier_score(f.cells, label_cells) / SCORE_RESOLUTION)
            key = (-score, math.hypot(point[0] - pose.x, point[1] - pose.y))
            if best is None or key < best[0]:
                best = (key, point)
        self._frontier_point = best[1] if best else None
        self._frontier_since = 0
        return self._frontier_point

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

    def _label_cells(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        w = self.occ.shape[1]
        return {label: np.divmod(np.fromiter(ch.counts, dtype=np.int64, count=len(ch.counts)), w)
                for label, ch in self.semantic.items() if ch.counts}

    def labels_near(self, cells: np.ndarray, label_cells=None) -> set[str]:
        """Labels with a mapped cell within NEAR_M of the bounding box of ``cells`` ((k, 2) iy, ix)."""
        label_cells = self._label_cells() if label_cells is None else label_cells
        pad = math.ceil(NEAR_M / self.occ.resolution)
        y0, x0 = cells.min(axis=0) - pad
        y1, x1 = cells.max(axis=0) + pad
        return {label for label, (iy, ix) in label_cells.items()
                if ((iy >= y0) & (iy <= y1) & (ix >= x0) & (ix <= x1)).any()}

    def _frontier_score(self, cells: np.ndarray, label_cells) -> float:
        if not self.targets:
            return 0.0
        labels = sorted(self.labels_near(cells, label_cells) - set(self.targets))
        best = 0.0
        for target in self.targets:
            missing = [lb for lb in labels if (target, lb) not in self._scores]
            if missing:
                for lb, s in zip(missing, self.llm.rank_carriers(target, missing)):
                    self._scores[(target, lb)] = float(s)
            best = max([best, *(self._scores[(target, lb)] for lb in labels)])
        return best
