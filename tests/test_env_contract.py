"""What users of OpenINNav-v0 rely on: gymnasium's contract, the goal sequence, failure causes,
the reward, and vector envs."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import InvalidAction, ResetNeeded
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker

from conftest import SHORT_STEPS
from openin_bench.env.nav_env import OpenINNavEnv
from openin_bench.env.reward import ObjectNavReward
from openin_bench.env.rollout import make_env
from openin_bench.env.suite import SuiteError, load_suite
from openin_bench.metrics import spl
from openin_bench.types import GoalRecord, Pose2D
from openin_bench.vocab import FORWARD_STEP_M, MOVE_FORWARD, STOP, TURN_LEFT, TURN_RIGHT, TURN_STEP_RAD


def wrappers(env) -> set[type]:
    found = set()
    while isinstance(env, gym.Wrapper):
        found.add(type(env))
        env = env.env
    return found


def test_make_env_is_gymnasium_make_of_the_registered_spec(env):
    assert env.spec is not None and env.spec.id == "OpenINNav-v0"
    assert {OrderEnforcing, PassiveEnvChecker} <= wrappers(env)


def test_the_wrappers_change_no_observation(env):
    bare = OpenINNavEnv("smoke-v0")
    traces = []
    for e in (env, bare):
        obs, _ = e.reset(seed=5, options={"episode": "scene_2/01"})
        traces.append([obs] + [e.step(a)[0] for a in (MOVE_FORWARD, TURN_LEFT, STOP)])
    bare.close()
    for wrapped, plain in zip(*traces):
        assert wrapped.keys() == plain.keys()
        for key in wrapped:
            if key in ("detections", "goal_detections"):
                assert [{k: np.asarray(v).tolist() for k, v in d.items()} for d in wrapped[key]] == [
                    {k: np.asarray(v).tolist() for k, v in d.items()} for d in plain[key]
                ]
            else:
                assert np.array_equal(wrapped[key], plain[key]), key


def test_state_exists_before_reset_and_step_before_reset_raises():
    bare = make_env("smoke-v0").unwrapped
    assert bare.episode is None and bare.records == [] and bare.goal is None
    with pytest.raises(ResetNeeded):
        bare.step(STOP)


def test_terminated_exactly_after_the_last_goal_then_reset_needed(env):
    episode = env.unwrapped.episodes["scene_1/00"]
    env.reset(seed=0, options={"episode": episode})
    flags = [env.step(STOP)[2] for _ in episode.goals]
    assert flags == [False] * (len(episode.goals) - 1) + [True]
    with pytest.raises(ResetNeeded):
        env.step(STOP)
    assert len(env.unwrapped.records) == len(episode.goals)  # nothing was added by the refused step


@pytest.mark.parametrize("action", [7, -1, 1.7, "1", None])
def test_an_action_outside_the_action_space_raises_and_counts_nothing(env, action):
    env.reset(seed=0, options={"episode": "scene_1/00"})
    pose = env.unwrapped.pose
    with pytest.raises(InvalidAction):
        env.step(action)
    assert env.unwrapped.goal.steps == 0 and env.unwrapped.pose == pose
    assert env.step(np.int64(MOVE_FORWARD))[4]["steps"] == 1  # numpy integers are actions too


@pytest.mark.parametrize(
    "options, message",
    [
        ({"episode": "scene_9/00"}, "unknown episode 'scene_9/00'"),
        ({"episode": "scene_1/00", "seed": 3}, "unknown option 'seed'"),
    ],
)
def test_a_bad_reset_raises_and_leaves_the_env_usable(env, options, message):
    env.reset(seed=0, options={"episode": "scene_1/01"})
    before = env.unwrapped.episode
    with pytest.raises((SuiteError, ValueError), match=message):
        env.reset(seed=0, options=options)
    assert env.unwrapped.episode is before
    obs, info = env.reset(seed=0, options={"episode": "scene_1/00"})
    assert info["episode_id"] == "scene_1/00"
    assert env.step(TURN_LEFT)[4]["steps"] == 1


def test_the_next_goal_starts_where_the_robot_stopped(env):
    env.reset(seed=0, options={"episode": "scene_2/00"})
    for action in (MOVE_FORWARD, TURN_LEFT, MOVE_FORWARD, MOVE_FORWARD):
        env.step(action)
    stopped_at = env.unwrapped.pose
    obs, *_ = env.step(STOP)
    first = env.unwrapped.records[0]
    assert first.end == stopped_at and env.unwrapped.goal.start == stopped_at
    assert env.unwrapped.goal.spec.index == 1 == obs["goal_index"]
    assert np.allclose(obs["pose"], [stopped_at.x, stopped_at.y, stopped_at.yaw], atol=1e-5)


def test_a_collided_move_counts_the_distance_actually_moved(env):
    env.reset(seed=0, options={"episode": "scene_1/00"})
    for _ in range(200):
        before, path = env.unwrapped.pose, env.unwrapped.goal.path_length
        info = env.step(MOVE_FORWARD)[4]
        if info["collided"]:
            break
    else:
        pytest.fail("walked 200 steps straight without touching anything")
    after = env.unwrapped.pose
    moved = math.hypot(after.x - before.x, after.y - before.y)
    assert moved < FORWARD_STEP_M
    assert info["path_length"] == pytest.approx(path + moved, abs=1e-9)


def test_stop_outside_the_region_and_away_from_distractors_is_stopped_elsewhere(env):
    for episode in env.unwrapped.episodes.values():
        env.reset(seed=0, options={"episode": episode})
        goal = env.unwrapped.goal
        iy, ix = env.unwrapped.w.grid.world_to_cell(goal.start.x, goal.start.y)
        if not goal.distractor_region[iy, ix]:
            break
    else:
        pytest.fail("every smoke start stands next to a distractor")
    assert not goal.inside(goal.start)
    env.step(STOP)
    record = env.unwrapped.records[0]
    assert (record.success, record.stop_called, record.failure, record.steps) == (False, True, "stopped_elsewhere", 1)


def test_a_target_in_view_but_no_stop_is_out_of_steps_at_the_step_limit(short_env):
    env = short_env
    env.reset(seed=0, options={"episode": "scene_1/00"})
    goal = env.unwrapped.goal
    target = next(o for o in env.unwrapped.episode.objects if o.id in goal.spec.target_ids)
    cells = np.argwhere(goal.region)
    grid = env.unwrapped.w.grid
    spots = [grid.cell_to_world(int(iy), int(ix)) for iy, ix in cells]
    x, y = min(spots, key=lambda p: abs(math.dist(p, target.position[:2]) - 0.8))
    facing = math.atan2(target.position[1] - y, target.position[0] - x)
    env.unwrapped.pose = Pose2D(x, y, facing - TURN_STEP_RAD)  # one left turn from facing it
    actions = [TURN_LEFT] + [TURN_RIGHT, TURN_LEFT] * SHORT_STEPS
    ended = [env.step(a)[4]["goal_ended"] for a in actions[:SHORT_STEPS]]
    assert ended == [False] * (SHORT_STEPS - 1) + [True]  # at the limit, not before
    record = env.unwrapped.records[0]
    assert (record.stop_called, record.failure, record.steps) == (False, "out_of_steps", SHORT_STEPS)


def test_a_goal_ended_by_the_limit_is_never_seen_exactly_when_no_target_came_into_view(short_env):
    env, outcomes = short_env, set()
    for episode in env.unwrapped.episodes.values():
        env.reset(seed=0, options={"episode": episode})
        env.unwrapped.pose = _facing_away(env)
        goal = env.unwrapped.goal
        for _ in range(SHORT_STEPS):
            env.step(TURN_LEFT)
        record = env.unwrapped.records[0]
        outcomes.add((goal.seen, record.failure))
        assert (record.stop_called, record.steps) == (False, SHORT_STEPS)
    assert (False, "never_seen") in outcomes
    assert outcomes <= {(False, "never_seen"), (True, "out_of_steps")}


def _facing_away(env) -> Pose2D:
    """The start pose turned away from the first goal's nearest target."""
    goal, start = env.unwrapped.goal, env.unwrapped.pose
    target = min(
        (o for o in env.unwrapped.episode.objects if o.id in goal.spec.target_ids),
        key=lambda o: math.dist(o.position[:2], (start.x, start.y)),
    )
    away = math.atan2(start.y - target.position[1], start.x - target.position[0])
    return Pose2D(start.x, start.y, away)


