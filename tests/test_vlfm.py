"""The VLFM-like baseline: cone confidence and fusion math, the value signal, VLFM's frontier
choice (keep rule, loop guard), no Stop while frontiers remain, the 1 m detection rule on
hand-made inputs, and real smoke-v0 episodes (160x120, the real SBERT) where it explores and
finds a semantic goal."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import torch

from openin_bench.vocab import STOP, TURN_LEFT
from openin_bench.agents.registry import baseline_configs, resolve_agents
from openin_bench.agents.vlfm import (
    DECISION_THRESHOLD,
    MIN_CONFIDENCE,
    SPIN_TURNS,
    LoopGuard,
    VLFMAgent,
    choose_frontier,
    cone_confidence,
    map_confidence,
    pool_frame_value,
)
from openin_bench.agents.vlfm_kernels import fuse_into
from openin_bench.env.rollout import make_env, run_episode
from openin_bench.llm import make_language_model
from openin_bench.nav import follower as follower_module
from openin_bench.nav.follower import UNREACHABLE, FollowStep
from openin_bench.nav.frontiers import approach_point, reachable_area
from openin_bench.nav.mapping import OccupancyMap
from openin_bench.types import CameraConfig, Pose2D

HFOV = math.radians(79.0)


# ---- math ------------------------------------------------------------------------------------


def test_cone_confidence_is_one_on_axis_and_zero_at_the_fov_edge():
    assert cone_confidence(0.0, HFOV) == pytest.approx(1.0)
    assert cone_confidence(HFOV / 2, HFOV) == pytest.approx(0.0, abs=1e-12)
    assert cone_confidence(-HFOV / 2, HFOV) == pytest.approx(0.0, abs=1e-12)
    assert cone_confidence(HFOV / 4, HFOV) == pytest.approx(0.5)  # cos^2(pi/4)
    assert cone_confidence(HFOV / 2 + 0.01, HFOV) == 0.0
    theta = np.linspace(0, HFOV / 2, 20)
    assert np.all(np.diff(cone_confidence(theta, HFOV)) < 0)
    # the map remaps the cone to [0.25, 1] inside the FOV (VLFM's _min_confidence)
    assert map_confidence(0.0, HFOV) == pytest.approx(1.0)
    assert map_confidence(HFOV / 2, HFOV) == pytest.approx(MIN_CONFIDENCE)
    assert map_confidence(HFOV / 2 + 0.01, HFOV) == 0.0


def fuse(value, confidence, new_value, new_confidence):
    """``fuse_into`` on a one-row map of these cells: the fused (value, confidence) rows."""
    value, confidence = (np.array([x], np.float32) for x in (value, confidence))
    cells = np.zeros(value.shape[1], np.int64), np.arange(value.shape[1])
    fuse_into(value, confidence, *cells, new_value, np.asarray(new_confidence, np.float64), DECISION_THRESHOLD)
    return value[0], confidence[0]


def test_fusion_is_the_confidence_weighted_average():
    value = np.array([0.2, 0.0, 0.8, 0.5, 0.6])
    conf = np.array([0.5, 0.0, 0.9, 0.0, 0.8])
    new_conf = np.array([0.5, 0.6, 0.3, 0.0, 0.3])
    v, c = fuse(value, conf, 0.6, new_conf)
    # equal confidences: the mean value, confidence (0.25 + 0.25) / 1 = 0.5
    assert v[0] == pytest.approx(0.4) and c[0] == pytest.approx(0.5)
    # empty cell: takes the new value and confidence c2^2 / c2 = c2
    assert v[1] == pytest.approx(0.6) and c[1] == pytest.approx(0.6)
    # new confidence 0.3 < DECISION_THRESHOLD and < the stored 0.9: ignored
    assert DECISION_THRESHOLD == 0.35
    assert v[2] == pytest.approx(0.8) and c[2] == pytest.approx(0.9)
    # both confidences 0: unchanged
    assert v[3] == pytest.approx(0.5) and c[3] == 0.0
    # likewise below a stored 0.8: ignored
    assert v[4] == pytest.approx(0.6) and c[4] == pytest.approx(0.8)
    # a weak new cell (0.3) over a weaker stored one (0.2) is fused
    v, c = fuse(np.array([0.1]), np.array([0.2]), 0.6, np.array([0.3]))
    assert v[0] == pytest.approx((0.2 * 0.1 + 0.3 * 0.6) / 0.5)
    assert c[0] == pytest.approx((0.09 + 0.04) / 0.5)


def test_registered_with_an_empty_baseline_config():
    assert baseline_configs()["vlfm"].params == {}
    (config,) = resolve_agents("vlfm")
    agent = config.build()
    assert isinstance(agent, VLFMAgent)
    assert (agent.name, agent.privileged, agent.uses_survey) == ("vlfm", False, False)


# ---- the value signal --------------------------------------------------------------------------

CAM = CameraConfig(width=16, height=12)


@pytest.fixture(scope="module")
def llm():
    return make_language_model(None)


def hand_made_agent(llm, categories=(), pose=Pose2D(5.0, 5.0, 0.0)) -> VLFMAgent:
    """An agent between goals' starts, on a 10 x 10 m map, without an env."""
    agent = VLFMAgent()
    agent._llm = llm
    agent.camera = CAM
    agent.hfov = math.radians(CAM.hfov_deg)
    agent._init_goal(pose, tuple(categories))
    agent.occ = OccupancyMap(CAM, pose, size=10.0)
    agent.follower = follower_module.PathFollower(agent.occ)
    return agent


