"""ManiSkill3 interop, the optional extra ``openin-bench[maniskill]``: our homes, relocations and goals in ManiSkill.

Importing it registers the scene builder ``"OpenIN"``, the robot ``"openin_fetch"`` and the env
``"OpenINNav-MS-v0"`` with ManiSkill. The core harness never imports this package.
"""

from .nav_env import OpenINFetch, OpenINNavMSEnv
from .oracle import OracleDriver
from .scene_builder import OpenINSceneBuilder

__all__ = ["OpenINFetch", "OpenINNavMSEnv", "OpenINSceneBuilder", "OracleDriver"]
