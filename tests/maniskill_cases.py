"""openin_bench.maniskill: the scene builder against the benchmark's renderer; OpenINNav-MS-v0 with its oracle.

Similarity of the same camera pose, ManiSkill nav camera vs ``sim.renderer`` (both SAPIEN's
minimal shader, the same meshes, materials, lights and intrinsics): instance ids agree on
>= 99.5 % of pixels, depth within 1 cm on >= 99.5 %, RGB within 2 levels on >= 99 % of pixels
and by <= 1 level on average. Measured here at the start of scene_1/00: every pixel equal
(with ManiSkill's stock minimal pack, one of 19,200 differed); Fetch's body stays out of the view.
"""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
from mani_skill.utils.registration import REGISTERED_ENVS
from mani_skill.utils.scene_builder.registration import REGISTERED_SCENE_BUILDERS

import openin_bench.maniskill as oms
from openin_bench import metrics
from openin_bench.env.episodes import load_episodes, scene_by_id
from openin_bench.env.suite import load_suite
from openin_bench.maniskill.scene_builder import ROBOT_Z
from openin_bench.sim import SceneRenderer
from openin_bench.sim.renderer import sapien_pose
from openin_bench.types import Pose2D

SUITE = load_suite("smoke-v0")
EPISODES = {e.id: e for e in load_episodes(SUITE)}
# a smoke episode cut to its first two goals (the oracle test's length)
SMOKE = replace(EPISODES["scene_1/00"], goals=EPISODES["scene_1/00"].goals[:2])


@pytest.fixture(scope="module")
def env():
    env = gym.make("OpenINNav-MS-v0", suite=SUITE, episode=SMOKE, obs_mode="state", render_backend="cpu")
    yield env
    env.close()


def _teleport(env, pose: Pose2D) -> None:
    env.unwrapped.agent.robot.set_pose(sapien_pose((pose.x, pose.y, ROBOT_Z), pose.yaw))


def _looking_at_target(env) -> Pose2D:
    """A goal-region cell next to the current goal's first target, facing it."""
    u = env.unwrapped
    target = next(o for o in u.episode.objects if o.id in u.goal.spec.target_ids)
    cells = np.argwhere(u.goal.region)
    xy = (cells[:, ::-1] + 0.5) * u.grid.resolution
    x, y = xy[np.argmin(np.hypot(*(xy - target.position[:2]).T))]
    return Pose2D(float(x), float(y), math.atan2(target.position[1] - y, target.position[0] - x))


def _assert_same_view(env, renderer: SceneRenderer, pose: Pose2D) -> set[str]:
    _teleport(env, pose)
    ms = env.unwrapped.frame()
    bench = renderer.render(ms.pose)
    assert ms.ids == bench.ids
    assert (ms.instance == bench.instance).mean() >= 0.995
    assert (np.abs(ms.depth - bench.depth) <= 0.01).mean() >= 0.995
    diff = np.abs(ms.rgb.astype(int) - bench.rgb.astype(int))
    assert (diff.max(axis=-1) <= 2).mean() >= 0.99 and diff.mean() <= 1.0
    return {bench.ids[i] for i in np.unique(bench.instance) if i >= 0}


