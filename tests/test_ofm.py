"""The OpenFMNav-like ``ofm`` agent: threshold gating of the semantic grid, memory across goals,
a deterministic success on smoke-v0, fewer mapped cells at higher thresholds, no privileged data."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from openin_bench.agents.base import ACTIONS, EpisodeStart
from openin_bench.agents.ofm import OFMAgent
from openin_bench.agents.registry import BASELINES_DIR, AgentConfig
from openin_bench.env.rollout import make_env, run_episode
from openin_bench.llm import make_language_model
from openin_bench.types import CameraConfig

EPISODE = "scene_1/01"  # goal 3 ("Go to a laptop.") succeeds at tau 0.4 with seed 0


def start(camera: CameraConfig, privileged=None) -> EpisodeStart:
    return EpisodeStart(episode_token="t", num_goals=2, camera=camera, max_steps_per_goal=500,
                        success_distance=1.0, rng=np.random.default_rng(0), privileged=privileged)


def detection(label: str, confidence: float) -> dict:
    return {"caption": f"a red {label}", "label": label, "confidence": np.array(confidence, np.float32),
            "box": np.zeros(4, np.int32)}


def test_detection_below_threshold_never_enters_the_semantic_grid():
    cam = CameraConfig(width=32, height=24)
    depth = np.full((cam.height, cam.width), 2.0, np.float32)
    labels = np.full((cam.height, cam.width), -1, np.int16)
    labels[8:14, 4:10] = 0  # a "mug" at 0.5 (below tau 0.55)
    labels[8:14, 20:26] = 1  # a "cup" at 0.6 (above)
    obs = {"depth": depth, "pose": np.array([1.0, 2.0, 0.0], np.float32), "instruction": "", "goal_index": 0,
           "detection_labels": labels, "detections": (detection("mug", 0.5), detection("cup", 0.6))}
    agent = OFMAgent(threshold=0.55)
    agent.reset(start(cam))
    agent.act(obs)  # an image-only (empty) instruction: no LLM needed
    assert "mug" not in agent.semantic and not agent.channel("mug").any()
    cup = agent.channel("cup")
    assert cup.any()
    xs, ys = agent.occ.cell_to_world(*np.nonzero(cup))
    assert np.all(np.abs(xs - 3.0) < 0.1)  # 2 m ahead of the robot at x = 1, facing +x
    assert np.all(ys < 2.0)  # right half of the image: the robot's right is -y
    lower = OFMAgent(threshold=0.4)
    lower.reset(start(cam))
    lower.act(obs)
    assert lower.channel("mug").any() and lower.channel("cup").any()


@pytest.fixture(scope="module")
def llm():
    return make_language_model(None)


@pytest.fixture(scope="module")
def env():
    return make_env("smoke-v0")


@pytest.fixture(scope="module")
def run(env, llm):
    """The tau 0.4 agent on one smoke episode, seed 0: record, mapped cells at each goal's first
    step (before it acts) and the observations of the first 40 steps."""
    agent = OFMAgent(threshold=0.4, llm=llm)
    at_goal_start, frames = {}, []
    act = agent.act

    def spy(obs):
        if obs["goal_index"] not in at_goal_start:
            at_goal_start[int(obs["goal_index"])] = agent.mapped_cells()
        if len(frames) < 40:
            frames.append(obs)
        return act(obs)

    agent.act = spy
    record = run_episode(env, agent, env.episodes[EPISODE], seed=0)
    return record, at_goal_start, frames


def test_stops_inside_the_goal_region_for_a_goal(run):
    record, _, _ = run
    assert record.goals[2].success and record.goals[2].stop_called
    assert record.goals[2].steps < 500


def test_semantic_memory_is_kept_across_goals(run):
    record, at_goal_start, _ = run
    assert len(record.goals) == 3
    assert at_goal_start[0] == 0
    assert 0 < at_goal_start[1] <= at_goal_start[2]


def test_higher_threshold_maps_fewer_cells_on_the_same_frames(run, env):
    _, _, frames = run
    cells = {}
    for tau in (0.4, 0.55, 0.7):
        agent = OFMAgent(threshold=tau)
        agent.reset(start(env.camera))
        for obs in frames:
            agent.act({**obs, "instruction": ""})  # the same frames; no LLM
        cells[tau] = agent.mapped_cells()
    assert cells[0.4] > cells[0.7] > 0
    assert cells[0.4] >= cells[0.55] >= cells[0.7]


class Forbidden:
    def __getattr__(self, name):
        raise AssertionError(f"the ofm agent read privileged data ({name})")


def test_never_reads_privileged_data(env, llm):
    agent = OFMAgent(llm=llm)
    assert (agent.name, agent.privileged, agent.uses_survey) == ("ofm", False, False)
    episode = env.episodes["scene_2/00"]
    obs, _ = env.reset(seed=1, options={"episode": episode})
    agent.reset(start(env.camera, privileged=Forbidden()))
    for _ in range(30):
        action = agent.act(obs)
        assert 0 <= action < len(ACTIONS)
        obs, _, terminated, _, _ = env.step(action)
        if terminated:
            break


def test_three_baseline_configs():
    for tau in ("0.4", "0.55", "0.7"):
        data = yaml.safe_load((BASELINES_DIR / f"ofm-{tau}.yaml").read_text())
        assert data == {"agent": "ofm", "params": {"threshold": float(tau)}}
        agent = AgentConfig(f"ofm-{tau}", data["agent"], data["params"]).build()
        assert isinstance(agent, OFMAgent) and agent.threshold == float(tau)
