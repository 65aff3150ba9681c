"""Registers one gymnasium env id per ``envs/*.yaml`` file.

Adding an env variant means adding a YAML file; nothing here changes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium

from d2a_bench.config import EnvConfig, load_env_config
from d2a_bench.errors import ConfigError, UnknownEnvError
from d2a_bench.paths import envs_dir

TASKS = {"pick_place": "d2a_bench.envs.pick_place:PickPlaceEnv"}
"""Task name (the YAML's ``task`` key) to the env class's entry point."""

_CONFIGS: dict[str, EnvConfig] = {}


def env_files(folder: Path | None = None) -> list[Path]:
    """The YAML files of the registered envs, sorted by name."""
    return sorted((folder or envs_dir()).glob("*.yaml"))


def register_envs(folder: Path | None = None) -> list[str]:
    """Reads every YAML file in ``folder`` and registers its id with gymnasium.

    Returns:
        The ids registered.

    Raises:
        ConfigError: if a file is invalid, names an unknown task, or repeats an id.
    """
    ids = []
    for path in env_files(folder):
        config = load_env_config(path)
        if config.task not in TASKS:
            raise ConfigError(f"{path}: key 'task' must be one of {', '.join(TASKS)}; got {config.task!r}")
        known = _CONFIGS.get(config.env_id)
        if known is not None and Path(known.source) != path:
            raise ConfigError(f"{path}: id {config.env_id!r} is already defined by {known.source}")
        _CONFIGS[config.env_id] = config
        gymnasium.register(
            id=config.env_id,
            entry_point=TASKS[config.task],
            max_episode_steps=config.episode.frames - 1,
            kwargs={"config": str(path)},
        )
        ids.append(config.env_id)
    return ids


def known_env_ids() -> list[str]:
    return sorted(_CONFIGS)


def get_env_config(env_id: str) -> EnvConfig:
    """The config of a registered env id.

    Raises:
        UnknownEnvError: listing the known ids.
    """
    try:
        return _CONFIGS[env_id]
    except KeyError:
        raise UnknownEnvError(
            f"unknown env id {env_id!r}; known ids: {', '.join(known_env_ids()) or '(none)'}"
        ) from None


def make_env(env_id: str, **kwargs: Any) -> gymnasium.Env:
    """``gymnasium.make`` for a d2a-bench id, with a clear error for unknown ids."""
    get_env_config(env_id)
    return gymnasium.make(env_id, **kwargs)
