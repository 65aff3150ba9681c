"""Contact sheets and GIFs of episodes, with the object trajectory drawn."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from PIL import Image, ImageDraw

from d2a_bench.checks import check_count
from d2a_bench.dataset.reader import episode_folders, read_episode
from d2a_bench.episode import Episode
from d2a_bench.errors import DatasetError

_SCALE = 2


def draw_trajectory(
    frame: NDArray[np.uint8], traj_px: NDArray[np.float64], upto: int | None = None
) -> Image.Image:
    """The frame enlarged, with the object's path drawn.

    The path travelled up to frame ``upto`` is white, the start red and the
    final destination green.
    """
    h, w = frame.shape[:2]
    img = Image.fromarray(frame).resize((w * _SCALE, h * _SCALE), Image.Resampling.NEAREST)
    draw = ImageDraw.Draw(img)
    pts = [(float(x) * _SCALE, float(y) * _SCALE) for x, y in traj_px]
    travelled = pts[: upto if upto else None]
    if len(travelled) > 1:
        draw.line(travelled, fill=(255, 255, 255), width=2)
    for (x, y), colour in ((pts[0], (230, 40, 40)), (pts[-1], (40, 220, 60))):
        draw.ellipse((x - 3, y - 3, x + 3, y + 3), outline=colour, width=2)
    return img


def contact_sheet(episodes: list[Episode], columns: int = 7) -> Image.Image:
    """One row per episode: ``columns`` frames spread over it, trajectory drawn."""
    rows = []
    for ep in episodes:
        idx = np.linspace(0, ep.n_frames - 1, columns).round().astype(int)
        tiles = [draw_trajectory(ep.rgb[i], ep.trajectory[:, :2], int(i) + 1) for i in idx]
        rows.append(np.concatenate([np.asarray(t) for t in tiles], axis=1))
    return Image.fromarray(np.concatenate(rows, axis=0))


def reference_sheet(episodes: list[Episode]) -> Image.Image:
    """One row per episode: the reference-image variants side by side, then the depth legend."""
    from d2a_bench.conditioning.reference import VARIANTS, colour_bar, reference_variants
    from d2a_bench.config import DepthConfig

    rows = []
    depth = DepthConfig(episodes[0].depth_near_m, episodes[0].depth_far_m)
    for ep in episodes:
        variants = reference_variants(ep.rgb[0], ep.depth_m[0], ep.trajectory, depth)
        tiles = [
            Image.fromarray(variants[v]).resize(
                (ep.resolution[0] * _SCALE, ep.resolution[1] * _SCALE), Image.Resampling.NEAREST
            )
            for v in VARIANTS
        ]
        rows.append(np.concatenate([np.asarray(t) for t in tiles], axis=1))
    sheet = np.concatenate(rows, axis=0)
    bar = np.asarray(Image.fromarray(colour_bar(depth, height=sheet.shape[0])))
    header = Image.new("RGB", (sheet.shape[1] + bar.shape[1], 14), (255, 255, 255))
    draw = ImageDraw.Draw(header)
    tile_w = sheet.shape[1] // len(VARIANTS)
    for k, name in enumerate(VARIANTS):
        draw.text((k * tile_w + 4, 1), name, fill=(0, 0, 0))
    body = np.concatenate([sheet, bar], axis=1)
    return Image.fromarray(np.concatenate([np.asarray(header), body], axis=0))


PREVIEW_EPISODES = 8
"""Episodes a preview shows by default: one row each."""


def write_preview(root: Path, out: Path, n_episodes: int = PREVIEW_EPISODES) -> tuple[Path, Path, Path]:
    """Writes ``contact_sheet.png``, ``episodes.gif`` and ``references.png`` (the
    reference-image variants) for the first ``n_episodes`` episodes of a dataset, one row each."""
    check_count("--episodes", n_episodes)
    folders = episode_folders(root, include_failed=True)[:n_episodes]
    if not folders:
        raise DatasetError(f"{root} holds no episodes to preview")
    episodes = [read_episode(f) for f in folders]
    out.mkdir(parents=True, exist_ok=True)
    sheet = out / "contact_sheet.png"
    contact_sheet(episodes).save(sheet)
    gif = out / "episodes.gif"
    frames = []
    for i in range(max(ep.n_frames for ep in episodes)):
        tiles = [
            np.asarray(draw_trajectory(ep.rgb[min(i, ep.n_frames - 1)], ep.trajectory[:, :2], i + 1))
            for ep in episodes
        ]
        frames.append(Image.fromarray(np.concatenate(tiles, axis=1)))
    fps = episodes[0].fps
    frames[0].save(gif, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)
    refs = out / "references.png"
    reference_sheet(episodes).save(refs)
    return sheet, gif, refs
