"""``bench agent``: per step, rendering, simulated detection, the env's bookkeeping and ``act``, on real episodes.

The agent is wrapped so that ``act``, ``reset`` and ``prepare`` are timed apart from the env; the
env's parts come from its own timers inside ``step``; the rest of the episode loop is
``env.rollout.run_episode`` unchanged. Means are over every step of the episodes run (the first
episode pays the per-process model loading in ``reset`` / ``prepare``, reported apart).
"""

from __future__ import annotations

import time

from ..agents.registry import resolve_agents
from ..env.episodes import load_episodes
from ..env.rollout import make_env, run_episode
from ..env.suite import load_suite

WARMUP_STEPS = 3  # steps per goal of the untimed warm-up episode: each goal's first act() runs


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


def bench_agent(agent: str, suite: str, episodes: int, width: int | None = None, height: int | None = None) -> dict:
    """Mean ms per step in rendering, simulated detection, the env's bookkeeping and ``act`` over the
    suite's first ``episodes`` episodes, at the suite's camera or ``width`` x ``height``.

    The env parts come from the env's own ``step`` timers (``OpenINNavEnv.times``); what lies
    outside steps and ``act`` (env resets, goal images, the survey, the gym wrappers, the agent's
    ``reset`` / ``prepare``) is reported in seconds, not per step. An untimed warm-up first plays
    the first episode with ``WARMUP_STEPS`` steps per goal, so the models an agent loads on its
    first ``act`` (once per process in a suite run) are not charged to the steps.
    """
    config = load_suite(suite)
    if width or height:
        size = {"width": width or config.camera.width, "height": height or config.camera.height}
        config = config.model_copy(update={"camera": config.camera.model_copy(update=size)})
    env = make_env(config)
    timed = _Timed(resolve_agents(agent)[0].build())
    chosen = sorted(load_episodes(config), key=lambda e: e.id)[:episodes]
    t0 = time.perf_counter()
    warm_env = make_env(config.model_copy(update={"max_steps_per_goal": WARMUP_STEPS}))
    run_episode(warm_env, timed.agent, chosen[0], seed=0)
    warm_env.close()
    warmup_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    for episode in chosen:
        run_episode(env, timed, episode, seed=0)
    total = time.perf_counter() - t0
    times = env.unwrapped.times
    env.close()
    steps = max(timed.steps, 1)
    per_step = lambda seconds: 1000 * seconds / steps  # noqa: E731
    render_ms, detect_ms = per_step(times.render_s), per_step(times.detect_s)
    env_ms = per_step(times.total_s)
    act_ms = per_step(timed.act_s)
    return {
        "agent": agent,
        "suite": suite,
        "resolution": f"{config.camera.width}x{config.camera.height}",
        "episodes": len(chosen),
        "steps": timed.steps,
        "render_ms": render_ms,
        "detect_ms": detect_ms,
        "bookkeeping_ms": env_ms - render_ms - detect_ms,
        "act_ms": act_ms,
        "env_step_ms": env_ms,
        "act_over_env": act_ms / env_ms if env_ms > 0 else float("nan"),
        "act_over_render": act_ms / render_ms if render_ms > 0 else float("nan"),
        "warmup_s": warmup_s,
        "setup_s": timed.setup_s,
        "outside_steps_s": total - times.total_s - timed.act_s - timed.setup_s,
    }