def frame(*regions):
    """Detections and a label image from (label, confidence, pixel area) regions."""
    labels = np.full(CAM.height * CAM.width, -1, np.int16)
    detections, at = [], 0
    for k, (label, conf, area) in enumerate(regions):
        labels[at : at + area] = k
        at += area
        detections.append({"caption": f"a wooden {label}", "label": label, "confidence": conf, "box": (0, 0, 1, 1)})
    return tuple(detections), labels.reshape(CAM.height, CAM.width)


def test_value_ranks_the_context_of_the_target_not_detection_confidence(llm):
    agent = hand_made_agent(llm, ("book",))
    shelf = agent.frame_value(*frame(("shelf", 0.3, 20)))
    toilet = agent.frame_value(*frame(("toilet", 0.95, 150)))
    fridge = agent.frame_value(*frame(("fridge", 0.95, 150)))
    nightstand = agent.frame_value(*frame(("nightstand", 0.95, 150)))
    assert shelf > nightstand > toilet and shelf > fridge
    assert agent.frame_value(*frame(("book", 0.2, 5))) == pytest.approx(1.0)  # the target's own category
    # a large, near, confident toilet beside a small, far, weak shelf: the shelf carries the frame
    both = agent.frame_value(*frame(("toilet", 0.95, 150), ("shelf", 0.2, 15)))
    assert both > 0.5 * (shelf + toilet) and both > toilet + 0.5 * (shelf - toilet)
    # the confidence plays no part
    assert agent.frame_value(*frame(("shelf", 0.9, 20))) == pytest.approx(shelf)
    assert agent.frame_value((), np.full((CAM.height, CAM.width), -1, np.int16)) == 0.0
    assert hand_made_agent(llm).frame_value(*frame(("shelf", 0.9, 20))) == 0.0  # no category: no value
    assert ("book", "shelf") in agent._priors  # cached per (category, label)


def test_pool_is_a_soft_max_weighted_by_area():
    assert pool_frame_value([0.8], [10]) == pytest.approx(0.8)
    assert pool_frame_value([], []) == 0.0
    # equal areas: near the max; a tiny share of a high score still lifts the frame
    assert pool_frame_value([0.8, 0.2], [50, 50]) > 0.79
    assert 0.2 < pool_frame_value([0.8, 0.2], [1, 999]) < 0.8
    assert pool_frame_value([0.8, 0.2], [10, 90]) > pool_frame_value([0.8, 0.2], [1, 99])


# ---- frontier choice -----------------------------------------------------------------------------


def test_keep_rule_sticks_to_the_last_frontier_within_one_hundredth():
    points = [(0.0, 0.0), (5.0, 0.0), (0.0, 5.0)]
    robot = (1.0, 1.0)
    # the last frontier (moved 0.3 m) fell from 0.50 to 0.495 while another scores 0.8: kept
    assert choose_frontier(points, [0.495, 0.8, 0.1], robot, (0.3, 0.0), 0.50, LoopGuard()) == 0
    # fallen by 0.01 or more: the best one
    assert choose_frontier(points, [0.49, 0.8, 0.1], robot, (0.3, 0.0), 0.50, LoopGuard()) == 1
    # the last frontier gone (nothing within 0.5 m): the best one
    assert choose_frontier(points, [0.495, 0.8, 0.1], robot, (2.0, 0.0), 0.50, LoopGuard()) == 1
    # no last frontier: the best, ties to the nearer
    assert choose_frontier(points, [0.3, 0.3, 0.1], robot, None, -math.inf, LoopGuard()) == 0
    assert choose_frontier(points, [0.3, 0.3, 0.1], (5.0, 1.0), None, -math.inf, LoopGuard()) == 1


