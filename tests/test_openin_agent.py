"""The OpenIN agent end to end on smoke-v0 (160x120): it finds goals, every variant runs, bad input
and language-model faults end goals or jobs cleanly."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from openin_bench.agents.base import EpisodeStart
from openin_bench.agents.registry import AgentConfig, baseline_configs, resolve_agents
from openin_bench.env.episodes import load_episodes
from openin_bench.env.rollout import make_env, run_episode
from openin_bench.env.suite import load_suite
from openin_bench.env.survey import survey_for
from openin_bench.llm.cache import ReplyCache
from openin_bench.perception.detector import Detections
from openin_bench.runner.jobs import Job, job_id
from openin_bench.runner.worker import Worker

VARIANTS = (
    "openin-no-update",
    "openin-strategy-random",
    "openin-strategy-llm",
    "openin-no-vlm",
    "openin-no-text",
    "openin-no-rgb",
)


@pytest.fixture(scope="module")
def smoke():
    suite = load_suite("smoke-v0")
    return suite, make_env(suite), {e.id: e for e in load_episodes(suite)}


@pytest.fixture(scope="module")
def short(smoke):
    """smoke-v0 with 25 steps per goal: every goal ends fast."""
    suite, _, episodes = smoke
    return make_env(suite.model_copy(update={"max_steps_per_goal": 25})), episodes


def drive(env, agent, episode, transform=lambda obs: obs, survey=None):
    """``run_episode`` with each observation passed through ``transform`` (and a survey of choice)."""
    obs, _ = env.reset(seed=0, options={"episode": episode})
    agent.reset(
        EpisodeStart(
            "t",
            len(episode.goals),
            env.unwrapped.camera,
            env.unwrapped.suite.max_steps_per_goal,
            env.unwrapped.suite.success_distance,
            np.random.default_rng(0),
        )
    )
    agent.prepare(survey or survey_for(env.unwrapped))
    done = False
    while not done:
        obs, _, done, _, _ = env.step(agent.act(transform(obs)))
    return env.unwrapped.episode_record()


def test_openin_finds_most_goals_of_a_smoke_episode(smoke):
    suite, _, episodes = smoke
    env = make_env(suite.model_copy(update={"max_steps_per_goal": 150}))  # the first goal's keys are never found
    record = run_episode(env, resolve_agents("openin")[0].build(), episodes["scene_1/00"], seed=0)
    assert [g.success for g in record.goals][1:] == [True, True]  # random finds none (reference run)
    assert all(g.stop_called and g.steps < 100 for g in record.goals[1:])


@pytest.mark.parametrize("label", VARIANTS)
def test_every_variant_runs_an_episode(short, label):
    env, episodes = short
    agent = baseline_configs()[label].build()
    record = run_episode(env, agent, episodes["scene_2/00"], seed=0)
    assert len(record.goals) == 3 and all(g.steps <= 25 for g in record.goals)
    if agent.strategy != "openin":  # only carriers: no candidate is ever kept
        assert agent.state.CT == {}


def test_a_blank_image_only_goal_still_ends(short):
    env, episodes = short

    def blank(obs):
        return {
            **obs,
            "instruction": "",
            "has_goal_image": 1,
            "goal_image": np.zeros_like(obs["goal_image"]),
            "goal_detections": (),
            "goal_detection_labels": np.full_like(obs["goal_detection_labels"], -1),
        }

    record = drive(env, resolve_agents("openin")[0].build(), episodes["scene_1/00"], blank)
    assert len(record.goals) == 3


def test_a_target_nothing_in_the_graph_resembles_still_ends(short):
    env, episodes = short
    record = drive(
        env,
        resolve_agents("openin")[0].build(),
        episodes["scene_1/01"],
        lambda obs: {**obs, "instruction": "Find the purple giraffe.", "has_goal_image": 0},
    )
    assert len(record.goals) == 3


def test_a_survey_without_carriers_stops_at_once(short):
    env, episodes = short
    env.reset(seed=0, options={"episode": episodes["scene_1/00"]})
    survey = survey_for(env.unwrapped)
    empty = Detections(np.full_like(survey.frames[0].detections.label_image, -1), ())
    bare = replace(
        survey, token=survey.token + "-bare", frames=tuple(replace(f, detections=empty) for f in survey.frames)
    )
    agent = resolve_agents("openin")[0].build()
    record = drive(env, agent, episodes["scene_1/00"], survey=bare)
    assert agent.crsg.carriers == () and all(g.stop_called and g.steps == 1 for g in record.goals)


def test_a_language_model_error_is_that_jobs_error(tmp_path, smoke):
    suite, _, episodes = smoke
    ReplyCache(tmp_path / "empty.sqlite")  # a replay cache with no replies: the first question misses
    config = AgentConfig(
        "openin-replay", "openin", {"llm": {"backend": "replay", "model": "m", "cache": str(tmp_path / "empty.sqlite")}}
    )
    episode = episodes["scene_1/00"]
    result = Worker("smoke-v0").run(
        Job(
            job_id(suite.name, suite.version, config.hash, episode.id, 0), suite.name, suite.version, config, episode, 0
        )
    )
    assert result["status"] == "error" and "CacheMissError" in result["error"]
