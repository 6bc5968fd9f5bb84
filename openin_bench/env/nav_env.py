"""``OpenINNav-v0``: long-sequence instance navigation among relocated everyday objects.

One episode holds 4-5 goals. ``stop`` ends the current goal (success only inside its goal
region, DESIGN.md section 4); ``max_steps_per_goal`` steps also end it (failed); the next goal
starts where the robot stands; the episode terminates after the last goal. Observations are
what a robot has (RGB-D, localised pose, instruction, goal image, simulated detections);
``info`` carries raw facts with the same keys every step; metrics come later from records.
The reward is Habitat's ObjectNav reward (``env.reward``), or 0 with ``reward=None``.

The contract is gymnasium's: ``step`` before ``reset`` or after the last goal raises
``ResetNeeded``, an action outside the action space raises ``InvalidAction``, and a ``reset``
with an unknown episode or option raises before it changes anything.
"""

from __future__ import annotations

import math
import string
import time
import zlib
from dataclasses import dataclass, replace

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import InvalidAction, ResetNeeded

from ..vocab import ACTIONS, FORWARD_STEP_M, MAX_GOALS, MOVE_FORWARD, STOP, TURN_LEFT, TURN_RIGHT, TURN_STEP_RAD
from ..nav.lattice import plan_moves
from ..perception.detector import Detections, DetectorNoise, FrontEnd, detect
from ..perception.pixel_stats import row_runs
from ..types import Episode, EpisodeRecord, Frame, Pose2D
from .episodes import load_episodes, scene_by_id
from .goal_state import GoalState, goal_regions, start_goal
from .front_end import front_end
from .goal_view import render_goal_image
from .reward import ObjectNavReward
from .suite import SuiteConfig, SuiteError, load_suite
from .world import World

RESET_OPTIONS = ("episode",)
MAX_DETECTIONS = 256
CHARSET = string.ascii_letters + string.digits + string.punctuation + " "


@dataclass
class StepTimes:
    """Seconds spent inside ``step`` since the env was made: in total, rendering and simulated
    detection (the rest is the env's bookkeeping); and in the agent's ``act`` between steps, which
    ``rollout.run_episode`` adds. ``perf_counter`` accumulators, read by ``bench agent`` and by the
    workers of ``run suite`` (each job's share, ``runner.worker``)."""

    steps: int = 0
    total_s: float = 0.0
    render_s: float = 0.0
    detect_s: float = 0.0
    act_s: float = 0.0