def test_loop_guard_suppresses_a_repeated_choice():
    points = [(0.0, 0.0), (5.0, 0.0), (0.0, 5.0)]
    values = [0.2, 0.8, 0.5]
    robot = (1.0, 1.0)
    guard = LoopGuard()
    assert choose_frontier(points, values, robot, None, -math.inf, guard) == 1
    # the same state again (same spot, same frontier, same top two values): cyclic, the next best
    assert guard.is_cyclic(robot, points[1], (0.8, 0.5))
    assert choose_frontier(points, values, (1.02, 0.99), None, -math.inf, guard) == 2
    # elsewhere, or with other values, it is no loop
    assert choose_frontier(points, values, (3.0, 1.0), None, -math.inf, guard) == 1
    assert choose_frontier(points, [0.2, 0.8, 0.6], robot, None, -math.inf, guard) == 1
    # every choice cyclic: the nearest frontier
    guard2 = LoopGuard()
    for p in points:
        guard2.add((1.0, 4.0), p, (0.8, 0.5))
    assert choose_frontier(points, values, (1.0, 4.0), None, -math.inf, guard2) == 2  # not the best (1)


def room_with_doors(occ: OccupancyMap, doors: int):
    """A walled 4 x 4 m explored room, cells 30..110, with 1 m doors onto the unknown: east, west, north, south."""
    occ.explored[:] = False
    occ.obstacle[30:111, 30] = occ.obstacle[30:111, 110] = True
    occ.obstacle[30, 30:111] = occ.obstacle[110, 30:111] = True
    occ.explored[31:110, 31:110] = True
    openings = [(slice(60, 80), 110), (slice(60, 80), 30), (110, slice(60, 80)), (30, slice(60, 80))]
    for at in openings[:doors]:
        occ.obstacle[at] = False
    occ._cache.clear()


def test_no_stop_while_frontiers_remain(llm, monkeypatch):
    agent = hand_made_agent(llm)
    room_with_doors(agent.occ, 4)
    frontiers = agent.frontier_points()
    assert len(frontiers) == 4
    f, east = max(frontiers, key=lambda fp: fp[1][0])
    stand = approach_point(agent.occ, f, reachable_area(agent.occ, (5.0, 5.0)))
    pose = Pose2D(stand[0], stand[1], 0.0)
    agent.last_frontier, agent.last_value, agent.frontier_goal = east, 0.0, stand
    # the chosen (east) frontier is reached, and the next two turn out unreachable: the fourth is pursued
    real_step, calls = follower_module.PathFollower.step, []

    def step(self, pose_, target, radius=0.25):
        calls.append(target)
        if 1 < len(calls) <= 3:
            return FollowStep(None, UNREACHABLE)
        return real_step(self, pose_, target, radius)

    monkeypatch.setattr(follower_module.PathFollower, "step", step)
    action = agent._explore(pose)
    assert action != STOP and action is not None
    assert len(calls) == 4 and len(agent.bad_frontiers) == 3
    assert math.hypot(agent.bad_frontiers[0][0] - east[0], agent.bad_frontiers[0][1] - east[1]) < 1e-9
    monkeypatch.setattr(follower_module.PathFollower, "step", real_step)
    # every frontier given up: one more spin in place, then STOP
    agent.bad_frontiers += [p for _, p in frontiers]
    assert [agent._explore(pose) for _ in range(SPIN_TURNS)] == [TURN_LEFT] * SPIN_TURNS
    assert agent._explore(pose) == STOP
    # no frontier at all: STOP at once (VLFM's _explore)
    agent2 = hand_made_agent(llm)
    room_with_doors(agent2.occ, 0)
    assert agent2.frontier_points() == []
    assert agent2._explore(Pose2D(5.0, 5.0, 0.0)) == STOP


def wall_observation(distance: float, label: str = "book", confidence: float = 0.9):
    """A frame of a wall ``distance`` m ahead whose central pixels are one detected object."""
    depth = np.full((CAM.height, CAM.width), distance, np.float32)
    labels = np.full(depth.shape, -1, np.int16)
    labels[5:7, 7:9] = 0  # on the optical axis, at the camera's height
    det = {"caption": f"a red paper {label}", "label": label, "confidence": confidence, "box": (7, 5, 9, 7)}
    return {"depth": depth, "detections": (det,), "detection_labels": labels}


