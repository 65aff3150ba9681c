"""Writes episodes atomically and keeps the dataset's index files."""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from d2a_bench.config import EnvConfig
from d2a_bench.dataset import layout as L
from d2a_bench.episode import Episode
from d2a_bench.errors import DatasetError
from d2a_bench.video import write_depth, write_masks, write_mp4


@dataclass(frozen=True)
class EpisodeSummary:
    """What the manifest keeps of one written episode."""

    index: int
    seed: int
    success: bool
    path: str
    """Folder relative to the dataset root."""
    prompt: str
    checksums: dict[str, str]

    def to_dict(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "seed": self.seed,
            "success": self.success,
            "path": self.path,
            "prompt": self.prompt,
            "checksums": self.checksums,
        }


def write_json(path: Path, data: Any) -> None:
    """Writes JSON atomically (temporary file, then rename)."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=1))
    os.replace(tmp, path)


def write_episode(root: Path, index: int, episode: Episode) -> EpisodeSummary:
    """Writes one episode into a temporary folder, then renames it into place.

    An interrupted write leaves only a ``.tmp`` folder, which the next run
    removes; a complete folder is never half-written.
    """
    final = L.episode_dir(root, index, episode.success)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(f".{final.name}.tmp-{os.getpid()}")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    write_mp4(tmp / "rgb.mp4", episode.rgb, episode.fps)
    write_depth(tmp / "depth_mm.npz", episode.depth_m)
    write_masks(tmp / "mask.npz", episode.mask)
    (tmp / "episode.json").write_text(json.dumps(episode.low_dim()))
    checksums = {name: L.sha256(tmp / name) for name in L.EPISODE_FILES}
    (tmp / L.CHECKSUM_FILE).write_text(json.dumps(checksums, indent=1))
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)
    return EpisodeSummary(
        index=index,
        seed=episode.seed,
        success=episode.success,
        path=str(final.relative_to(root)),
        prompt=episode.prompt,
        checksums=checksums,
    )


def identity(config: EnvConfig, base_seed: int) -> dict[str, Any]:
    """What makes two runs the same dataset (the YAML's location does not)."""
    env_config = config.to_dict()
    env_config.pop("source")
    ident = {
        "schema": L.SCHEMA,
        "env_id": config.env_id,
        "base_seed": base_seed,
        "env_config": env_config,
    }
    return json.loads(json.dumps(ident))  # tuples become lists, as they are on disk


def prepare_root(root: Path, config: EnvConfig, base_seed: int) -> None:
    """Creates the dataset folder, or checks that an existing one is this dataset.

    Raises:
        DatasetError: if the folder cannot be written, holds something that is
            not a d2a-bench dataset, or holds a dataset of another env, seed or
            env config.
    """
    wanted = identity(config, base_seed)
    if root.exists() and not root.is_dir():
        raise DatasetError(f"{root} exists and is not a folder; choose another --out")
    ident = root / L.IDENTITY_FILE
    if root.is_dir() and any(root.iterdir()):
        if not ident.is_file():
            raise DatasetError(
                f"{root} is not empty and is not a d2a-bench dataset (no {L.IDENTITY_FILE}); "
                "choose an empty or new --out folder"
            )
        try:
            found = json.loads(ident.read_text())
        except (OSError, ValueError) as exc:
            raise DatasetError(f"{ident} is unreadable ({exc}); choose another --out folder") from exc
        for key in ("schema", "env_id", "base_seed", "env_config"):
            if found.get(key) != wanted[key]:
                shown = "" if key == "env_config" else f" ({found.get(key)!r} there, {wanted[key]!r} asked)"
                raise DatasetError(
                    f"{root} holds a dataset with another {key}{shown}; "
                    "use a new --out folder to generate this one"
                )
    else:
        try:
            root.mkdir(parents=True, exist_ok=True)
            write_json(ident, wanted)
        except OSError as exc:
            raise DatasetError(f"cannot write to {root} ({exc.strerror}); choose a writable --out") from exc
    for stale in root.glob(".*.tmp-*"):
        shutil.rmtree(stale, ignore_errors=True) if stale.is_dir() else stale.unlink()
    for stale in (root / L.FAILED_DIR).glob(".*.tmp-*"):
        shutil.rmtree(stale, ignore_errors=True)


def write_index(
    root: Path,
    config: EnvConfig,
    base_seed: int,
    summaries: list[EpisodeSummary],
    versions: dict[str, str],
) -> dict[str, Any]:
    """Writes ``manifest.json``, ``metadata.json`` and ``card.md`` from the summaries."""
    summaries = sorted(summaries, key=lambda s: s.index)
    n_ok = sum(s.success for s in summaries)
    manifest = {
        **identity(config, base_seed),
        "versions": versions,
        "n_episodes": len(summaries),
        "n_success": n_ok,
        "n_failed": len(summaries) - n_ok,
        "expert_success_rate": n_ok / len(summaries) if summaries else 0.0,
        "episodes": [s.to_dict() for s in summaries],
    }
    write_json(root / L.MANIFEST_FILE, manifest)
    write_json(
        root / L.METADATA_FILE,
        [
            {"file_path": f"{s.path}/rgb.mp4", "text": s.prompt, "type": "video"}
            for s in summaries
            if s.success
        ],
    )
    (root / L.CARD_FILE).write_text(_card(manifest, config))
    return manifest


def _card(manifest: dict[str, Any], config: EnvConfig) -> str:
    cam, ep = config.camera, config.episode
    lines = [
        f"# d2a-bench dataset: {config.env_id}",
        "",
        f"- episodes: {manifest['n_episodes']} (seeds {manifest['base_seed']} .. "
        f"{manifest['base_seed'] + manifest['n_episodes'] - 1}, episode i has seed base + i)",
        f"- expert successes: {manifest['n_success']} ({100 * manifest['expert_success_rate']:.1f} %); "
        f"the {manifest['n_failed']} failed episodes are under `failed/` and not in metadata.json",
        f"- frames: {ep.frames} at {ep.fps:g} fps, {cam.width}x{cam.height} px, "
        f"arm geometry `{config.render.arm_geometry}`",
        f"- relative depth: d = (z - near) / (far - near) with near = {config.depth.near_m} m, "
        f"far = {config.depth.far_m} m, clipped to [0, 1], 0 = nearest",
        f"- env config: {config.source}",
        "",
        "## Versions",
        "",
        *[f"- {k}: {v}" for k, v in manifest["versions"].items()],
        "",
        "Layout and file formats: see `d2a_bench/dataset/layout.py` or the README.",
        "",
    ]
    return "\n".join(lines)
