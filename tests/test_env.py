"""OpenINNav-v0 on the smoke suite: gym API, determinism, scoring, privacy, survey."""

from __future__ import annotations

import re
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import openin_bench  # noqa: F401  (registers OpenINNav-v0)
from openin_bench.vocab import MOVE_FORWARD, STOP, TURN_LEFT
from openin_bench.agents.reference import OracleAgent, RandomAgent
from openin_bench.env.goal_state import footprint, goal_regions
from openin_bench.env.goal_view import render_goal_image
from openin_bench.env.rollout import run_episode
from openin_bench.env.survey import load_survey, survey_for
from openin_bench.metrics import mean_spl, success_rate
from openin_bench.sim.studio import BACKGROUND
from openin_bench.types import Pose2D


def test_registered_and_check_env_passes():
    env = gym.make("OpenINNav-v0", suite="smoke-v0")
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_same_seed_same_observations(env):
    episode = env.unwrapped.episodes["scene_1/00"]
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=3, options={"episode": episode})
        trace = [obs]
        for action in (MOVE_FORWARD, TURN_LEFT, MOVE_FORWARD):
            trace.append(env.step(action)[0])
        runs.append(trace)
    for a, b in zip(*runs):
        assert np.array_equal(a["rgb"], b["rgb"]) and np.array_equal(a["depth"], b["depth"])
        assert np.array_equal(a["detection_labels"], b["detection_labels"])
        assert detection_key(a) == detection_key(b)
    obs_other, _ = env.reset(seed=4, options={"episode": episode})
    assert detection_key(obs_other) != detection_key(runs[0][0])  # another seed, another noise draw


def detection_key(obs) -> list:
    return [(d["caption"], d["label"], float(d["confidence"]), tuple(d["box"])) for d in obs["detections"]]


def test_oracle_scores_sr_1_and_spl_095_on_smoke(env):
    records = [run_episode(env, OracleAgent(), ep, seed=0) for ep in env.unwrapped.episodes.values()]
    assert success_rate(records) == 1.0
    assert mean_spl(records) >= 0.95  # DESIGN.md section 4, against the any-angle l


def test_goal_regions_are_solved_once_per_goal_and_shared_by_agent_runs(env):
    """A second run on an episode starts each goal from the regions the first one solved, with
    its own start; they equal a fresh solve, and the records do not depend on which run solved them."""
    base = env.unwrapped
    episode = next(iter(base.episodes.values()))
    env.reset(seed=0, options={"episode": episode})
    base.w.goal_regions.clear()
    first = run_episode(env, OracleAgent(), episode, seed=0)
    stored = dict(base.w.goal_regions)
    assert sorted(stored) == [(episode.id, k) for k in range(len(episode.goals))]
    env.reset(seed=0, options={"episode": episode})
    assert base.goal.region is stored[(episode.id, 0)].region and base.goal.field is stored[(episode.id, 0)].field
    fresh = goal_regions(episode.goals[0], episode.objects, base.w.grid, base.suite.success_distance)
    assert np.array_equal(fresh.field, base.goal.field) and np.array_equal(fresh.region, base.goal.region)
    assert run_episode(env, OracleAgent(), episode, seed=0) == first
    base.w.goal_regions.clear()
    assert run_episode(env, OracleAgent(), episode, seed=0) == first


def test_random_agent_is_near_zero(env):
    records = [
        run_episode(env, RandomAgent(stop_prob=0.05), ep, seed=1) for ep in list(env.unwrapped.episodes.values())[:2]
    ]
    assert success_rate(records) <= 0.34