def test_detections_nearer_than_one_metre_are_ignored(llm):
    pose = Pose2D(5.0, 5.0, 0.0)
    agent = hand_made_agent(llm, ("book",))
    agent._look_for_target(wall_observation(0.9), pose)
    assert agent.objects == [] and agent.target is None
    agent._look_for_target(wall_observation(1.3), pose)
    assert agent.target == 0 and agent.objects[0][2] == 1
    # the nearest point of the object's points is the goal, within a pixel of 1.3 m ahead
    assert agent.target_point[0] == pytest.approx(6.3, abs=0.01) and abs(agent.target_point[1] - 5.0) < 0.1
    # a close sighting of the mapped object confirms it but adds no points
    n = len(agent.objects[0][1])
    agent._look_for_target(wall_observation(0.95), Pose2D(5.35, 5.0, 0.0))
    assert agent.objects[0][2] == 2 and len(agent.objects[0][1]) == n
    # below the detection threshold, or another category: nothing
    agent3 = hand_made_agent(llm, ("book",))
    agent3._look_for_target(wall_observation(2.0, confidence=agent3.detect_threshold - 0.01), pose)
    agent3._look_for_target(wall_observation(2.0, label="laptop"), pose)
    assert agent3.objects == []


def test_stops_within_vlfm_radius_of_the_nearest_target_point(llm):
    pose = Pose2D(5.0, 5.0, 0.0)
    agent = hand_made_agent(llm, ("book",))
    agent.occ.explored[:] = True
    agent.spin_left = 0
    for _ in range(2):
        agent._look_for_target(wall_observation(1.5), pose)
    assert agent.stop_radius == 0.9
    assert agent._go_to_target(pose) != STOP  # 1.5 m away: drive
    assert agent._go_to_target(Pose2D(5.65, 5.0, 0.0)) == STOP  # 0.85 m from the nearest point


# ---- real episodes -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def env():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # as the runner's workers do (OMP_NUM_THREADS=1); SBERT is 30x slower otherwise
    e = make_env("smoke-v0")
    yield e
    e.close()
    torch.set_num_threads(threads)


class Recorder(VLFMAgent):
    """Records what the agent was told and its explored area and actions per step."""

    def reset(self, start):
        self.starts = getattr(self, "starts", []) + [start]
        self.explored, self.actions = [], []
        super().reset(start)

    def act(self, observation):
        action = super().act(observation)
        self.explored.append(int(self.occ.explored.sum()))
        self.actions.append(action)
        return action


def single_goal(env, episode_id: str, goal_index: int):
    """The episode cut to one goal, started from the episode's start pose."""
    episode = env.unwrapped.episodes[episode_id]
    return dataclasses.replace(episode, goals=(dataclasses.replace(episode.goals[goal_index], index=0),))


def test_finds_a_semantic_goal_and_stops_inside_its_region(env):
    episode = single_goal(env, "scene_2/01", 1)  # "Where is a remote?"
    assert episode.goals[0].kind == "semantic"
    agent = Recorder()
    record = run_episode(env, agent, episode, seed=0)
    (goal,) = record.goals
    assert goal.success and goal.stop_called and goal.failure is None
    assert agent.categories == ("remote",)
    assert agent.actions[:SPIN_TURNS] == [TURN_LEFT] * SPIN_TURNS  # the 360 deg spin first
    assert goal.path_length > 0
    assert all(start.privileged is None for start in agent.starts)


def test_explores_beyond_its_spin_and_forgets_between_goals(env):
    episode = env.unwrapped.episodes["scene_2/00"]
    episode = dataclasses.replace(episode, goals=episode.goals[1:])  # a semantic, then a demand goal
    assert [g.kind for g in episode.goals] == ["semantic", "demand"]
    agent = Recorder()
    seen_maps = []
    steps_per_goal = []

    def on_step(env_, obs, info):
        if hasattr(agent, "occ") and (not seen_maps or seen_maps[-1] is not agent.occ):
            seen_maps.append(agent.occ)
            steps_per_goal.append(len(agent.explored))

    record = run_episode(env, agent, episode, seed=0, on_step=on_step)
    assert len(record.goals) == 2
    assert len(seen_maps) == 2  # a new map for the second goal: no memory between goals
    # the second goal's spin starts afresh
    first_of_second = steps_per_goal[1] - 1
    assert agent.actions[first_of_second : first_of_second + SPIN_TURNS] == [TURN_LEFT] * SPIN_TURNS
    explored = agent.explored[first_of_second:]
    after_spin = explored[SPIN_TURNS - 1]
    assert len(explored) > SPIN_TURNS + 20
    assert explored[-1] > 2 * after_spin  # it drove off and mapped well beyond its spin
    assert record.goals[1].path_length > 3.0
    assert all(start.privileged is None for start in agent.starts)
