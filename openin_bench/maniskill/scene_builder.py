"""``OpenINSceneBuilder``: a ``Scene`` built into a ManiSkill scene, as the benchmark's renderer draws it.

Registered as ``"OpenIN"`` with ManiSkill's scene-builder registry
(``mani_skill/utils/scene_builder/registration.py: register_scene_builder``), so
``gym.make("SceneManipulation-v1", scene_builder_cls="OpenIN", robot_uids="fetch")`` builds our
homes too. The build follows ``ReplicaCADSceneBuilder.build`` (``mani_skill/utils/scene_builder/
replicacad/scene_builder.py``): static actors for what never moves, the scene's own lights
(``builds_lighting``), the structure taken out of the Fetch wheels' collisions (its line 297,
``disable_fetch_move_collisions(self.bg)``: the base slides on virtual joints, wheels touching the
floor would only add friction), the robot spawned 2 cm up (its ``robot_initial_pose``).

Everything drawn comes from the benchmark's own code: meshes from ``scenes.assets``
(structure, furniture, small objects, one part per colour), render shapes, poses, ambient
and lights from ``sim.renderer``. One actor per furniture piece and per small object, so
each has its own segmentation id; ``instance_image`` turns ManiSkill's segmentation into
the renderer's ``Frame.instance`` (an index into ``ids``, -1 for structure, robot and sky).

Collision: triangle meshes of the structure and furniture (static); the convex hull of each
small object, kinematic (moved by pose only, as in the benchmark) or dynamic (an option).
"""

from __future__ import annotations

import numpy as np
import sapien
import torch
from mani_skill.agents.robots.fetch import FETCH_WHEELS_COLLISION_BIT
from mani_skill.utils.building.actor_builder import ActorBuilder
from mani_skill.utils.scene_builder import SceneBuilder
from mani_skill.utils.scene_builder.registration import register_scene_builder
from mani_skill.utils.structs import Actor
from sapien import physx

from ..env.episodes import scene_by_id
from ..datadirs import shipped_dir
from ..nav.navgrid import NavGrid
from ..scenes.assets import (
    MeshPart,
    furniture_parts,
    small_object_parts,
    structure_parts,
)
from ..sim.renderer import AMBIENT, LIGHTS, flat_shape, sapien_pose
from ..types import Pose2D, Scene, SmallObject

SMALL_OBJECT_MODES = ("kinematic", "dynamic")
ROBOT_Z = 0.02  # the Fetch spawn height ReplicaCADSceneBuilder uses (robot_initial_pose)
FETCH_RADIUS = 0.3  # m: Fetch's base_link collision mesh reaches 0.288 m from its centre


class _MeshActorBuilder(ActorBuilder):
    """ManiSkill's ``ActorBuilder`` with render shapes and collision shapes from vertex arrays.

    Render shapes go through its ``_procedural_shapes`` (``mani_skill/utils/building/actor_builder.py``
    ``build_entity``, line 184, attaches them); SAPIEN's ``CollisionShapeRecord`` only names files
    (``sapien/wrapper/actor_builder.py``), so the array shapes are made here, once per built component.
    """

    def __init__(self):
        super().__init__()
        self._array_collisions: list[tuple[np.ndarray, np.ndarray | None]] = []

    def add_parts(self, parts: list[MeshPart], collision: str) -> _MeshActorBuilder:
        """Draw ``parts`` with the renderer's flat shading; collide as a triangle "mesh" (static) or a convex "hull"."""
        self._procedural_shapes += [flat_shape(p) for p in parts]
        if collision == "mesh":
            self._array_collisions += [(p.vertices, p.faces.astype(np.uint32)) for p in parts]
        elif collision == "hull":
            self._array_collisions.append((np.concatenate([p.vertices for p in parts]), None))
        return self

    def build_physx_component(self, link_parent=None):
        component = super().build_physx_component(link_parent)
        material = physx.get_default_material()
        one = np.ones(3, np.float32)
        for vertices, faces in self._array_collisions:
            shape = (
                physx.PhysxCollisionShapeConvexMesh(vertices, one, material)
                if faces is None
                else physx.PhysxCollisionShapeTriangleMesh(vertices, faces, one, material)
            )
            shape.set_collision_groups(self.collision_groups)
            component.attach(shape)
        return component


def committed_scene_ids() -> list[str]:
    """Ids of the committed homes (``scenes/scene_*.json``), the default build configs."""
    return sorted(p.stem for p in shipped_dir("scenes").glob("scene_*.json"))


