"""``OccupancyMap.update`` through the compiled kernels (``nav.fusion_kernels``) gives the same rasters as the
numpy expressions it replaced (kept here as the reference), on random frames and on rendered ones."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from openin_bench.nav.fusion_kernels import frame_obstacles, labelled_cells, pixel_geometry, slot_cell_counts
from openin_bench.nav.mapping import OccupancyMap
from openin_bench.nav.pointcloud import as_pose, backproject, pixel_offsets
from openin_bench.types import CameraConfig, Pose2D
from openin_bench.vocab import MOVE_FORWARD, TURN_LEFT


class NumpyOccupancyMap(OccupancyMap):
    """The update as it was written in numpy (the reference the kernels must match bit for bit)."""

    def update(self, depth, pose):
        pose = as_pose(pose)
        pts = backproject(depth, pose, self.camera, stride=self.stride, max_range=self.max_range)
        lo, hi = self.obstacle_band
        pts = pts[(pts[:, 2] >= lo) & (pts[:, 2] <= hi)]
        iy, ix = self.world_to_cell(pts[:, 0], pts[:, 1])
        ok = self.inside(iy, ix)
        self._add_obstacles(iy[ok], ix[ok])
        self._cast_columns(depth, pose)
        self.mark_footprint(pose)

    def _add_obstacles(self, iy, ix):
        new = ~self.obstacle[iy, ix]
        if not new.any():
            return
        iy, ix = iy[new], ix[new]
        self.obstacle[iy, ix] = True
        clear = self._cache.get("clear")
        self._cache = {} if clear is None else {"clear": clear}
        if clear is None:
            return
        r = math.ceil(self.robot_radius / self.resolution)
        h, w = self.shape
        y0, y1 = max(int(iy.min()) - r, 0), min(int(iy.max()) + r + 1, h)
        x0, x1 = max(int(ix.min()) - r, 0), min(int(ix.max()) + r + 1, w)
        seeds = np.zeros((y1 - y0, x1 - x0), bool)
        seeds[iy - y0, ix - x0] = True
        dy, dx = np.mgrid[-r : r + 1, -r : r + 1]
        disk = np.hypot(dy, dx) * self.resolution <= self.robot_radius
        clear[y0:y1, x0:x1] &= ~ndimage.binary_dilation(seeds, structure=disk)

    def mark_footprint(self, pose):
        pose = as_pose(pose)
        r = math.ceil(self.robot_radius / self.resolution)
        cy, cx = self.world_to_cell(pose.x, pose.y)
        dy, dx = np.mgrid[-r : r + 1, -r : r + 1]
        disk = np.hypot(dy, dx) * self.resolution <= self.robot_radius
        iy, ix = cy + dy[disk], cx + dx[disk]
        ok = self.inside(iy, ix)
        self.explored[iy[ok], ix[ok]] = True
        self._cache.pop(False, None)  # recomputed from the rasters when asked

    def _cast_columns(self, depth, pose):
        right, up = pixel_offsets(self.camera)
        valid = depth > 0
        far = (depth > self.max_range).any(axis=0)
        row = np.argmax(np.where(valid, depth, -1.0), axis=0)
        cols = np.arange(depth.shape[1])
        d = np.minimum(depth[row, cols], self.max_range)
        floor = far | (up[row] * d + self.camera.mount_height < self.obstacle_band[0])
        keep = valid.any(axis=0)
        length = (d * np.hypot(1.0, right) - np.where(floor, 0.0, self.resolution))[keep]
        bearing = pose.yaw - np.arctan(right[keep])
        s = np.arange(0.0, length.max() + self.resolution / 2, self.resolution / 2)
        xs = pose.x + np.cos(bearing)[:, None] * s[None, :]
        ys = pose.y + np.sin(bearing)[:, None] * s[None, :]
        cy, cx = self.world_to_cell(xs, ys)
        on_ray = (s[None, :] <= length[:, None]) & self.inside(cy, cx)
        cy, cx = np.where(on_ray, cy, 0), np.where(on_ray, cx, 0)
        on_ray &= np.cumsum(self.obstacle[cy, cx] & on_ray, axis=1) == 0
        self.explored[cy[on_ray], cx[on_ray]] = True
        self._cache.pop(False, None)  # recomputed from the rasters when asked


def assert_same(a: OccupancyMap, b: OccupancyMap) -> None:
    assert np.array_equal(a.explored, b.explored) and np.array_equal(a.obstacle, b.obstacle)
    assert np.array_equal(a.navigable(), b.navigable()) and np.array_equal(a.navigable(True), b.navigable(True))


def random_depth(rng, camera: CameraConfig) -> np.ndarray:
    """Piecewise depth: bands of constant depth (walls, furniture) with holes, values beyond 6 m, a
    floor-like gradient, and ties between the column maxima (the first maximum's row counts)."""
    h, w = camera.height, camera.width
    depth = np.repeat(rng.uniform(0.3, 8.0, (1, w)), h, axis=0).astype(np.float32)
    for _ in range(6):
        y0, x0 = rng.integers(0, h), rng.integers(0, w)
        depth[y0 : y0 + rng.integers(1, h), x0 : x0 + rng.integers(1, w // 2)] = rng.choice([0.0, rng.uniform(0.2, 7)])
    depth[h // 2 :] = np.minimum(depth[h // 2 :], np.linspace(6, 0.5, h - h // 2)[:, None]).astype(np.float32)
    depth[rng.random((h, w)) < 0.02] = 0.0
    return depth


@pytest.mark.parametrize("seed", range(4))
def test_update_matches_numpy_on_random_frames(seed):
    rng = np.random.default_rng(seed)
    camera = CameraConfig(width=96, height=72)
    start = Pose2D(0.0, 0.0, 0.0)
    new, ref = OccupancyMap(camera, start, size=8.0), NumpyOccupancyMap(camera, start, size=8.0)
    for step in range(25):  # poses near the edge put rays and points outside the map
        pose = Pose2D(*rng.uniform(-4.5, 4.5, 2), rng.uniform(-math.pi, math.pi))
        if step % 2:  # on cell corners, axis-aligned: ray samples fall on cell boundaries
            pose = Pose2D(*(rng.integers(-90, 90, 2) * 0.05), float(rng.integers(-2, 2) * math.pi / 2))
        depth = random_depth(rng, camera)
        new.update(depth, pose)
        ref.update(depth, pose)
        if step % 3 == 0:  # the clearance cache then is updated in place by later obstacles
            assert_same(new, ref)
        if step == 10:
            new.mark_obstacle(pose.x + 0.3, pose.y)
            ref.mark_obstacle(pose.x + 0.3, pose.y)
    assert_same(new, ref)
    assert new.obstacle.any() and new.explored.any() and not new.explored.all()


def test_update_rejects_a_depth_of_the_wrong_type():
    camera = CameraConfig(width=32, height=24)
    occ = OccupancyMap(camera, Pose2D(0.0, 0.0, 0.0), size=4.0)
    with pytest.raises(ValueError, match="float32"):
        occ.update(np.ones((24, 32)), Pose2D(0.0, 0.0, 0.0))
    occ.update(np.zeros((24, 32), np.float32), Pose2D(0.0, 0.0, 0.0))  # nothing seen: only the footprint
    assert occ.explored.sum() == len(occ._disk_offsets[0]) and not occ.obstacle.any()


def test_update_matches_numpy_on_rendered_frames(env):
    obs, _ = env.reset(seed=0, options={"episode": "scene_1/00"})
    camera = env.unwrapped.camera
    new, ref = OccupancyMap(camera, obs["pose"]), NumpyOccupancyMap(camera, obs["pose"])
    for action in [TURN_LEFT] * 12 + [MOVE_FORWARD, TURN_LEFT] * 6:
        new.update(obs["depth"], obs["pose"])
        ref.update(obs["depth"], obs["pose"])
        assert_same(new, ref)
        obs, *_ = env.step(action)
    assert new.obstacle.sum() > 100 and new.explored.sum() > 1000


@pytest.mark.parametrize("seed", range(3))
def test_frame_obstacles_match_backprojected_points(seed):
    """Dense points on cell boundaries (axis-aligned views of walls at multiples of the cell size, as in the
    rendered homes): the float32 rounding of the points and of their cell arithmetic decides their cells."""
    rng = np.random.default_rng(seed)
    camera = CameraConfig(width=320, height=240)
    occ = OccupancyMap(camera, Pose2D(0.0, 0.0, 0.0), size=12.0)
    for _ in range(4):
        yaw = rng.choice([0.0, math.pi / 2, -math.pi, rng.uniform(-math.pi, math.pi)])
        pose = Pose2D(*(rng.integers(-60, 60, 2) * occ.resolution), float(yaw))
        depth = (rng.integers(0, 140, (240, 320)) * occ.resolution).astype(np.float32)
        pts = backproject(depth, pose, camera, max_range=occ.max_range)
        pts = pts[(pts[:, 2] >= occ.obstacle_band[0]) & (pts[:, 2] <= occ.obstacle_band[1])]
        iy, ix = occ.world_to_cell(pts[:, 0], pts[:, 1])
        ok = occ.inside(iy, ix)
        expected = occ.obstacle.copy()
        expected[iy[ok], ix[ok]] = True
        new_expected = expected & ~occ.obstacle
        geometry = pixel_geometry(camera, pose, occ.origin, occ.resolution)
        band = (np.float32(v) for v in occ.obstacle_band)
        got_y, got_x = frame_obstacles(occ.obstacle, depth, 1, np.float32(occ.max_range), geometry, *band)
        assert np.array_equal(occ.obstacle, expected)
        got = np.zeros_like(expected)
        got[got_y, got_x] = True
        assert np.array_equal(got, new_expected) and len(got_y) == new_expected.sum()  # each new cell once


def counts_numpy(slots, cells, n_slots, n_cells):
    """``slot_cell_counts`` as ofm.integrate had it in numpy: ``np.unique`` of slot * cells + cell, split by slot
    with ``searchsorted``."""
    keys, hits = np.unique(slots * n_cells + cells, return_counts=True)
    slot_of_key, cells = np.divmod(keys, n_cells)
    return np.searchsorted(slot_of_key, np.arange(n_slots + 1)), cells, hits


@pytest.mark.parametrize("seed", range(3))
def test_labelled_cells_match_backprojected_masks(seed):
    """Per accepted detection, the cells (ascending) and hit counts of its strided mask's points within range, as
    ofm.integrate had them: the masks back-projected one by one (``backproject``, ``world_to_cell``)."""
    rng = np.random.default_rng(seed)
    camera = CameraConfig(width=160, height=120)
    occ = OccupancyMap(camera, Pose2D(0.0, 0.0, 0.0), size=8.0)
    for _ in range(4):
        pose = Pose2D(*(rng.integers(-40, 40, 2) * occ.resolution), float(rng.choice([0.0, math.pi / 2, 1.0])))
        depth = (rng.integers(0, 160, (120, 160)) * occ.resolution).astype(np.float32)
        labels = rng.integers(-1, 6, (120, 160)).astype(np.int16)
        accepted = sorted(rng.choice(6, 3, replace=False).tolist())
        slot_of_label = np.full(6, -1)
        slot_of_label[accepted] = np.arange(3)
        geometry = pixel_geometry(camera, pose, occ.origin, occ.resolution)
        bounds, cells, hits = labelled_cells(labels, slot_of_label, 3, occ.shape, depth, 2, np.float32(6.0), geometry)
        for slot, k in enumerate(accepted):
            pts = backproject(depth, pose, camera, mask=labels == k, stride=2, max_range=6.0)
            iy, ix = occ.world_to_cell(pts[:, 0], pts[:, 1])
            ok = occ.inside(iy, ix)
            ref = np.unique(iy[ok] * occ.shape[1] + ix[ok], return_counts=True)
            a, b = bounds[slot], bounds[slot + 1]
            assert np.array_equal(cells[a:b], ref[0]) and np.array_equal(hits[a:b], ref[1]) and ref[0].size > 0


@pytest.mark.parametrize("seed", range(20))
def test_slot_cell_counts_match_numpy_on_random_points(seed):
    """Random points (slots left empty, repeated cells) give the numpy pass's bounds, cells and hits."""
    rng = np.random.default_rng(seed)
    shape = tuple(int(v) for v in rng.integers(1, 30, 2))
    n, n_slots = int(rng.integers(0, 400)), int(rng.integers(1, 8))
    slots = np.sort(rng.integers(0, n_slots, n)) if seed % 2 else rng.integers(0, n_slots, n)
    ys, xs = rng.integers(0, shape[0], n), rng.integers(0, shape[1], n)
    got = slot_cell_counts(slots, ys, xs, n_slots, shape)
    ref = counts_numpy(slots, ys * shape[1] + xs, n_slots, shape[0] * shape[1])
    assert all(np.array_equal(g, r) for g, r in zip(got, ref))
