"""``bench agent``'s timing wrapper and replay (no rendering: a stand-in agent on hand-made observations)."""

from __future__ import annotations

import numpy as np
import pytest

from openin_bench.runner.bench_agent import Recording, ReplayMismatch, _Timed, replay_cpu_s


class _Counter:
    """Acts on what it sees: the parity of the observation's sum plus its step count; scribbles on the observation."""

    name, privileged, uses_survey = "counter", False, False

    def reset(self, start):
        self.steps = int(start["offset"])

    def act(self, observation):
        self.steps += 1
        action = (int(observation["x"].sum()) + self.steps) % 3
        observation["x"][:] = -1  # a careless agent: the recording must not change
        return action


def _record(episodes: int = 2) -> _Timed:
    timed = _Timed(_Counter(), record=True)
    for e in range(episodes):
        timed.reset({"offset": e})
        for k in range(5):
            timed.act({"x": np.arange(k + e, k + e + 4)})
    return timed


def test_timed_records_only_the_first_episode_and_times_every_step():
    timed = _record()
    assert timed.steps == 10
    assert timed.act_s >= 0 and timed.act_cpu_s >= 0
    rec = timed.recording
    assert rec.start == {"offset": 0} and len(rec.observations) == len(rec.actions) == 5
    assert rec.observations[2]["x"].tolist() == [2, 3, 4, 5]  # copied before the agent scribbled on it


def test_replay_reproduces_the_recorded_actions_and_leaves_the_recording_alone():
    rec = _record().recording
    before = [o["x"].copy() for o in rec.observations]
    for _ in range(2):
        assert replay_cpu_s(_Counter(), rec) >= 0.0
    assert all((o["x"] == b).all() for o, b in zip(rec.observations, before))


def test_replay_names_the_first_step_that_differs():
    rec = _record().recording
    wrong = Recording(rec.start, None, rec.observations, rec.actions[:3] + [(rec.actions[3] + 1) % 3] + rec.actions[4:])
    with pytest.raises(ReplayMismatch, match="step 3 of the replay"):
        replay_cpu_s(_Counter(), wrong)
