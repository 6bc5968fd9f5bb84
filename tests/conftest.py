"""Fixtures shared across test modules: the smoke suite's env, whole and with short goals; a
third-party agent plug-in."""

from __future__ import annotations

import os
from pathlib import Path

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


PLUGIN_MODULE = '''"""A third-party agent for the tests: turns left ``turns`` times per goal, then stops."""

from openin_bench.vocab import STOP, TURN_LEFT


class TurnerAgent:
    """turns left a few times per goal, then stops"""

    name = "turner"
    privileged = False
    uses_survey = False

    def __init__(self, turns: int = 1):
        self.turns = turns

    def reset(self, start):
        self.goal, self.done = -1, 0

    def act(self, observation):
        if observation["goal_index"] != self.goal:
            self.goal, self.done = int(observation["goal_index"]), 0
        self.done += 1
        return TURN_LEFT if self.done <= self.turns else STOP
'''


def write_plugin(root: Path) -> Path:
    """A distribution ``turner-plugin`` under ``root`` (its module and ``.dist-info``) declaring the
    agent ``turner`` in the entry-point group ``openin_bench.agents``; put ``root`` on the path."""
    info = root / "turner_plugin-0.1.dist-info"
    info.mkdir(parents=True)
    (root / "turner_plugin.py").write_text(PLUGIN_MODULE)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: turner-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[openin_bench.agents]\nturner = turner_plugin:TurnerAgent\n")
    return root


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """The plug-in on ``sys.path`` (and ``PYTHONPATH`` for subprocesses), the registry reloaded."""
    from openin_bench.agents import registry

    root = write_plugin(tmp_path / "site")
    monkeypatch.syspath_prepend(str(root))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(root), os.environ.get("PYTHONPATH")])))
    registry._factories.cache_clear()
    registry.params_model.cache_clear()
    yield root
    registry._factories.cache_clear()
    registry.params_model.cache_clear()
