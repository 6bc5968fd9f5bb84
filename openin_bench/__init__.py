"""openin-bench."""

__version__ = "0.1.0"

from gymnasium.envs.registration import register as _register

_register(id="OpenINNav-v0", entry_point="openin_bench.env.nav_env:OpenINNavEnv")
