"""``OpenINNav-MS-v0``: one episode of a suite in ManiSkill, a Fetch driving through its goal sequence.

The home is the episode's relocated scene built by ``OpenINSceneBuilder``; the robot is Fetch
(its URDF and meshes ship in the mani-skill wheel) without its own two cameras, carrying the
benchmark's camera on its base instead (``CameraConfig`` of the suite: 0.88 m, HFOV 79 deg, as
intrinsics, and the harness's minimal shader pack without the BRDF lookup table, ``sim.shaders``,
so the pixels match ``sim.renderer`` and the first frame skips minutes of lavapipe work). Scoring is the harness's: goal regions,
distance to goal, the any-angle shortest length and the ``GoalRecord`` of each goal come from
``env.goal_state`` (``goal_regions``, ``start_goal``, ``GoalState.finish``) on the benchmark's NavGrid, so
``metrics.summarize([env.episode_record()])`` gives the same SR and SPL definitions.

Action: the controller's action (default ``pd_joint_delta_pos``: arm 7, gripper 1, body 3, base 2 =
forward and turn velocity, normalised to [-1, 1] of 1 m/s and 3.14 rad/s) followed by a stop flag
(> 0 calls ``stop``). A goal ends on stop or after ``max_steps_per_goal`` control steps (default
the suite's limit times ``STEPS_PER_MOVE``: a 0.25 m move at top speed takes 5 steps at 20 Hz);
the episode terminates after the last goal (``success`` if every goal succeeded, else ``fail``).

CPU notes (each a ManiSkill 3.0.1 code line): one env per process on the CPU sim backend
(``envs/sapien_env.py`` line 249 raises "Cannot set the sim backend to 'cpu' and have multiple
environments"); pass ``render_backend="cpu"`` without CUDA (``envs/utils/system/backend.py`` line
95 otherwise warns and falls back); BaseEnv's default lights are skipped as ``SceneManipulationEnv.
_load_lighting`` does (``envs/scenes/base_env.py`` line 107) since the minimal shader truncates
extra directional lights; Fetch's head and hand cameras are dropped (``OpenINFetch``) because on
lavapipe every camera costs a render per step. ``agents/base_agent.py`` line 328 calls
``np.isnan`` on a torch tensor and warns with NumPy 2 (harmless).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import sapien
import torch
from gymnasium import spaces
from mani_skill.agents.registration import register_agent
from mani_skill.agents.robots.fetch import Fetch
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.render.shaders import PREBUILT_SHADER_CONFIGS
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils.registration import register_env

from ..env.episodes import load_episodes, scene_by_id
from ..env.goal_state import GoalState, goal_regions, start_goal
from ..env.nav_env import MAX_GOALS
from ..env.suite import SuiteConfig, load_suite
from ..nav.navgrid import NavGrid
from ..perception.pixel_stats import row_runs
from ..sim.shaders import minimal_shader_dir
from ..types import Episode, EpisodeRecord, Frame, Pose2D
from .scene_builder import ROBOT_Z, OpenINSceneBuilder

STEPS_PER_MOVE = 5
CAMERA_UID = "nav_camera"
PICTURE_FORMATS = (
    ("Color", "r8g8b8a8unorm"),
    ("ColorRaw", "r8g8b8a8unorm"),
    ("PositionSegmentation", "r16g16b16a16sint"),
)
DEFAULT_GOAL_STEPS = SuiteConfig.model_fields["max_steps_per_goal"].default * STEPS_PER_MOVE


@register_agent()
class OpenINFetch(Fetch):
    """ManiSkill's Fetch without its head and hand cameras (two renders a step the task does not read)."""

    uid = "openin_fetch"

    @property
    def _sensor_configs(self):
        return []


def yaw_of(q) -> float:
    """Heading about +z of a (w, x, y, z) quaternion."""
    w, x, y, z = (float(v) for v in q)
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


