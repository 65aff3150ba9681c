"""Re-reads a dataset completely and lists what is broken."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from d2a_bench.dataset import layout as L
from d2a_bench.dataset.reader import read_episode, read_json, read_manifest
from d2a_bench.digests import file_sha256
from d2a_bench.errors import DatasetError


@dataclass(frozen=True)
class ValidationReport:
    """Result of :func:`validate_dataset`."""

    n_checked: int
    problems: tuple[str, ...]
    """One line per problem, naming the file."""

    @property
    def ok(self) -> bool:
        return not self.problems


def _check_identity(root: Path, manifest: dict) -> list[str]:
    """``dataset.json`` must read and agree with the manifest: ``generate`` resumes from it."""
    path = root / L.IDENTITY_FILE
    try:
        identity = read_json(path)
    except DatasetError as exc:
        return [str(exc)]
    if not isinstance(identity, dict):
        return [f"{path}: not a JSON object"]
    return [
        f"{path}: {key} is {identity.get(key)!r} where {L.MANIFEST_FILE} has {manifest.get(key)!r}"
        for key in ("schema", "env_id", "base_seed", "env_config")
        if identity.get(key) != manifest.get(key)
    ]


def _check_checksum_file(folder: Path, listed: dict) -> list[str]:
    """An episode's own ``checksums.json`` (what ``generate`` resumes from) must match the manifest."""
    path = folder / L.CHECKSUM_FILE
    if not folder.is_dir():
        return []  # the missing episode files say it
    try:
        sums = read_json(path)
    except DatasetError as exc:
        return [str(exc)]
    if sums != listed:
        return [f"{path}: differs from the manifest's checksums of this episode (corrupt or edited)"]
    return []


def _check_episode(root: Path, entry: dict, frames: int, width: int, height: int) -> list[str]:
    folder = root / entry["path"]
    problems = _check_checksum_file(folder, entry["checksums"])
    for name in L.EPISODE_FILES:
        path = folder / name
        if not path.is_file():
            problems.append(f"{path}: missing")
        elif file_sha256(path) != entry["checksums"].get(name):
            problems.append(f"{path}: content differs from the manifest's sha256 (corrupt or edited)")
    if problems:
        return problems
    try:
        ep = read_episode(folder)
    except DatasetError as exc:
        return [str(exc)]
    shapes = {
        "rgb.mp4": (ep.rgb.shape, (frames, height, width, 3)),
        "depth_mm.npz": (ep.depth_m.shape, (frames, height, width)),
        "mask.npz": (ep.mask.shape, (frames, height, width)),
        "episode.json joints_rad": (ep.joints.shape, (frames, 7)),
        "episode.json gripper_command": (ep.gripper.shape, (frames,)),
        "episode.json actions": (ep.actions.shape, (frames - 1, 8)),
        "episode.json trajectory": (ep.trajectory.shape, (frames, 3)),
        "episode.json object_pose": (ep.object_pose.shape, (frames, 7)),
    }
    for what, (got, want) in shapes.items():
        if got != want:
            problems.append(f"{folder / what.split()[0]}: {what} has shape {got}, expected {want}")
    if ep.seed != entry["seed"]:
        problems.append(f"{folder / 'episode.json'}: seed {ep.seed} but the manifest says {entry['seed']}")
    return problems


def validate_dataset(root: Path, progress: bool = True) -> ValidationReport:
    """Decodes every episode fully and checks frame counts, shapes, lengths and hashes.

    Raises:
        DatasetError: if ``root`` is not a finished dataset at all.
    """
    manifest = read_manifest(root)
    cfg = manifest["env_config"]
    frames, width, height = (
        cfg["episode"]["frames"],
        cfg["camera"]["width"],
        cfg["camera"]["height"],
    )
    problems: list[str] = _check_identity(root, manifest)
    entries = manifest["episodes"]
    listed = {e["path"] for e in entries}
    for folder in sorted(root.glob("episode_*")) + sorted((root / L.FAILED_DIR).glob("episode_*")):
        if str(folder.relative_to(root)) not in listed:
            problems.append(f"{folder}: not listed in {L.MANIFEST_FILE}")
    metadata = read_json(root / L.METADATA_FILE) if (root / L.METADATA_FILE).is_file() else None
    if metadata is None:
        problems.append(f"{root / L.METADATA_FILE}: missing")
    elif len(metadata) != sum(e["success"] for e in entries):
        problems.append(
            f"{root / L.METADATA_FILE}: lists {len(metadata)} videos, manifest has "
            f"{sum(e['success'] for e in entries)} successful episodes"
        )
    for entry in tqdm(entries, desc="validate", unit="ep", disable=not progress):
        problems.extend(_check_episode(root, entry, frames, width, height))
    return ValidationReport(len(entries), tuple(problems))