class OpenINNavEnv(gym.Env):
    """The benchmark environment. ``reset(options={"episode": Episode | id})`` picks the episode
    (default: the suite's first); ``reward`` scores each step (None: always 0)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        suite: str | SuiteConfig = "smoke-v0",
        render_mode: str | None = None,
        reward: ObjectNavReward | None = ObjectNavReward(),
    ):
        self.suite = load_suite(suite) if isinstance(suite, str) else suite
        self.reward = reward
        self.camera = self.suite.camera.config()
        self.noise = replace(DetectorNoise(), **self.suite.detector.params)
        self.render_mode = render_mode
        self._episodes: dict[str, Episode] | None = None
        self._no_goal_detections = Detections(np.full((self.camera.height, self.camera.width), -1, np.int16), ())
        self._world: World | None = None
        # the episode in progress, set by reset: until then (and after its last goal) step raises
        self.episode: Episode | None = None
        self.w: World | None = None
        self.pose: Pose2D | None = None
        self.records: list = []
        self.goal: GoalState | None = None
        self._front = self._noise_rng = self._frame = self._runs = self._goal_image = None
        self._distance = math.inf  # distance_to_goal after the last step (the reward's "before")
        self.times = StepTimes()
        self._detect_s = 0.0  # the last _observe's detection time
        h, w = self.camera.height, self.camera.width
        self.action_space = spaces.Discrete(len(ACTIONS))
        self.observation_space = spaces.Dict(
            {
                "rgb": spaces.Box(0, 255, (h, w, 3), np.uint8),
                "depth": spaces.Box(0.0, self.camera.far, (h, w), np.float32),
                "pose": spaces.Box(-1e4, 1e4, (3,), np.float32),
                "instruction": spaces.Text(max_length=256, min_length=0, charset=CHARSET),
                "goal_image": spaces.Box(0, 255, (h, w, 3), np.uint8),
                "has_goal_image": spaces.Discrete(2),
                "goal_index": spaces.Discrete(MAX_GOALS),
                "detection_labels": spaces.Box(-1, MAX_DETECTIONS - 1, (h, w), np.int16),
                "detections": _detections_space(h, w),
                "goal_detection_labels": spaces.Box(-1, MAX_DETECTIONS - 1, (h, w), np.int16),
                "goal_detections": _detections_space(h, w),
            }
        )

    # ---------------------------------------------------------------- episodes and scenes

    @property
    def episodes(self) -> dict[str, Episode]:
        if self._episodes is None:
            self._episodes = {e.id: e for e in load_episodes(self.suite)}
        return self._episodes

    def episode_by(self, ref: Episode | str | None) -> Episode:
        """An episode given as itself, by id, or None for the suite's first; a one-line error otherwise."""
        if ref is None:
            return next(iter(self.episodes.values()))
        if isinstance(ref, Episode):
            return ref
        if isinstance(ref, str) and ref in self.episodes:
            return self.episodes[ref]
        raise SuiteError(
            f"unknown episode {ref!r} in suite {self.suite.name}; first ones: {', '.join(list(self.episodes)[:5])}"
        )

    def world(self, scene_id: str) -> World:
        """The current scene's world, rebuilt only when the scene changes."""
        if self._world is None or self._world.scene.id != scene_id:
            self._world = None  # release the old SAPIEN scene before building the next
            self._world = World.build(scene_by_id(scene_id), self.camera)
        return self._world

    # ---------------------------------------------------------------- gym API

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        unknown = sorted(set(options or {}) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(f"reset: unknown option {unknown[0]!r} (allowed: {', '.join(RESET_OPTIONS)})")
        episode = self.episode_by((options or {}).get("episode"))
        super().reset(seed=seed)
        self.episode = episode
        self.w = self.world(episode.scene_id)
        self.w.renderer.set_objects(episode.objects)
        self._front = front_end(self.w.scene, episode.objects, self.camera)
        noise_seed = int(self.np_random.integers(2**62))
        self._noise_rng = np.random.default_rng(np.random.SeedSequence([noise_seed, zlib.crc32(episode.id.encode())]))
        self.pose = episode.start
        self.records = []
        self._see(self.w.renderer.render(self.pose))
        self._begin_goal(0)
        return self._observe(), self._info(collided=False, ended=False, success=False)

    def step(self, action):
        if self.episode is None or len(self.records) == len(self.episode.goals):
            raise ResetNeeded("step after the episode's last goal (or before reset): call reset")
        if not (type(action) is int and 0 <= action < self.action_space.n or self.action_space.contains(action)):
            raise InvalidAction(
                f"action {action!r} is not in {self.action_space}: "
                f"{', '.join(f'{i} {name}' for i, name in enumerate(ACTIONS))}"
            )
        t_start = time.perf_counter()
        action = int(action)
        goal = self.goal
        collided = False
        if action == MOVE_FORWARD:
            new, collided = self.w.grid.move(self.pose, FORWARD_STEP_M)
            goal.path_length += math.hypot(new.x - self.pose.x, new.y - self.pose.y)
            self.pose = new
            goal.trajectory.append((round(new.x, 3), round(new.y, 3)))
        elif action in (TURN_LEFT, TURN_RIGHT):
            turn = TURN_STEP_RAD if action == TURN_LEFT else -TURN_STEP_RAD
            self.pose = Pose2D(self.pose.x, self.pose.y, (self.pose.yaw + turn) % (2 * math.pi))
        goal.steps += 1
        stop = action == STOP
        t_render = time.perf_counter()
        frame = self.w.renderer.render(self.pose)
        render_s = time.perf_counter() - t_render
        self._see(frame)
        ended = stop or goal.steps >= self.suite.max_steps_per_goal
        info = self._info(collided=collided, ended=ended, success=False, stop=stop)
        success = False
        if ended:
            record = goal.finish(self.pose, stop)
            self.records.append(record)
            info["goal_success"] = success = record.success
        reward = self._reward(info["distance_to_goal"], success)
        if not ended:
            goal.observe(self._frame.ids, self._runs)
        elif len(self.records) < len(self.episode.goals):
            self._begin_goal(len(self.records))
        terminated = len(self.records) == len(self.episode.goals)
        observation = self._observe()
        times = self.times
        times.steps += 1
        times.total_s += time.perf_counter() - t_start
        times.render_s += render_s
        times.detect_s += self._detect_s
        return observation, reward, terminated, False, info

    def render(self):
        return self._frame.rgb if self.render_mode == "rgb_array" else None

    def close(self):
        self._world = None

    # ---------------------------------------------------------------- harness-side state

    def _see(self, frame: Frame) -> None:
        """The view now: the frame and its instance runs, read once for the goal's bookkeeping and the detector."""
        self._frame, self._runs = frame, row_runs(frame.instance)

    def _begin_goal(self, index: int) -> None:
        spec = self.episode.goals[index]
        key = (self.episode.id, index)
        if key not in self.w.goal_regions:  # once per goal and worker, not per agent run
            self.w.goal_regions[key] = goal_regions(
                spec, self.episode.objects, self.w.grid, self.suite.success_distance
            )
        self.goal: GoalState = start_goal(spec, self.w.goal_regions[key], self.w.grid, self.pose)
        self.goal.observe(self._frame.ids, self._runs)
        self._distance = self.goal.distance(self.pose)
        self._goal_image: tuple[Frame, Detections] | None = None
        if spec.image_target_id:
            key = (self.episode.id, spec.image_target_id)
            if key not in self.w.goal_images:  # once per image goal and worker, not per agent run
                frame = render_goal_image(self.w, self.episode.objects, *key)
                self.w.goal_images[key] = (frame, self._goal_detections(frame))
            self._goal_image = self.w.goal_images[key]

    def _reward(self, distance: float, success: bool) -> float:
        """The step's reward from the distance before and after it (0 without a reward model)."""
        before, self._distance = self._distance, distance
        return 0.0 if self.reward is None else self.reward(before, distance, success)

    def _info(self, collided: bool, ended: bool, success: bool, stop: bool = False) -> dict:
        return {
            "episode_id": self.episode.id,
            "goal_index": self.goal.spec.index,
            "distance_to_goal": self.goal.distance(self.pose),
            "path_length": self.goal.path_length,
            "steps": self.goal.steps,
            "stop_called": stop,
            "collided": collided,
            "goal_ended": ended,
            "goal_success": success,
        }

    def _goal_detections(self, frame: Frame) -> Detections:
        """The goal image through the same simulated front end and noise (seeded per image)."""
        target = next(o for o in self.episode.objects if o.id == frame.ids[0])
        facts = replace(self._front.facts[target.id], position=(0.0, 0.0, target.size[2] / 2))
        rng = np.random.default_rng(zlib.crc32(f"{self.episode.id}/{target.id}".encode()))
        return detect(frame, FrontEnd({target.id: facts}, self.camera), rng, self.noise)

    def _observe(self) -> dict:
        frame: Frame = self._frame
        t_detect = time.perf_counter()
        detections = detect(frame, self._front, self._noise_rng, self.noise, self._runs)
        self._detect_s = time.perf_counter() - t_detect
        spec = self.goal.spec
        goal_frame, goal_dets = self._goal_image or (None, self._no_goal_detections)
        return {
            "rgb": frame.rgb,
            "depth": frame.depth,
            "pose": np.array([self.pose.x, self.pose.y, self.pose.yaw], np.float32),
            "instruction": spec.instruction,
            # fresh arrays every step: gymnasium forbids observations that share data
            "goal_image": np.zeros_like(frame.rgb) if goal_frame is None else goal_frame.rgb.copy(),
            "has_goal_image": int(goal_frame is not None),
            "goal_index": spec.index,
            "detection_labels": detections.label_image,
            "detections": _detection_dicts(detections),
            "goal_detection_labels": goal_dets.label_image.copy(),
            "goal_detections": _detection_dicts(goal_dets),
        }

    def episode_record(self) -> EpisodeRecord:
        return EpisodeRecord(episode_id=self.episode.id, scene_id=self.episode.scene_id, goals=tuple(self.records))

    def privileged_view(self) -> "PrivilegedView":
        return PrivilegedView(self)


def _detections_space(h: int, w: int) -> spaces.Sequence:
    return spaces.Sequence(
        spaces.Dict(
            {
                "caption": spaces.Text(max_length=128, min_length=0, charset=CHARSET),
                "label": spaces.Text(max_length=64, min_length=0, charset=CHARSET),
                "confidence": spaces.Box(0.0, 1.0, (), np.float32),
                "box": spaces.Box(0, max(h, w), (4,), np.int32),
            }
        )
    )


def _detection_dicts(detections: Detections) -> tuple[dict, ...]:
    return tuple(
        {
            "caption": d.caption,
            "label": d.label,
            "confidence": np.array(d.confidence, np.float32),
            "box": np.array(d.box, np.int32),
        }
        for d in detections.items[:MAX_DETECTIONS]
    )


class PrivilegedView:
    """Ground truth for privileged reference agents (the oracle): never given to others."""

    def __init__(self, env: OpenINNavEnv):
        self._env = env

    def pose(self) -> Pose2D:
        return self._env.pose

    def inside_goal_region(self) -> bool:
        return self._env.goal.inside(self._env.pose)

    def plan_moves(self) -> list[int] | None:
        """Fewest 0.25 m moves (heading indices, k * 30 deg) from here into the goal region."""
        env = self._env
        grid = env.w.grid
        return plan_moves(
            grid.navigable,
            grid.resolution,
            (env.pose.x, env.pose.y),
            env.goal.region,
            FORWARD_STEP_M,
            env.suite.max_steps_per_goal,
        )