def test_the_core_harness_never_imports_maniskill():
    code = (
        "import sys, openin_bench.cli, openin_bench.runner.worker, openin_bench.env.rollout; "
        "print([m for m in sys.modules if m.startswith(('mani_skill', 'openin_bench.maniskill'))])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_registered_with_maniskill():
    assert REGISTERED_SCENE_BUILDERS["OpenIN"].scene_builder_cls is oms.OpenINSceneBuilder
    assert REGISTERED_ENVS["OpenINNav-MS-v0"].cls is oms.OpenINNavMSEnv
    # ManiSkill's own scene env builds a committed home through the registry, Fetch at a navigable start
    env = gym.make(
        "SceneManipulation-v1",
        scene_builder_cls="OpenIN",
        robot_uids="fetch",
        build_config_idxs=[1],
        obs_mode="state",
        render_backend="cpu",
    )
    env.reset(seed=0)
    builder = env.unwrapped.scene_builder
    home = scene_by_id("scene_2")
    assert builder.home == home
    assert builder.ids == tuple(f.id for f in home.furniture) + tuple(o.id for o in home.objects)
    x, y = env.unwrapped.agent.robot.pose.p[0, :2].tolist()
    assert builder.grid.is_navigable(x, y) and home.room_at(x, y) == home.rooms[0]
    env.close()


def test_dynamic_small_objects_rest_on_their_carriers():
    env = gym.make(
        "OpenINNav-MS-v0", suite=SUITE, episode=SMOKE, small_objects="dynamic", obs_mode="state", render_backend="cpu"
    )
    env.reset(seed=0)
    u = env.unwrapped
    assert {a.px_body_type for a in u.scene_builder.objects.values()} == {"dynamic"}
    assert u.scene_builder.movable_objects == u.scene_builder.objects
    for _ in range(40):  # 2 s of simulated time
        env.step(u.make_action())
    for o in SMOKE.objects:
        assert np.linalg.norm(u.scene_builder.objects[o.id].pose.p[0].numpy() - o.position) < 0.01, o.id
    env.close()


def test_scene_builder_matches_the_benchmark_renderer(env):
    u = env.unwrapped
    home = scene_by_id(SMOKE.scene_id)
    builder = u.scene_builder
    assert builder.home == home.with_objects(SMOKE.objects)
    # the same actors, one per furniture piece and small object, at the same poses
    assert builder.ids == tuple(f.id for f in home.furniture) + tuple(o.id for o in SMOKE.objects)
    for f in home.furniture:
        pose = builder.furniture[f.id].pose
        assert (
            np.allclose(pose.p[0].numpy(), (*f.center, 0.0), atol=1e-5)
            and builder.furniture[f.id].px_body_type == "static"
        )
    for o in SMOKE.objects:
        actor, want = builder.objects[o.id], sapien_pose(o.position, o.yaw)
        assert np.allclose(actor.pose.p[0].numpy(), want.p, atol=1e-5)
        assert np.allclose(np.abs(actor.pose.q[0].numpy() @ want.q), 1.0, atol=1e-5)
        assert actor.px_body_type == "kinematic"
    # the same pictures from the same camera poses (segmentation ids, depth, colours)
    renderer = SceneRenderer(home.with_objects(SMOKE.objects), u.camera)
    seen = _assert_same_view(env, renderer, u.pose)
    seen |= _assert_same_view(env, renderer, _looking_at_target(env))
    assert seen & set(u.goal.spec.target_ids) and any(i.startswith("f") for i in seen)


def test_oracle_succeeds_with_the_harness_metrics(env):
    env.reset(seed=0, options={"episode": SMOKE})
    oracle = oms.OracleDriver(env)
    u = env.unwrapped
    rewards, terminated, info = 0.0, False, {}
    while not terminated:
        _, reward, terminated, truncated, info = env.step(oracle.act())
        rewards += float(reward)
        assert not truncated
    assert bool(info["success"]) and not bool(info["fail"]) and rewards == 2.0
    record = u.episode_record()
    assert [g.index for g in record.goals] == [0, 1] and all(g.success and g.failure is None for g in record.goals)
    for g in record.goals:
        # the physical path is never shorter than SPL's any-angle l (up to the half-cell start offset)
        assert g.path_length >= g.shortest_length - 0.05 and g.steps < u.max_steps_per_goal
    summary = metrics.summarize([record])
    assert summary["SR"] == 1.0 and summary["Tasks_SR(2)"] == 1.0 and summary["SPL"] >= 0.8


def test_reset_to_another_episode_rebuilds_its_relocated_home(env):
    episode = EPISODES["scene_2/01"]
    _, info = env.reset(seed=0, options={"episode": "scene_2/01"})
    u = env.unwrapped
    assert info["reconfigure"] and u.episode == episode
    assert u.scene_builder.home == scene_by_id("scene_2").with_objects(episode.objects)
    assert u.goal.spec == episode.goals[0] and math.dist((u.pose.x, u.pose.y), (episode.start.x, episode.start.y)) < 0.3