@register_scene_builder("OpenIN")
class OpenINSceneBuilder(SceneBuilder):
    """Builds one of ``build_configs`` (a ``Scene``, or a committed scene's id) per reconfiguration.

    ``init_configs`` are robot start poses (``Pose2D``); after a build there is one default, the
    Fetch-navigable cell nearest the first room's centre. CPU simulation: one env per process.
    """

    builds_lighting = True

    def __init__(
        self,
        env,
        robot_init_qpos_noise: float = 0.0,
        scenes: list[Scene | str] | None = None,
        small_objects: str = "kinematic",
    ):
        super().__init__(env, robot_init_qpos_noise=robot_init_qpos_noise)
        if small_objects not in SMALL_OBJECT_MODES:
            raise ValueError(f"small_objects must be one of {SMALL_OBJECT_MODES}, got {small_objects!r}")
        self.small_objects = small_objects
        self.build_configs = list(scenes) if scenes else committed_scene_ids()

    def build(self, build_config_idxs: list[int] | int | None = None):
        if self.env.num_envs != 1:
            raise ValueError("OpenINSceneBuilder builds one home per process (num_envs=1)")
        idx = build_config_idxs if isinstance(build_config_idxs, int) else (build_config_idxs or [0])[0]
        config = self.build_configs[idx]
        scene = scene_by_id(config) if isinstance(config, str) else config
        self.home = scene
        self.scene.set_ambient_light(list(AMBIENT))
        for direction, color in LIGHTS:
            self.scene.add_directional_light(list(direction), list(color), shadow=False)
        self.structure = self._build("structure", structure_parts(scene), "mesh", "static", sapien.Pose())
        self.structure.set_collision_group_bit(group=2, bit_idx=FETCH_WHEELS_COLLISION_BIT, bit=1)
        self.furniture = {
            f.id: self._build(f.id, furniture_parts(f), "mesh", "static", sapien_pose((*f.center, 0.0), 0.0))
            for f in scene.furniture
        }
        self.objects = {
            o.id: self._build(o.id, small_object_parts(o), "hull", self.small_objects, sapien_pose(o.position, o.yaw))
            for o in scene.objects
        }
        self.scene_objects = {"structure": self.structure, **self.furniture, **self.objects}
        self.movable_objects = dict(self.objects) if self.small_objects == "dynamic" else {}
        self.ids = tuple(self.furniture) + tuple(self.objects)
        # per-pixel segmentation is the entity's per_scene_id (BaseEnv.segmentation_id_map reads it alike)
        self._lookup = np.full(max(a._objs[0].per_scene_id for a in self.scene_objects.values()) + 1, -1, np.int32)
        self._lookup[[self.scene_objects[i]._objs[0].per_scene_id for i in self.ids]] = np.arange(len(self.ids))
        self.grid = NavGrid.from_scene(scene, robot_radius=FETCH_RADIUS)
        self.navigable_positions = [np.stack(self.grid.cell_to_world(*np.nonzero(self.grid.largest_component())), 1)]
        self.init_configs = [self._default_start()]

    def _build(self, name: str, parts: list[MeshPart], collision: str, body: str, pose: sapien.Pose) -> Actor:
        builder = _MeshActorBuilder().add_parts(parts, collision)
        builder.set_scene(self.scene)
        builder.initial_pose = pose
        builder.set_physx_body_type(body)
        return builder.build(name=name)

    def _default_start(self) -> Pose2D:
        """The Fetch-navigable cell nearest the first room's centre, facing +x."""
        cx, cy = self.home.rooms[0].center
        x, y = self.navigable_positions[0][np.argmin(np.hypot(*(self.navigable_positions[0] - (cx, cy)).T))]
        return Pose2D(float(x), float(y), 0.0)

    def initialize(self, env_idx: torch.Tensor, init_config_idxs: list[int] | None = None):
        """Small objects to the scene's placement, the robot at rest at the chosen start pose."""
        self.place_objects(self.home.objects)
        start = self.init_configs[(init_config_idxs or [0])[0]]
        agent = self.env.agent
        agent.reset(agent.keyframes["rest"].qpos)
        agent.robot.set_pose(sapien_pose((start.x, start.y, ROBOT_Z), start.yaw))

    def place_objects(self, objects: tuple[SmallObject, ...]) -> None:
        """Put the built small objects at ``objects``' poses (same ids), at rest."""
        for o in objects:
            actor = self.objects[o.id]
            actor.set_pose(sapien_pose(o.position, o.yaw))
            if self.small_objects == "dynamic":
                actor.set_linear_velocity(torch.zeros(3))
                actor.set_angular_velocity(torch.zeros(3))

    def instance_image(self, segmentation: np.ndarray) -> np.ndarray:
        """ManiSkill's per-pixel actor ids as the renderer's ``Frame.instance`` (index into ``ids``, else -1)."""
        seg = np.asarray(segmentation).astype(np.int64)
        inside = seg < len(self._lookup)
        return np.where(inside, self._lookup[np.where(inside, seg, 0)], -1).astype(np.int32)
