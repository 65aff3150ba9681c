"""d2a-bench: a simulation benchmark for trajectory-conditioned robot video generation.

Importing the package registers every env id found in ``envs/*.yaml`` (and in
the folders of ``D2A_ENVS_PATH``) with gymnasium, so
``gymnasium.make("D2A-PickPlace-v0")`` works afterwards (and
``gymnasium.make("d2a_bench:D2A-PickPlace-v0")`` works without the import).
"""

from __future__ import annotations

import d2a_bench.gl_defaults  # noqa: F401  (before anything loads MuJoCo or Mesa)
from d2a_bench.registration import (
    get_env_config,
    known_env_ids,
    make_env,
    register_default_envs,
    register_envs,
    unavailable_envs,
)

__version__ = "0.1.0"
__all__ = [
    "__version__",
    "get_env_config",
    "known_env_ids",
    "make_env",
    "register_envs",
    "unavailable_envs",
]

register_default_envs()
