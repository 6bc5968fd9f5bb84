"""The VLFM-like baseline: cone confidence and fusion math, and real smoke-v0 episodes
(160x120, the real SBERT) where it explores and finds a semantic goal."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import torch

from openin_bench.agents.base import TURN_LEFT
from openin_bench.agents.registry import baseline_configs, resolve_agents
from openin_bench.agents.vlfm import (
    DECISION_THRESHOLD,
    MIN_CONFIDENCE,
    SPIN_TURNS,
    VLFMAgent,
    cone_confidence,
    fuse,
    map_confidence,
)
from openin_bench.env.rollout import make_env, run_episode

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
    episode = env.episodes[episode_id]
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
    episode = env.episodes["scene_2/00"]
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
    assert agent.actions[first_of_second:first_of_second + SPIN_TURNS] == [TURN_LEFT] * SPIN_TURNS
    explored = agent.explored[first_of_second:]
    after_spin = explored[SPIN_TURNS - 1]
    assert len(explored) > SPIN_TURNS + 20
    assert explored[-1] > 2 * after_spin  # it drove off and mapped well beyond its spin
    assert record.goals[1].path_length > 3.0
    assert all(start.privileged is None for start in agent.starts)
