"""``bench agent``: what an agent's ``act`` costs per step beside the env's step, on real episodes.

The agent is wrapped so that ``act`` and ``prepare`` are timed apart from the env; the rest of
the episode loop is ``env.rollout.run_episode`` unchanged. Means are over every step of the
episodes run (the first episode pays the per-process model loading in ``reset`` / ``prepare``,
reported apart).
"""

from __future__ import annotations

import time

from ..agents.registry import resolve_agents
from ..env.episodes import load_episodes
from ..env.rollout import make_env, run_episode
from ..env.suite import load_suite


class _Timed:
    """The agent with timers around ``act``, ``reset`` and ``prepare``."""

    def __init__(self, agent):
        self.agent = agent
        self.name, self.privileged, self.uses_survey = agent.name, agent.privileged, agent.uses_survey
        self.act_s = self.setup_s = 0.0
        self.steps = 0

    def reset(self, start):
        t = time.perf_counter()
        self.agent.reset(start)
        self.setup_s += time.perf_counter() - t

    def prepare(self, survey):
        t = time.perf_counter()
        self.agent.prepare(survey)
        self.setup_s += time.perf_counter() - t

    def act(self, observation):
        t = time.perf_counter()
        action = self.agent.act(observation)
        self.act_s += time.perf_counter() - t
        self.steps += 1
        return action


def bench_agent(agent: str, suite: str, episodes: int) -> dict:
    """Mean ms per step of ``act`` and of the rest (env step and rendering) over ``episodes`` episodes."""
    config = load_suite(suite)
    env = make_env(config)
    timed = _Timed(resolve_agents(agent)[0].build())
    chosen = sorted(load_episodes(config), key=lambda e: e.id)[:episodes]
    t0 = time.perf_counter()
    for episode in chosen:
        run_episode(env, timed, episode, seed=0)
    total = time.perf_counter() - t0
    env.close()
    steps = max(timed.steps, 1)
    env_ms = 1000 * (total - timed.act_s - timed.setup_s) / steps
    act_ms = 1000 * timed.act_s / steps
    return {
        "agent": agent,
        "suite": suite,
        "resolution": f"{config.camera.width}x{config.camera.height}",
        "episodes": len(chosen),
        "steps": timed.steps,
        "act_ms": act_ms,
        "env_step_ms": env_ms,
        "act_over_env": act_ms / env_ms if env_ms > 0 else float("nan"),
        "setup_s": timed.setup_s,
    }
