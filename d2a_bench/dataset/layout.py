"""The on-disk layout of a d2a-bench dataset.

```
DIR/
  dataset.json        identity: schema, env id, base seed, env config (written first)
  manifest.json       every episode: seed, success, folder, file hashes; counts
  card.md             human-readable summary: env, versions, counts, success rate
  metadata.json       CogVideoX-Fun / VideoX-Fun style index of the training episodes:
                      [{"file_path": "episode_000000/rgb.mp4", "text": prompt, "type": "video",
                        "width": W, "height": H}], file_path relative to DIR
  episode_000000/     one folder per successful episode
    rgb.mp4           H.264 RGB video, N frames at the env's fps
    depth_mm.npz      'depth_mm': (N, H, W) uint16 planar depth in millimetres (lossless)
    mask.npz          'bits' + 'shape': (N, H, W) object masks, packed bits
    episode.json      everything low-dimensional (joints, actions, trajectory, prompt, ...)
    checksums.json    sha256 of the four files above
  failed/episode_000007/   episodes where the expert failed: same files, not for training
```
Episode i of a run with ``--seed S`` has seed S + i and folder ``episode_{i:06d}``.
"""

from __future__ import annotations

from pathlib import Path

SCHEMA = "d2a-bench/dataset/1"
IDENTITY_FILE = "dataset.json"
MANIFEST_FILE = "manifest.json"
CARD_FILE = "card.md"
METADATA_FILE = "metadata.json"
FAILED_DIR = "failed"
EPISODE_FILES = ("rgb.mp4", "depth_mm.npz", "mask.npz", "episode.json")
CHECKSUM_FILE = "checksums.json"


def episode_dirname(index: int) -> str:
    return f"episode_{index:06d}"


def episode_dir(root: Path, index: int, success: bool) -> Path:
    base = root if success else root / FAILED_DIR
    return base / episode_dirname(index)
