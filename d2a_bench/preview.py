"""Contact sheets and GIFs of episodes, with the object trajectory drawn."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from PIL import Image, ImageDraw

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


def write_preview(root: Path, out: Path, n_episodes: int = 4) -> tuple[Path, Path]:
    """Writes ``contact_sheet.png`` and ``episodes.gif`` for the first episodes of a dataset."""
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
    return sheet, gif
