"""Writes episodes atomically and keeps the dataset's index files."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from d2a_bench.config import EnvConfig
from d2a_bench.dataset import layout as L
from d2a_bench.digests import file_sha256
from d2a_bench.episode import Episode
from d2a_bench.outdir import claim, commit, remove_stale_temporaries, temporary_sibling, write_json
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


def write_episode(root: Path, index: int, episode: Episode) -> EpisodeSummary:
    """Writes one episode into a temporary folder, then renames it into place.

    An interrupted write leaves only a ``.tmp`` folder, which the next run
    removes; a complete folder is never half-written.
    """
    final = L.episode_dir(root, index, episode.success)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_sibling(final)
    write_mp4(tmp / "rgb.mp4", episode.rgb, episode.fps)
    write_depth(tmp / "depth_mm.npz", episode.depth_m)
    write_masks(tmp / "mask.npz", episode.mask)
    (tmp / "episode.json").write_text(json.dumps(episode.low_dim()))
    checksums = {name: file_sha256(tmp / name) for name in L.EPISODE_FILES}
    (tmp / L.CHECKSUM_FILE).write_text(json.dumps(checksums, indent=1))
    commit(tmp, final)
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
    claim(root, L.IDENTITY_FILE, identity(config, base_seed), "dataset")
    remove_stale_temporaries(root / L.FAILED_DIR)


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
            {
                "file_path": f"{s.path}/rgb.mp4",
                "text": s.prompt,
                "type": "video",
                # VideoX-Fun's bucket sampler reads these; without them it opens every video.
                "width": config.camera.width,
                "height": config.camera.height,
            }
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
