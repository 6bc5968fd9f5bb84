"""Run one agent through one episode: the loop every executor and CLI command shares."""

from __future__ import annotations

import numpy as np

from ..agents.base import EpisodeStart
from ..types import Episode, EpisodeRecord
from .nav_env import OpenINNavEnv
from .suite import SuiteConfig
from .survey import survey_for
from .tokens import opaque


def make_env(suite: SuiteConfig | str) -> OpenINNavEnv:
    return OpenINNavEnv(suite)


def run_episode(env: OpenINNavEnv, agent, episode: Episode, seed: int, on_step=None) -> EpisodeRecord:
    """Reset env and agent, step until the last goal ends, return the env's record.

    ``on_step(env, observation, info)`` is called after reset and after every step (videos).
    """
    env_seed, agent_seed = np.random.SeedSequence(seed).generate_state(2)
    obs, info = env.reset(seed=int(env_seed), options={"episode": episode})
    agent.reset(EpisodeStart(
        episode_token=opaque(episode.id), num_goals=len(episode.goals), camera=env.camera,
        max_steps_per_goal=env.suite.max_steps_per_goal, success_distance=env.suite.success_distance,
        rng=np.random.default_rng(int(agent_seed)),
        privileged=env.privileged_view() if agent.privileged else None,
    ))
    if agent.uses_survey:
        agent.prepare(survey_for(env))
    if on_step:
        on_step(env, obs, info)
    terminated = False
    while not terminated:
        obs, _, terminated, _, info = env.step(agent.act(obs))
        if on_step:
            on_step(env, obs, info)
    return env.episode_record()
