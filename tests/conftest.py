"""Fixtures shared across test modules: the smoke suite's env, whole and with short goals."""

from __future__ import annotations

import pytest

from openin_bench.env.rollout import make_env
from openin_bench.env.suite import load_suite

SHORT_STEPS = 3  # steps per goal of ``short_env``: enough to reach every ending, quick to play


@pytest.fixture(scope="session")
def env():
    """``OpenINNav-v0`` on smoke-v0 through ``gymnasium.make`` (500 steps per goal)."""
    e = make_env("smoke-v0")
    yield e
    e.close()


@pytest.fixture(scope="session")
def short_env():
    """The same env with ``SHORT_STEPS`` steps per goal."""
    e = make_env(load_suite("smoke-v0").model_copy(update={"max_steps_per_goal": SHORT_STEPS}))
    yield e
    e.close()