@register_env("OpenINNav-MS-v0", max_episode_steps=MAX_GOALS * DEFAULT_GOAL_STEPS)
class OpenINNavMSEnv(BaseEnv):
    """``reset(options={"episode": id | Episode})`` picks the episode (a new one rebuilds the scene)."""

    SUPPORTED_ROBOTS = ["openin_fetch"]
    SUPPORTED_REWARD_MODES = ["sparse", "none"]
    agent: OpenINFetch

    def __init__(
        self,
        *args,
        suite: str | SuiteConfig = "smoke-v0",
        episode: str | Episode | None = None,
        small_objects: str = "kinematic",
        max_steps_per_goal: int | None = None,
        robot_uids: str = "openin_fetch",
        **kwargs,
    ):
        self.suite = load_suite(suite) if isinstance(suite, str) else suite
        self.camera = self.suite.camera.config()
        self.episodes = {e.id: e for e in load_episodes(self.suite)}
        self.episode = self._resolve(episode)
        self.max_steps_per_goal = max_steps_per_goal or self.suite.max_steps_per_goal * STEPS_PER_MOVE
        self.scene_builder = OpenINSceneBuilder(self, small_objects=small_objects)
        self._stop = False
        super().__init__(*args, robot_uids=robot_uids, **kwargs)
        control = self.single_action_space
        self.single_action_space = spaces.Box(
            np.append(control.low, -1.0).astype(np.float32), np.append(control.high, 1.0).astype(np.float32)
        )
        self.action_space = self.single_action_space

    def _resolve(self, episode: str | Episode | None) -> Episode:
        if episode is None:
            return next(iter(self.episodes.values()))
        return self.episodes[episode] if isinstance(episode, str) else episode

    def reset(self, seed=None, options=None):
        options = dict(options or {})
        if "episode" in options:
            episode = self._resolve(options.pop("episode"))
            options["reconfigure"] = options.get("reconfigure", False) or episode != self.episode
            self.episode = episode
        return super().reset(seed=seed, options=options)

    # ---------------------------------------------------------------- ManiSkill hooks

    def _load_agent(self, options: dict):
        start = self.episode.start
        super()._load_agent(options, sapien.Pose([start.x, start.y, ROBOT_Z]))

    def _load_scene(self, options: dict):
        home = scene_by_id(self.episode.scene_id).with_objects(self.episode.objects)
        self.scene_builder.build_configs = [home]
        self.scene_builder.build(0)
        self.grid = NavGrid.from_scene(home)  # the benchmark's grid: goal regions, distances, SPL's l

    def _load_lighting(self, options: dict):
        """None of BaseEnv's default lights: the scene builder adds the renderer's (as SceneManipulationEnv does)."""

    @property
    def _default_sensor_configs(self):
        c = self.camera
        f = c.focal_px
        intrinsic = np.array([[f, 0, c.width / 2], [0, f, c.height / 2], [0, 0, 1]])
        height = c.mount_height - float(self.agent.base_link.pose.p[0, 2])
        shader = replace(PREBUILT_SHADER_CONFIGS["minimal"], shader_pack=minimal_shader_dir())
        return [
            CameraConfig(
                CAMERA_UID,
                sapien.Pose([0, 0, height]),
                c.width,
                c.height,
                intrinsic=intrinsic,
                near=c.near,
                far=c.far,
                mount=self.agent.base_link,
                shader_config=shader,
            )
        ]

    def _setup_sensors(self, options: dict):
        # ManiSkill sets the minimal pack's picture formats only when the pack is named "minimal"
        # (render/shaders.py, set_shader_pack, line 141); ours is the harness's copy by path
        for name, fmt in PICTURE_FORMATS:
            sapien.render.set_picture_format(name, fmt)
        super()._setup_sensors(options)

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        start = self.episode.start
        # the episode's start has the benchmark robot's 0.18 m clearance; Fetch needs its own
        x, y = self.scene_builder.grid.nearest_navigable(start.x, start.y)
        self.scene_builder.init_configs = [Pose2D(x, y, start.yaw)]
        self.scene_builder.initialize(env_idx, [0])
        self.pose = Pose2D(x, y, start.yaw)
        self.records = []
        self._ended = self._success = False
        self._begin_goal(0)

    def _step_action(self, action):
        self._stop = action is not None and bool((action[..., -1] > 0).any())
        return super()._step_action(None if action is None else action[..., :-1])

    def _after_control_step(self):
        if self.done:
            return
        pose, goal = self.robot_pose(), self.goal
        goal.path_length += math.hypot(pose.x - self.pose.x, pose.y - self.pose.y)
        goal.steps += 1
        goal.trajectory.append((round(pose.x, 3), round(pose.y, 3)))
        self.pose = pose
        self._ended = self._stop or goal.steps >= self.max_steps_per_goal
        self._success = False
        if self._ended:
            record = goal.finish(pose, self._stop)
            self.records.append(record)
            self._success = record.success
            if not self.done:
                self._begin_goal(len(self.records))

    def _get_obs_sensor_data(self, apply_texture_transforms: bool = True) -> dict:
        data = super()._get_obs_sensor_data(apply_texture_transforms)
        seg = data.get(CAMERA_UID, {}).get("segmentation")
        if seg is not None and not self.done:  # the never-seen failure cause needs the view's instances
            instance = self.scene_builder.instance_image(seg[0, ..., 0].cpu().numpy())
            self.goal.observe(self.scene_builder.ids, row_runs(instance))
        return data

    def _get_obs_extra(self, info: dict):
        pose = self.pose
        return {
            "pose": torch.tensor([[pose.x, pose.y, pose.yaw]], dtype=torch.float32, device=self.device),
            "goal_index": torch.tensor([[self.goal.spec.index]], dtype=torch.int32, device=self.device),
        }

    def evaluate(self) -> dict:
        ok = self.done and all(r.success for r in self.records)

        def tensor(value, dtype=torch.bool):
            return torch.tensor([value], dtype=dtype, device=self.device)

        return {
            "success": tensor(ok),
            "fail": tensor(self.done and not ok),
            "goal_index": tensor(self.goal.spec.index, torch.int32),
            "goal_ended": tensor(self._ended),
            "goal_success": tensor(self._success),
            "distance_to_goal": tensor(self.goal.distance(self.pose), torch.float32),
            "path_length": tensor(self.goal.path_length, torch.float32),
        }

    def compute_sparse_reward(self, obs, action, info: dict):
        return info["goal_success"].float()

    # ---------------------------------------------------------------- harness side

    def _begin_goal(self, index: int) -> None:
        spec = self.episode.goals[index]
        regions = goal_regions(spec, self.episode.objects, self.grid, self.suite.success_distance)
        self.goal: GoalState = start_goal(spec, regions, self.grid, self.pose)

    @property
    def done(self) -> bool:
        """Every goal of the episode has ended."""
        return len(self.records) == len(self.episode.goals)

    @property
    def instruction(self) -> str:
        """The current goal's text ("" for image-only goals)."""
        return self.goal.spec.instruction

    def frame(self) -> Frame:
        """The nav camera's view now as the benchmark's ``Frame`` (RGB, z-depth, instances), rendered on demand."""
        self.scene.update_render(update_sensors=True, update_human_render_cameras=False)
        camera = self.scene.sensors[CAMERA_UID]
        camera.capture()
        data = camera.get_obs(rgb=True, depth=True, segmentation=True, position=False)
        return Frame(
            rgb=data["rgb"][0].cpu().numpy(),
            depth=data["depth"][0, ..., 0].cpu().numpy().astype(np.float32) / 1000,  # minimal shader: mm
            instance=self.scene_builder.instance_image(data["segmentation"][0, ..., 0].cpu().numpy()),
            ids=self.scene_builder.ids,
            pose=self.robot_pose(),
        )

    def robot_pose(self) -> Pose2D:
        """The Fetch base's planar pose in the home frame."""
        pose = self.agent.base_link.pose
        p = pose.p[0].cpu().numpy()
        return Pose2D(float(p[0]), float(p[1]), yaw_of(pose.q[0].cpu().numpy()))

    def make_action(self, forward: float = 0.0, turn: float = 0.0, stop: bool = False) -> np.ndarray:
        """Hold arm, gripper and body; drive the base at ``forward``, ``turn`` (fractions of top speed); stop."""
        action = np.zeros(self.single_action_space.shape, np.float32)
        start, _ = self.agent.controller.action_mapping["base"]
        action[start : start + 2] = forward, turn
        action[-1] = 1.0 if stop else -1.0
        return action

    def episode_record(self) -> EpisodeRecord:
        return EpisodeRecord(episode_id=self.episode.id, scene_id=self.episode.scene_id, goals=tuple(self.records))
