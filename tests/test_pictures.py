"""Agents' pictures of their state: the video frame's layout (no black quarter, detections on the
view, the agent's panel), the baselines' pictures, the per-goal PNGs of a run and the report."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from test_runner_fixtures import record, write_run

from openin_bench.agents import reference
from openin_bench.agents.ofm import OFMAgent, _Channel
from openin_bench.agents.registry import AgentConfig
from openin_bench.agents.vlfm import VLFMAgent
from openin_bench.codec import decode
from openin_bench.nav.mapping import OccupancyMap
from openin_bench.runner.jobs import make_jobs
from openin_bench.runner.pictures import GoalPictures, picture_path, save_pictures, saved_pictures
from openin_bench.types import CameraConfig, EpisodeRecord, Pose2D
from openin_bench.viz import video as video_module
from openin_bench.viz.report import write_report
from openin_bench.viz.video import NEUTRAL, EpisodeVideo, compose_frame

CAM = CameraConfig(width=16, height=12)
GREY = 120


def observation(detections=(), goal_image=False, pose=(5.0, 5.0, 0.0)) -> dict:
    rgb = np.full((120, 160, 3), GREY, np.uint8)
    return {
        "rgb": rgb,
        "goal_image": np.full_like(rgb, 200) if goal_image else np.zeros_like(rgb),
        "has_goal_image": int(goal_image),
        "instruction": "the red mug on the shelf",
        "goal_index": 0,
        "detections": tuple(detections),
        "pose": np.array(pose, np.float32),
    }


MAP = np.full((480, 520, 3), 250, np.uint8)


def test_text_only_goal_frame_has_no_black_quarter():
    frame = compose_frame(observation(), MAP, goal_text="goal 1/3: the red mug on the shelf")
    assert frame.shape[0] % 16 == 0 and frame.shape[1] % 16 == 0
    h, w = frame.shape[0] // 2, frame.shape[1] // 2
    for quarter in (frame[:h, :w], frame[h:, :w], frame[:h, w:], frame[h:, w:]):
        assert quarter.max() > 0
    goal_panel = frame[240:480, :320]  # below the 2x view: the goal's text on the neutral panel
    assert (goal_panel == NEUTRAL).all(axis=2).mean() > 0.8 and (goal_panel < 100).any()  # text drawn


def test_detections_are_drawn_on_the_view():
    det = {"caption": "a red mug", "label": "mug", "confidence": np.float32(0.87), "box": np.array([40, 50, 80, 90])}
    plain = compose_frame(observation(), MAP)
    drawn = compose_frame(observation([det]), MAP)
    changed = (drawn != plain).any(axis=2)
    # the outline at 2x: x 80..159, y 100..179 (the box's x1 / y1 exclusive)
    assert changed[100, 80:160].mean() > 0.9 and changed[100:180, 80].all() and changed[100:180, 159].all()
    assert not changed[130:150, 100:140].any()  # the inside stays the view
    assert not changed[0:60, 200:320].any()  # and so does the rest of it
    assert changed[86:100, 80:160].any()  # the caption and confidence above the box


class FakeWriter:
    def __init__(self):
        self.frames = []

    def append_data(self, frame):
        self.frames.append(frame)

    def close(self):
        pass


class PicturingAgent:
    def __init__(self):
        self.asked = []

    def state_picture(self, obs):
        self.asked.append(obs)
        return np.tile(np.array([0, 255, 0], np.uint8), (300, 200, 1))


def fake_env():
    spec = SimpleNamespace(instruction="the red mug", index=0)
    return SimpleNamespace(goal=SimpleNamespace(spec=spec), episode=SimpleNamespace(goals=(spec, spec)))


def record_video(monkeypatch, tmp_path, agent, observations):
    writer = FakeWriter()
    monkeypatch.setattr(video_module.imageio, "get_writer", lambda *a, **k: writer)
    monkeypatch.setattr(EpisodeVideo, "_truth_map", lambda self, env, info: MAP)
    recorder = EpisodeVideo(tmp_path / "ep.mp4", agent=agent)
    for obs in observations:
        recorder(fake_env(), obs, {"distance_to_goal": 1.0})
    recorder.close()
    return writer.frames


def test_an_agent_offering_a_picture_gets_it_into_the_video_frame(monkeypatch, tmp_path):
    agent = PicturingAgent()
    first, second = observation(), observation(goal_image=True)
    frames = record_video(monkeypatch, tmp_path, agent, [first, second])
    assert frames[0].shape == frames[1].shape
    green = lambda f: ((f[..., 0] == 0) & (f[..., 1] == 255) & (f[..., 2] == 0)).sum()  # noqa: E731
    assert green(frames[0]) == 0  # before the agent's first act: an empty panel
    assert green(frames[1]) > 0.5 * 480 * 320  # the 300x200 picture fitted into the 480 px panel
    assert agent.asked == [first]  # drawn for the observation its action answered
    plain = record_video(monkeypatch, tmp_path, reference.RandomAgent(), [first, second])
    assert plain[1].shape[1] < frames[1].shape[1] and green(plain[1]) == 0  # no picture, no panel


def hand_made_vlfm() -> VLFMAgent:
    agent = VLFMAgent()
    agent.camera, agent.hfov = CAM, math.radians(CAM.hfov_deg)
    agent.goal_index, agent.steps = 0, 3
    pose = Pose2D(5.0, 5.0, 0.0)
    agent._init_goal(pose, ("book",))
    agent.occ = OccupancyMap(CAM, pose, size=10.0)
    agent.value = np.zeros(agent.occ.shape, np.float32)
    agent.confidence = np.zeros(agent.occ.shape, np.float32)
    agent.occ.explored[60:140, 60:140] = True
    agent.occ.obstacle[60:140, 60] = True
    return agent


def test_vlfm_picture_shows_its_value_map():
    agent = hand_made_vlfm()
    obs = observation()
    blank = agent.state_picture(obs)
    agent.value[80:120, 100:130], agent.confidence[80:120, 100:130] = 0.7, 0.9
    valued = agent.state_picture(obs)
    assert valued.dtype == np.uint8 and valued.ndim == 3 and valued.shape[0] == 480
    assert blank.shape == valued.shape and (valued != blank).any(axis=2).mean() > 0.05
    assert VLFMAgent().state_picture(obs) is None  # before its first goal


def test_ofm_picture_shows_its_semantic_grid():
    agent = OFMAgent()
    agent.reset(SimpleNamespace(camera=CAM))
    agent.occ = OccupancyMap(CAM, Pose2D(5.0, 5.0, 0.0), size=10.0)
    agent.occ.explored[60:140, 60:140] = True
    agent._begin_goal(0, "")
    agent.targets = ("mug",)
    obs = observation()
    blank = agent.state_picture(obs)
    ch = _Channel()
    ch.add(np.array([r * 200 + c for r in range(95, 105) for c in range(95, 105)]), np.ones(100, int), None)
    agent.semantic["mug"] = ch
    mapped = agent.state_picture(obs)
    red = lambda f: ((f[..., 0] > 200) & (f[..., 1] < 60) & (f[..., 2] < 110)).sum()  # noqa: E731
    assert red(mapped) > red(blank) + 100


def test_goal_pictures_are_taken_at_each_goal_end_from_the_observation_acted_on():
    agent = PicturingAgent()
    pictures = GoalPictures(agent)
    obs = [observation(pose=(float(k), 0.0, 0.0)) for k in range(4)]
    pictures(None, obs[0], {"goal_ended": False})  # reset
    pictures(None, obs[1], {"goal_ended": False, "goal_index": 0})
    pictures(None, obs[2], {"goal_ended": True, "goal_index": 0})
    pictures(None, obs[3], {"goal_ended": True, "goal_index": 1})
    assert [o["pose"][0] for o in agent.asked] == [1.0, 2.0]
    assert sorted(pictures.pngs) == [0, 1] and all(p[:8] == b"\x89PNG\r\n\x1a\n" for p in pictures.pngs.values())
    assert pictures.error is None


def test_jobs_of_the_first_episode_per_scene_save_pictures():
    from openin_bench.env.episodes import load_episodes
    from openin_bench.env.suite import load_suite

    episodes = load_episodes(load_suite("smoke-v0"))
    agent = AgentConfig("random", "random", {})
    jobs = make_jobs("smoke-v0", 1, episodes, [agent], 0, pictures_per_scene=1)
    assert sorted(j.episode.id for j in jobs if j.pictures) == ["scene_1/00", "scene_2/00"]
    none = make_jobs("smoke-v0", 1, episodes, [agent], 0)
    assert [j.id for j in none] == [j.id for j in jobs] and not any(j.pictures for j in none)


def test_worker_returns_pictures_and_the_same_record(monkeypatch):
    """A real smoke-v0 episode: the pictures come back per goal and the record is unchanged."""
    from openin_bench.env.episodes import load_episodes
    from openin_bench.env.suite import load_suite
    from openin_bench.runner.worker import Worker

    monkeypatch.setattr(
        reference.RandomAgent, "state_picture", lambda self, obs: np.full((40, 60, 3), 7, np.uint8), raising=False
    )
    suite = load_suite("smoke-v0")
    episode = next(e for e in load_episodes(suite) if e.id == "scene_1/00")
    agent = AgentConfig("random", "random", {"stop_prob": 0.3})
    (with_pics,) = make_jobs(suite.name, suite.version, [episode], [agent], 0, pictures_per_scene=1)
    (without,) = make_jobs(suite.name, suite.version, [episode], [agent], 0)
    worker = Worker("smoke-v0")
    try:
        a, b = worker.run(with_pics), worker.run(without)
    finally:
        worker.close()
    assert a["status"] == b["status"] == "ok", a.get("error")
    assert decode(EpisodeRecord, a["record"]) == decode(EpisodeRecord, b["record"])
    assert sorted(a["pictures"]) == list(range(len(episode.goals))) and "pictures" not in b


def test_report_shows_the_saved_pictures_beside_the_maps(tmp_path):
    agent, other = AgentConfig("random", "random", {}), AgentConfig("oracle", "oracle", {})
    run = write_run(
        tmp_path / "run",
        [
            (agent, "scene_1/00", record("scene_1/00", [True, False]), False),
            (other, "scene_1/00", record("scene_1/00", [True, True]), True),
        ],
    )
    image = np.zeros((50, 80, 3), np.uint8)
    image[:, :40] = (255, 0, 0)
    from openin_bench.runner.pictures import encode_png

    save_pictures(run, "random", "scene_1/00", {0: encode_png(image), 1: encode_png(image)})
    assert sorted(saved_pictures(run, "random", "scene_1/00")) == [0, 1]
    assert picture_path(run, "random", "scene_1/00", 1).exists()
    out = tmp_path / "site" / "report.html"
    page = write_report(run, out).read_text()
    shown = [s for s in page.split("<img")[1:] if "state after goal" in s]
    assert len(shown) == 2 and all("random state after goal" in s for s in shown)
    src = shown[0].split("src='")[1].split("'")[0]
    assert (out.parent / src).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "oracle state after goal" not in page


@pytest.mark.parametrize("size", [(480, 300), (200, 900)])
def test_picture_panels_keep_one_frame_size(size):
    pic = np.full((*size, 3), 90, np.uint8)
    a = compose_frame(observation(), MAP, pic)
    b = compose_frame(observation(), MAP, None)
    assert a.shape == b.shape
