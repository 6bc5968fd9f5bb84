"""Run one agent through one episode: the loop every executor and CLI command shares."""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

from .. import ENV_ID
from ..agents.base import Agent, EpisodeStart
from ..types import Episode, EpisodeRecord
from .suite import SuiteConfig
from .survey import survey_for
from .tokens import opaque


def make_env(suite: SuiteConfig | str, **kwargs) -> gym.Env:
    """``OpenINNav-v0`` through ``gymnasium.make``: the registered spec with its order-enforcing
    and passive-checker wrappers; ``.unwrapped`` is the ``OpenINNavEnv``."""
    return gym.make(ENV_ID, suite=suite, **kwargs)


def run_episode(env: gym.Env, agent: Agent, episode: Episode | str, seed: int, on_step=None) -> EpisodeRecord:
    """Reset env and agent, step until the last goal ends, return the env's record.

    ``on_step(env, observation, info)`` is called with the unwrapped env after reset and after
    every step (videos). The time in ``agent.act`` adds to the env's ``times.act_s``.
    """
    base = env.unwrapped
    episode = base.episode_by(episode)
    env_seed, agent_seed = np.random.SeedSequence(seed).generate_state(2)
    obs, info = env.reset(seed=int(env_seed), options={"episode": episode})
    agent.reset(
        EpisodeStart(
            episode_token=opaque(episode.id),
            num_goals=len(episode.goals),
            camera=base.camera,
            max_steps_per_goal=base.suite.max_steps_per_goal,
            success_distance=base.suite.success_distance,
            rng=np.random.default_rng(int(agent_seed)),
            privileged=base.privileged_view() if agent.privileged else None,
        )
    )
    if agent.uses_survey:
        agent.prepare(survey_for(base))
    if on_step:
        on_step(base, obs, info)
    terminated = False
    times = base.times
    while not terminated:
        t_act = time.perf_counter()
        action = agent.act(obs)
        times.act_s += time.perf_counter() - t_act
        obs, _, terminated, _, info = env.step(action)
        if on_step:
            on_step(base, obs, info)
    return base.episode_record()
