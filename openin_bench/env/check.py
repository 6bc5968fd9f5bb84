"""``check_agent``: what gymnasium's ``check_env`` is to an env, for an agent.

It checks the ``Agent`` protocol (``agents.base``: the attributes' types, ``reset`` and ``act``,
``prepare`` when ``uses_survey``), then runs one short episode (a few steps per goal) through the env, whose contract
catches actions outside the action space.
"""

from __future__ import annotations

import gymnasium as gym
from gymnasium.error import InvalidAction

from ..agents.base import Agent
from ..types import Episode, EpisodeRecord
from .rollout import make_env, run_episode
from .suite import load_suite

CHECK_SUITE = "smoke-v0"
CHECK_STEPS_PER_GOAL = 4


class AgentCheckError(ValueError):
    """An agent that breaks the protocol; the message is one line naming it."""


def protocol_problems(agent) -> list[str]:
    """What ``agent`` lacks of the ``Agent`` protocol, one phrase each (empty: nothing)."""
    problems = []
    for attr, kind in (("name", str), ("privileged", bool), ("uses_survey", bool)):
        value = getattr(agent, attr, None)
        if not isinstance(value, kind):
            problems.append(f"{attr} must be a {kind.__name__}, got {value!r}")
    methods = ("reset", "act") + (("prepare",) if getattr(agent, "uses_survey", False) is True else ())
    problems += [f"no {m}() method" for m in methods if not callable(getattr(agent, m, None))]
    return problems


def check_agent(agent: Agent, env: gym.Env | None = None, episode: Episode | str | None = None) -> EpisodeRecord:
    """Check ``agent`` and run it through one episode (default: smoke-v0's first, at
    ``CHECK_STEPS_PER_GOAL`` steps per goal); ``AgentCheckError`` names what is wrong."""
    who = f"agent {getattr(agent, 'name', type(agent).__name__)!s}"
    problems = protocol_problems(agent)
    if problems:
        raise AgentCheckError(f"{who}: {'; '.join(problems)}")
    own = env is None
    if own:
        env = make_env(load_suite(CHECK_SUITE).model_copy(update={"max_steps_per_goal": CHECK_STEPS_PER_GOAL}))
    try:
        return run_episode(env, agent, episode, seed=0)
    except InvalidAction as e:
        raise AgentCheckError(f"{who}: {e}") from None
    finally:
        if own:
            env.close()