def test_the_reward_is_habitat_objectnav(env):
    env.reset(seed=0, options={"episode": "scene_1/00"})
    d0 = env.unwrapped.goal.distance(env.unwrapped.pose)
    _, reward, _, _, info = env.step(MOVE_FORWARD)
    d1 = info["distance_to_goal"]
    assert reward == pytest.approx(-0.01 + d0 - d1) and d1 != d0
    iy, ix = np.argwhere(env.unwrapped.goal.region)[0]
    env.unwrapped.pose = Pose2D(*env.unwrapped.w.grid.cell_to_world(int(iy), int(ix)), 0.0)
    _, reward, _, _, info = env.step(STOP)
    assert info["goal_success"] and info["distance_to_goal"] == 0.0
    assert reward == pytest.approx(-0.01 + d1 + 2.5)
    # the next goal's distance starts afresh: a turn on its first step costs the slack only
    assert env.step(TURN_LEFT)[1] == pytest.approx(-0.01)


def test_the_reward_can_be_turned_off():
    env = make_env("smoke-v0", reward=None)
    env.reset(seed=0, options={"episode": "scene_1/00"})
    assert {env.step(a)[1] for a in (MOVE_FORWARD, TURN_LEFT, STOP)} == {0.0}
    env.close()


def test_the_reward_constants_are_habitat_labs():
    assert (ObjectNavReward().success_reward, ObjectNavReward().slack_reward) == (2.5, -0.01)


def test_spl_with_l_0_and_p_above_0_is_s():
    here = Pose2D(0.0, 0.0, 0.0)
    for success in (True, False):
        record = GoalRecord(
            0, "semantic", "text", success, True, 4, 1.0, 0.0, None if success else "stopped_elsewhere", here, here
        )
        assert spl(record) == float(success)


def _short_env():
    return make_env(load_suite("smoke-v0").model_copy(update={"max_steps_per_goal": SHORT_STEPS}))


def test_async_vector_env_over_two_envs_steps():
    vec = gym.vector.AsyncVectorEnv([_short_env, _short_env], shared_memory=False, context="spawn")
    try:
        obs, infos = vec.reset(seed=[0, 1])
        assert obs["rgb"].shape[0] == 2 and list(infos["episode_id"]) == ["scene_1/00"] * 2
        for actions in ([MOVE_FORWARD, TURN_LEFT], [TURN_RIGHT, MOVE_FORWARD], [STOP, STOP]):
            obs, rewards, terminated, truncated, infos = vec.step(np.array(actions))
            assert rewards.shape == (2,) and np.isfinite(rewards).all() and not terminated.any()
        assert list(obs["goal_index"]) == [1, 1]
    finally:
        vec.close()
