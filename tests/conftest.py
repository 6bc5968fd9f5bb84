"""Fixtures shared across test modules: the smoke suite's env, whole and with short goals; a
third-party agent plug-in."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from openin_bench.env.rollout import make_env
from openin_bench.env.suite import load_suite

# The tests' SBERT vectors live in memory only: a vector from an earlier session's disk cache would
# hide the model calls that tests count (tests/test_sbert_cache.py turns the disk cache on itself).
os.environ["OPENIN_SBERT_CACHE"] = "off"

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


GATED_MODULE = '''"""An agent for the stop tests: stops at once on every goal, but from the second episode of a
run on it first waits (at most ``WAIT_S``) for the file ``<gate>/open``, after writing
``<gate>/waiting-<pid>``: a run that is surely mid-job. Every process it runs in is named by a
``<gate>/worker-<pid>``."""

import os
import time
from pathlib import Path

from openin_bench.vocab import STOP

WAIT_S = 120.0  # a guard against a test that never opens the gate


class GatedAgent:
    """stops at once; from the second episode of a run on, waits for <gate>/open first"""

    name = "gated"
    privileged = False
    uses_survey = False

    def __init__(self, gate: str = "."):
        self.gate = Path(gate)

    def reset(self, start):
        (self.gate / f"worker-{os.getpid()}").touch()
        self.waits = _claim(self.gate) > 0

    def act(self, observation):
        if self.waits:
            (self.gate / f"waiting-{os.getpid()}").touch()
            deadline = time.monotonic() + WAIT_S
            while not (self.gate / "open").exists() and time.monotonic() < deadline:
                time.sleep(0.05)
            self.waits = False
        return STOP


def _claim(gate: Path) -> int:
    """The number of this episode in the run (across worker processes): the first free ``episode-<n>``."""
    n = 0
    while True:
        try:
            os.close(os.open(gate / f"episode-{n}", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
            return n
        except FileExistsError:
            n += 1
'''


def write_plugin(
    root: Path, module: str = "turner_plugin", source: str = PLUGIN_MODULE, agent: str = "turner:TurnerAgent"
) -> Path:
    """A distribution under ``root`` (``module``.py and its ``.dist-info``) declaring ``agent``
    (name:class of ``module``) in the entry-point group ``openin_bench.agents``; put ``root`` on the path."""
    name, cls = agent.split(":")
    info = root / f"{module}-0.1.dist-info"
    info.mkdir(parents=True)
    (root / f"{module}.py").write_text(source)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {module.replace('_', '-')}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[openin_bench.agents]\n{name} = {module}:{cls}\n")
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
