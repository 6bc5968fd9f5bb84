"""The ``vlmap-like`` comparison map (paper, Table I: "Vlmap").

VLMaps (Huang et al. 2023; github.com/vlmaps/vlmaps, read at commit 58060f9) builds a
top-down grid of per-cell visual-language features and answers an object query like this:

- map: every back-projected pixel's LSeg feature lands in a grid cell (5 cm,
  ``config/params/default.yaml``: ``cs: 0.05``); top-down, the highest point of a cell wins
  (``vlmaps/map/vlmap_builder_cam.py``: ``height_map``, ``if height > height_map[row, col]``;
  ``utils/visualize_utils.py``: ``pool_3d_rgb_to_2d``);
- vocabulary: a FIXED list of category names (``config/map_config/vlmaps.yaml``:
  ``categories: "mp3d"``), scored against every cell's feature with "other" appended
  (``utils/index_utils.py``: ``get_lseg_score(..., add_other=True)``), each cell labelled by
  the arg-max (``map/vlmap.py``: ``init_categories``, ``index_map``);
- query: the object name is mapped to the most similar vocabulary entry
  (``utils/index_utils.py``: ``find_similar_category_id``: exact match, else GPT), its cells
  form a mask, which is cleaned (``map/vlmap.py``: ``get_pos``: ``binary_closing`` with 3
  iterations, ``gaussian_filter`` sigma 0.8 then > 0.5, ``binary_dilation``), split into
  islands with their box centres (``get_segment_islands_pos``), islands with a box area of at
  most 10 cells dropped (``map/map.py``: ``filter_small_objects``, ``get_nearest_pos`` uses
  ``area_thres=10``), and the island nearest the robot is the goal (``get_nearest_pos``).

Here: the detector's label stands in for LSeg (each cell keeps the SBERT feature of the
detection label whose back-projected point is its highest; pixels outside every detection
are "other"); the fixed vocabulary is the set of labels seen in the survey (what VLMaps does
with its given list); the category word comes from ``parse_instruction`` (VLMaps has an LLM
write ``move_to_object("cup")``) and is matched to the vocabulary exactly, else by SBERT
(the stand-in for GPT); an offline query has no robot position, so the LARGEST island wins.
Cells store their label index: the feature of a cell is the vocabulary feature of that
index (the same scores as a per-cell 384-d array, without storing one).

Where it differs from the ``crsg`` and ``conceptgraphs-like`` maps: 2D, so a small object
under a larger one (occluded from above: a cup below a table top) is lost by construction;
only category words are queryable (no colour, no carrier, no instance: all cups are one
label and the largest cup region answers); no instance ids (``QueryAnswer.instance`` is None).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from openin_bench.llm.protocol import LanguageModel
from openin_bench.maps.inputs import FrameLike, SurveyLike
from openin_bench.maps.query import Query, QueryAnswer, query_text
from openin_bench.nav.pointcloud import backproject
from openin_bench.perception.sbert import TextEncoder, cosines, get_encoder
from openin_bench.types import CameraConfig

OTHER = "other"  # VLMaps' add_other label: everything the vocabulary does not name


@dataclass(frozen=True)
class VLMapParams:
    """Every threshold of the vlmap-like grid and its query. Lengths in metres."""

    cell_size_m: float = 0.05
    """Grid cell side (VLMaps' ``cs: 0.05``)."""

    reference_width_px: int = 160
    """Images wider than this are subsampled with stride ``width // reference_width_px`` (as
    the instance fusion does, ``FusionParams.reference_width_px``)."""

    min_depth_m: float = 0.1
    """Pixels nearer than this are ignored (VLMaps ``_backproject_depth(..., min_depth=0.1)``)."""

    max_depth_m: float = 6.0
    """Pixels farther than this are ignored (VLMaps ``vlmap_builder.py``: ``max_depth=6``)."""

    max_height_m: float = 1.5
    """Points at or above this height are dropped. VLMaps' voxel grid is ``vh = camera_height
    / cs`` cells high (``_init_map``; ``config/map_config/vlmaps.yaml``: ``camera_height: 1.5``)
    and ``_out_of_range`` drops points above it, so the ceiling (2.5 m here) does not cover
    every cell: without a cut the top-down label of 41,000 of scene_1's 42,000 observed cells
    was the ceiling's "other". VLMaps' 1.5 m, not our camera's 0.88 m: a cut at 0.88 m also
    removed the tops of plants and loses every plant of scene_1 (9 plant cells left)."""

    closing_iterations: int = 3
    """``binary_closing`` iterations on a label's mask (VLMaps ``get_pos``)."""

    gaussian_sigma: float = 0.8
    """Gaussian smoothing of the closed mask, in cells (VLMaps ``get_pos``: sigma 0.8, truncate 3)."""

    gaussian_threshold: float = 0.5
    """The smoothed mask is kept above this (VLMaps ``get_pos``: > 0.5)."""

    dilation_iterations: int = 1
    """``binary_dilation`` iterations after smoothing (VLMaps ``get_pos``: the default, 1)."""

    min_box_area_cells: int = 10
    """Islands whose box (width - 1) x (height - 1) in cells is at most this are dropped
    (VLMaps ``filter_small_objects`` with ``area_thres=10`` in ``get_nearest_pos``)."""


def _stride(camera: CameraConfig, params: VLMapParams) -> int:
    return max(1, camera.width // params.reference_width_px)


def frame_points(frame: FrameLike, camera: CameraConfig, params: VLMapParams) -> tuple[np.ndarray, np.ndarray]:
    """World points of one frame's pixels and, per point, its detection's index (-1: none)."""
    stride = _stride(camera, params)
    max_range = min(params.max_depth_m, camera.far)
    depth = np.asarray(frame.depth)
    near = depth[::stride, ::stride] >= params.min_depth_m
    points = backproject(
        depth, frame.pose, camera, stride=stride, max_range=max_range, mask=depth >= params.min_depth_m
    )
    d = depth[::stride, ::stride]
    keep = (d > 0) & (d <= max_range) & near  # backproject's selection, in the same order
    labels = np.asarray(frame.detections.label_image)[::stride, ::stride][keep].astype(np.int64)
    labels[labels >= len(frame.detections.items)] = -1  # an index without an item: no detection
    inside = (points[:, 2] >= 0.0) & (points[:, 2] < params.max_height_m)  # VLMaps' _out_of_range
    return points[inside], labels[inside]


class VLMapLike:
    """A top-down label-feature grid: ``label_grid`` (rows along y, columns along x) holds a
    vocabulary index per cell (-1: never observed), ``height_grid`` the top height there."""

    name = "vlmap-like"

    def __init__(
        self,
        vocabulary: Sequence[str],
        label_grid: np.ndarray,
        height_grid: np.ndarray,
        origin: tuple[float, float],
        llm: LanguageModel,
        encoder: TextEncoder | None = None,
        params: VLMapParams = VLMapParams(),
    ) -> None:
        self.vocabulary = tuple(vocabulary)
        if OTHER not in self.vocabulary:
            raise ValueError(f"the vocabulary must contain {OTHER!r}")
        self.label_grid = label_grid
        self.height_grid = height_grid
        self.origin = origin
        self.llm = llm
        self.encoder = encoder or get_encoder()
        self.params = params
        self.features = self.encoder.encode(list(self.vocabulary))  # a cell's feature: features[label]
        self.segmentation = self._segment()

    @classmethod
    def from_survey(
        cls,
        survey: SurveyLike,
        llm: LanguageModel,
        encoder: TextEncoder | None = None,
        params: VLMapParams = VLMapParams(),
    ) -> VLMapLike:
        """Back-project every frame; per cell the highest point's label wins."""
        return cls.from_frames(survey.frames, survey.camera, llm, encoder, params)

    @classmethod
    def from_frames(
        cls,
        frames: Sequence[FrameLike],
        camera: CameraConfig,
        llm: LanguageModel,
        encoder: TextEncoder | None = None,
        params: VLMapParams = VLMapParams(),
    ) -> VLMapLike:
        labels = sorted({item.label for frame in frames for item in frame.detections.items} - {OTHER})
        vocabulary = (*labels, OTHER)
        index = {label: k for k, label in enumerate(vocabulary)}
        all_points, all_labels = [], []
        for frame in frames:
            points, det = frame_points(frame, camera, params)
            lut = np.array([index[item.label] for item in frame.detections.items] + [index[OTHER]], np.int64)
            all_points.append(points)
            all_labels.append(lut[det])  # det == -1 indexes the last entry: other
        points = np.concatenate(all_points) if all_points else np.zeros((0, 3), np.float32)
        point_labels = np.concatenate(all_labels) if all_labels else np.zeros(0, np.int64)
        cs = params.cell_size_m
        if len(points) == 0:
            return cls(
                vocabulary, np.full((1, 1), -1, np.int64), np.full((1, 1), -np.inf), (0.0, 0.0), llm, encoder, params
            )
        origin = (float(np.floor(points[:, 0].min() / cs) * cs), float(np.floor(points[:, 1].min() / cs) * cs))
        cols = np.floor((points[:, 0] - origin[0]) / cs).astype(np.int64)
        rows = np.floor((points[:, 1] - origin[1]) / cs).astype(np.int64)
        shape = (int(rows.max()) + 1, int(cols.max()) + 1)
        flat = rows * shape[1] + cols
        order = np.lexsort((points[:, 2], flat))  # by cell, then height: the last of a cell is its top
        flat, z, lab = flat[order], points[order, 2], point_labels[order]
        last = np.flatnonzero(np.append(flat[1:] != flat[:-1], True))
        label_grid = np.full(shape[0] * shape[1], -1, np.int64)
        height_grid = np.full(shape[0] * shape[1], -np.inf, np.float64)
        label_grid[flat[last]] = lab[last]
        height_grid[flat[last]] = z[last]
        return cls(vocabulary, label_grid.reshape(shape), height_grid.reshape(shape), origin, llm, encoder, params)

    def _segment(self) -> np.ndarray:
        """Per cell, the arg-max over the vocabulary (with "other") of its feature's scores
        (VLMaps ``init_categories`` / ``index_map``); -1 where nothing was observed."""
        scores = cosines(self.features, self.features)  # (label of the cell, vocabulary entry)
        best = np.argmax(scores, axis=1)
        return np.where(self.label_grid >= 0, best[np.clip(self.label_grid, 0, None)], -1)

    def cell_center(self, row: float, col: float) -> tuple[float, float]:
        cs = self.params.cell_size_m
        return (self.origin[0] + (col + 0.5) * cs, self.origin[1] + (row + 0.5) * cs)

    def cells_of(self, label: str) -> np.ndarray:
        """(N, 2) world x, y of the cell centres segmented as ``label`` (before cleaning)."""
        if label not in self.vocabulary:
            return np.zeros((0, 2))
        rows, cols = np.nonzero(self.segmentation == self.vocabulary.index(label))
        cs = self.params.cell_size_m
        return np.stack([self.origin[0] + (cols + 0.5) * cs, self.origin[1] + (rows + 0.5) * cs], axis=1)

    def ranked_labels(self, category: str) -> list[str]:
        """Vocabulary entries (not "other") by similarity to ``category``: an exact match first
        (VLMaps ``find_similar_category_id``), then by SBERT cosine (the stand-in for its GPT call)."""
        names = [v for v in self.vocabulary if v != OTHER]
        if not names:
            return []
        sims = cosines(self.features[: len(names)], self.encoder.encode([category])[0])
        order = sorted(range(len(names)), key=lambda k: (names[k] != category, -float(sims[k]), k))
        return [names[k] for k in order]

    def islands(self, label: str) -> list[np.ndarray]:
        """Boolean masks of the cleaned islands of ``label`` (VLMaps ``get_pos`` +
        ``filter_small_objects``), largest (cell count) first."""
        p = self.params
        mask = self.segmentation == self.vocabulary.index(label)
        if not mask.any():
            return []
        pad = p.closing_iterations + p.dilation_iterations + 3  # closing must not be cut by the border
        mask = np.pad(mask, pad)
        if p.closing_iterations > 0:
            mask = ndimage.binary_closing(mask, iterations=p.closing_iterations)
        mask = ndimage.gaussian_filter(mask.astype(float), sigma=p.gaussian_sigma, truncate=3.0) > p.gaussian_threshold
        if p.dilation_iterations > 0:
            mask = ndimage.binary_dilation(mask, iterations=p.dilation_iterations)
        mask = mask[pad:-pad, pad:-pad]
        components, n = ndimage.label(mask, structure=np.ones((3, 3), bool))  # cv2 contours: 8-connected
        found = []
        for k in range(1, n + 1):
            island = components == k
            rows, cols = np.nonzero(island)
            if (rows.max() - rows.min()) * (cols.max() - cols.min()) > p.min_box_area_cells:
                found.append(island)
        return sorted(found, key=lambda m: -int(m.sum()))

    def locate(self, category: str) -> tuple[tuple[float, float, float], str] | None:
        """The box centre of the largest island of the best-matching label that has one, at the
        mean top height of that label's cells in it; None if no label has an island."""
        for label in self.ranked_labels(category):
            found = self.islands(label)
            if not found:
                continue
            island = found[0]
            rows, cols = np.nonzero(island)
            x, y = self.cell_center(0.5 * (rows.min() + rows.max()), 0.5 * (cols.min() + cols.max()))
            own = island & (self.segmentation == self.vocabulary.index(label))
            z = float(np.mean(self.height_grid[own])) if own.any() else 0.0
            return (x, y, z), label
        return None

    def query(self, q: Query) -> QueryAnswer:
        """Parse the text for its category word (colour and carrier are not queryable), then
        ``locate`` it; with no island at all, the centre of the grid on the floor."""
        text = query_text(q, self.llm)
        vocabulary = [v for v in self.vocabulary if v != OTHER]
        parsed = self.llm.parse_instruction(text, vocabulary or None)
        found = self.locate(parsed.categories[0]) if parsed.categories else None
        if found is None:
            rows, cols = self.label_grid.shape
            x, y = self.cell_center((rows - 1) / 2, (cols - 1) / 2)
            return QueryAnswer((x, y, 0.0), None, text)
        return QueryAnswer(found[0], None, text)
