"""Where the data folders (``assets/``, ``envs/``) live.

In a source checkout they are the top-level ``assets/`` and ``envs/`` folders;
in an installed wheel the build copies them under ``d2a_bench/_data/``. Both
layouts are looked up here and nowhere else.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from d2a_bench.errors import D2AError

_PACKAGE_DIR = Path(__file__).resolve().parent


def _data_dir(name: str) -> Path:
    for candidate in (_PACKAGE_DIR / "_data" / name, _PACKAGE_DIR.parent / name):
        if candidate.is_dir():
            return candidate
    raise D2AError(
        f"d2a-bench cannot find its '{name}/' folder (looked in {_PACKAGE_DIR / '_data'} "
        f"and {_PACKAGE_DIR.parent}). Reinstall the package with `pip install d2a-bench`."
    )


def assets_dir() -> Path:
    """The folder holding MJCF scene pieces and textures."""
    return _data_dir("assets")


def envs_dir() -> Path:
    """The folder holding one YAML file per registered env id."""
    return _data_dir("envs")


def benchmarks_file() -> Path:
    """The shipped ``benchmarks.yaml`` (suites and CI floors)."""
    for candidate in (_PACKAGE_DIR / "_data" / "benchmarks.yaml", _PACKAGE_DIR.parent / "benchmarks.yaml"):
        if candidate.is_file():
            return candidate
    raise D2AError("d2a-bench cannot find its benchmarks.yaml; reinstall the package")


def franka_assets_dir() -> Path:
    """The Franka Panda MJCF folder shipped inside ``gymnasium-robotics``.

    Found without importing ``gymnasium_robotics`` (whose import registers many
    environments and prints warnings).
    """
    spec = importlib.util.find_spec("gymnasium_robotics")
    if spec is None or not spec.submodule_search_locations:
        raise D2AError(
            "The Franka Panda model comes from the 'gymnasium-robotics' package, which is "
            "not installed. Install it with `pip install gymnasium-robotics`."
        )
    root = Path(next(iter(spec.submodule_search_locations)))
    folder = root / "envs" / "assets" / "kitchen_franka" / "franka_assets"
    if not (folder / "chain.xml").is_file():
        raise D2AError(
            f"gymnasium-robotics is installed but has no Franka model at {folder}; "
            "install a gymnasium-robotics release between 1.4 and 1.5."
        )
    return folder
