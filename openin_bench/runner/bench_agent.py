"""``bench agent``: per step, rendering, simulated detection, the env's bookkeeping and ``act``, on real episodes.

The agent is wrapped so that ``act``, ``reset`` and ``prepare`` are timed apart from the env; the
env's parts come from its own timers inside ``step``; the rest of the episode loop is
``env.rollout.run_episode`` unchanged. Means are over every step of the episodes run (the first
episode pays the per-process model loading in ``reset`` / ``prepare``, reported apart). ``act`` is
timed twice: wall time and the calling thread's CPU time (``time.thread_time``), the number that
means something on a machine shared with other work.

A replay (``replays`` > 0) records what the agent got in the first timed episode (its start, survey
and every observation, copied) and the actions it chose, then times ``act`` alone on that recording,
``replays`` times with a fresh agent each: no rendering in between, every action checked against
the recording (``ReplayMismatch`` otherwise).
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field

from ..agents.registry import resolve_agents
from ..env.episodes import load_episodes
from ..env.rollout import make_env, run_episode
from ..env.suite import load_suite

WARMUP_STEPS = 3  # steps per goal of the untimed warm-up episode: each goal's first act() runs


class ReplayMismatch(RuntimeError):
    """An agent replayed on a recording chose another action than when it was recorded."""


@dataclass
class Recording:
    """One episode as an agent saw it: its start, survey (None unless it uses one), observations, actions."""

    start: object = None
    survey: object = None
    observations: list = field(default_factory=list)
    actions: list = field(default_factory=list)


class _Timed:
    """The agent with timers around ``act``, ``reset`` and ``prepare``; records its first episode when
    ``record`` is set."""

    def __init__(self, agent, record: bool = False):
        self.agent = agent
        self.name, self.privileged, self.uses_survey = agent.name, agent.privileged, agent.uses_survey
        self.act_s = self.act_cpu_s = self.setup_s = 0.0
        self.steps = 0
        self.recording = Recording() if record else None
        self._episodes = 0

    def _recording_now(self) -> bool:
        return self.recording is not None and self._episodes == 1

    def reset(self, start):
        self._episodes += 1
        if self._recording_now():
            self.recording.start = copy.deepcopy(start)
        t = time.perf_counter()
        self.agent.reset(start)
        self.setup_s += time.perf_counter() - t

    def prepare(self, survey):
        if self._recording_now():
            self.recording.survey = copy.deepcopy(survey)
        t = time.perf_counter()
        self.agent.prepare(survey)
        self.setup_s += time.perf_counter() - t

    def act(self, observation):
        if self._recording_now():
            self.recording.observations.append(copy.deepcopy(observation))
        t, c = time.perf_counter(), time.thread_time()
        action = self.agent.act(observation)
        self.act_cpu_s += time.thread_time() - c
        self.act_s += time.perf_counter() - t
        self.steps += 1
        if self._recording_now():
            self.recording.actions.append(action)
        return action


def replay_cpu_s(agent, recording: Recording) -> float:
    """Thread CPU seconds of ``agent``'s ``act`` calls over ``recording`` (reset on a copy of its start,
    prepared on a copy of its survey); raises ``ReplayMismatch`` at the first action that differs."""
    agent.reset(copy.deepcopy(recording.start))
    if agent.uses_survey:
        agent.prepare(copy.deepcopy(recording.survey))
    total = 0.0
    for step, (observation, expected) in enumerate(zip(recording.observations, recording.actions)):
        observation = copy.deepcopy(observation)  # the recording stays as it was, whatever act does
        c = time.thread_time()
        action = agent.act(observation)
        total += time.thread_time() - c
        if action != expected:
            raise ReplayMismatch(f"{agent.name}: step {step} of the replay chose {action}, recorded {expected}")
    return total


def bench_agent(
    agent: str, suite: str, episodes: int, width: int | None = None, height: int | None = None, replays: int = 0
) -> dict:
    """Mean ms per step in rendering, simulated detection, the env's bookkeeping and ``act`` (wall and
    thread CPU) over the suite's first ``episodes`` episodes, at the suite's camera or ``width`` x ``height``;
    with ``replays``, also ``act``'s CPU ms per step replayed on the first episode (mean and best of them).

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
    spec = resolve_agents(agent)[0]
    timed = _Timed(spec.build(), record=replays > 0)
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
    result = {
        "agent": agent,
        "suite": suite,
        "resolution": f"{config.camera.width}x{config.camera.height}",
        "episodes": len(chosen),
        "steps": timed.steps,
        "render_ms": render_ms,
        "detect_ms": detect_ms,
        "bookkeeping_ms": env_ms - render_ms - detect_ms,
        "act_ms": act_ms,
        "act_cpu_ms": per_step(timed.act_cpu_s),
        "env_step_ms": env_ms,
        "act_over_env": act_ms / env_ms if env_ms > 0 else float("nan"),
        "act_over_render": act_ms / render_ms if render_ms > 0 else float("nan"),
        "warmup_s": warmup_s,
        "setup_s": timed.setup_s,
        "outside_steps_s": total - times.total_s - timed.act_s - timed.setup_s,
    }
    if replays > 0:
        recording = timed.recording
        runs = [1000 * replay_cpu_s(spec.build(), recording) / len(recording.actions) for _ in range(replays)]
        result.update(
            replay_steps=len(recording.actions), replay_cpu_ms=sum(runs) / len(runs), replay_cpu_ms_best=min(runs)
        )
    return result
