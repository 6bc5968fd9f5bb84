"""openin-bench."""

from gymnasium.envs.registration import register as _register

__version__ = "0.1.0"
ENV_ID = "OpenINNav-v0"

_register(id=ENV_ID, entry_point="openin_bench.env.nav_env:OpenINNavEnv")