def test_stopping_next_to_a_distractor_fails_as_wrong_instance(env):
    for episode in env.unwrapped.episodes.values():
        env.reset(seed=0, options={"episode": episode})
        goal = env.unwrapped.goal
        spot = np.argwhere(goal.distractor_region & ~goal.region)
        if len(spot):
            break
    else:
        pytest.fail("no smoke goal has a same-category distractor")
    iy, ix = spot[len(spot) // 2]
    x, y = env.unwrapped.w.grid.cell_to_world(int(iy), int(ix))
    env.unwrapped.pose = Pose2D(x, y, 0.0)  # the agent walked up to the distractor
    _, _, _, _, info = env.step(STOP)
    assert info["goal_ended"] and not info["goal_success"]
    assert env.unwrapped.records[-1].failure == "wrong_instance"


def test_no_agent_visible_field_carries_a_ground_truth_id(env):
    episode = env.unwrapped.episodes["scene_2/00"]
    obs, info = env.reset(seed=0, options={"episode": episode})
    ids = {o.id for o in episode.objects} | {f.id for f in env.unwrapped.w.scene.furniture}
    id_like = re.compile(r"\b[of]\d+\b")
    for _ in range(6):
        assert set(obs) == set(env.observation_space.spaces)
        texts = (
            [obs["instruction"]] + [d["caption"] for d in obs["detections"]] + [d["label"] for d in obs["detections"]]
        )
        assert not any(id_like.search(t) for t in texts)
        assert not any(t in ids for t in texts)
        assert all(set(d) == {"caption", "label", "confidence", "box"} for d in obs["detections"])
        # the label image indexes this frame's list, not scene ids
        assert obs["detection_labels"].max() < max(1, len(obs["detections"]))
        obs = env.step(TURN_LEFT)[0]
    assert set(info) == {
        "episode_id",
        "goal_index",
        "distance_to_goal",
        "path_length",
        "steps",
        "stop_called",
        "collided",
        "goal_ended",
        "goal_success",
    }


def test_info_keys_are_the_same_every_step(env):
    _, info = env.reset(seed=0, options={"episode": env.unwrapped.episodes["scene_1/01"]})
    keys = set(info)
    for action in (MOVE_FORWARD, MOVE_FORWARD, TURN_LEFT, STOP):
        _, _, _, _, info = env.step(action)
        assert set(info) == keys


def test_image_goal_shows_the_target(env):
    for episode in env.unwrapped.episodes.values():
        goal = next((g for g in episode.goals if g.image_target_id), None)
        if goal is not None:
            break
    else:
        pytest.fail("smoke has no image goal")
    obs, _ = env.reset(seed=0, options={"episode": episode})
    for _ in range(goal.index):  # advance to that goal by stopping
        obs = env.step(STOP)[0]
    assert obs["has_goal_image"] == 1
    image, labels = obs["goal_image"], obs["goal_detection_labels"]
    background = (image == BACKGROUND).all(axis=2)
    # object-centric: the object on the neutral background, nothing of the room at the borders
    assert background[0].all() and background[-1].all() and background[:, 0].all() and background[:, -1].all()
    assert 0.01 < (~background).mean() < 0.6
    (det,) = obs["goal_detections"]
    target = next(o for o in episode.objects if o.id == goal.image_target_id)
    assert det["label"] in (
        target.category,
        "cup",
        "mug",
        "bowl",
        "bottle",
        "vase",
        "remote",
        "phone",
        "book",
        "laptop",
    )
    assert ((labels == 0) <= ~background).all() and (labels == 0).sum() == (~background).sum()
    assert env.unwrapped.w.grid.goal_region([footprint(target)], 1.0).any()


def test_goal_image_does_not_depend_on_where_the_target_stands(env):
    episode = next(e for e in env.unwrapped.episodes.values() if any(g.image_target_id for g in e.goals))
    goal = next(g for g in episode.goals if g.image_target_id)
    target = next(o for o in episode.objects if o.id == goal.image_target_id)
    moved = replace(
        target,
        position=(target.position[0] + 1.0, target.position[1] - 0.5, target.position[2] + 0.3),
        carrier_id="elsewhere",
    )
    here = render_goal_image(env.unwrapped.w, episode.objects, episode.id, target.id)
    there = render_goal_image(env.unwrapped.w, (moved,), episode.id, target.id)
    assert np.array_equal(here.rgb, there.rgb)


def test_survey_visits_every_room_and_is_cached(env, tmp_path, monkeypatch):
    monkeypatch.setenv("OPENIN_CACHE", str(tmp_path))
    env.reset(seed=0, options={"episode": env.unwrapped.episodes["scene_1/00"]})
    survey = survey_for(env.unwrapped)
    rooms = {env.unwrapped.w.scene.room_at(f.pose.x, f.pose.y).id for f in survey.frames}
    assert rooms == {r.id for r in env.unwrapped.w.scene.rooms}
    scene = env.unwrapped.w.scene
    assert len(survey.frames) == 12 * (len(scene.rooms) + len(scene.doors)) + len(scene.carriers)
    assert survey.frames[0].rgb.std() > 5
    assert sum(len(f.detections.items) for f in survey.frames) > len(survey.frames)
    (cached,) = list((tmp_path / "survey").glob("*.npz"))
    again = load_survey(cached)
    assert len(again.frames) == len(survey.frames)
    assert np.array_equal(again.frames[5].rgb, survey.frames[5].rgb)
    assert again.frames[5].detections.items == survey.frames[5].detections.items
    assert again.floor_plan == survey.floor_plan
    mtime = cached.stat().st_mtime_ns
    survey_for(env.unwrapped)
    assert cached.stat().st_mtime_ns == mtime  # second request loads, does not re-collect


def test_step_timers_count_every_step_and_split_it(short_env):
    """``env.times`` (read by ``bench agent``) counts each step once; render and detection are parts of it."""
    base = short_env.unwrapped
    short_env.reset(seed=0)
    before = replace(base.times)
    for _ in range(3):  # the short env's whole first goal
        short_env.step(TURN_LEFT)
    times = base.times
    assert times.steps - before.steps == 3
    render, detect, total = (getattr(times, k) - getattr(before, k) for k in ("render_s", "detect_s", "total_s"))
    assert render > 0 and detect > 0
    assert render + detect < total
