"""Writing and reading one case folder in the d2a format (see FORMAT.md)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from PIL import Image

from d2a_bench.cases import layout as L
from d2a_bench.conditioning.case import Case
from d2a_bench.conditioning.reference import VARIANTS
from d2a_bench.episode import TRAJECTORY_CONVENTIONS
from d2a_bench.errors import DatasetError
from d2a_bench.video import depth_to_mm


def write_png(path: Path, image: NDArray[Any]) -> None:
    """RGB, 8-bit grey, or 16-bit grey (from uint16) PNG."""
    Image.fromarray(np.ascontiguousarray(image)).save(path)


def read_png(path: Path) -> NDArray[Any]:
    try:
        with Image.open(path) as img:
            if img.mode in ("I;16", "I;16B", "I"):
                return np.asarray(img, dtype=np.uint16)
            return np.asarray(img)
    except FileNotFoundError:
        raise DatasetError(f"{path} is missing") from None
    except OSError as exc:
        raise DatasetError(f"{path}: cannot be read as an image ({exc})") from exc


def _trajectory_doc(case: Case) -> dict[str, Any]:
    return {
        "points": np.round(case.trajectory, 4).tolist(),
        "n_frames": case.n_frames,
        "fps": case.fps,
        "width": case.width,
        "height": case.height,
        "depth_near_m": case.depth_near_m,
        "depth_far_m": case.depth_far_m,
        "conventions": TRAJECTORY_CONVENTIONS,
    }


def write_case(folder: Path, case: Case) -> None:
    """Writes a case's files (FORMAT.md lists them) into an existing folder."""
    write_png(folder / "first_frame.png", case.first_rgb)
    write_png(folder / "first_depth.png", depth_to_mm(case.first_depth_m))
    write_png(folder / "mask.png", case.mask.astype(np.uint8) * 255)
    write_png(folder / "reference.png", case.references["trajectory_3d"])
    for name in VARIANTS:
        if name not in ("first_frame", "trajectory_3d"):
            write_png(folder / f"reference_{name}.png", case.references[name])
    (folder / "prompt.txt").write_text(case.prompt + "\n")
    (folder / "trajectory.json").write_text(json.dumps(_trajectory_doc(case), indent=1))
    meta = {
        "case_id": case.case_id,
        "env_id": case.env_id,
        "n_frames": case.n_frames,
        "fps": case.fps,
        "width": case.width,
        "height": case.height,
        "intrinsics": case.intrinsics.tolist(),
        "object_name": case.object_name,
        "prompt": case.prompt,
        "prompt_conventions": L.PROMPT_CONVENTIONS,
        "depth_png": L.DEPTH_PNG_CONVENTIONS,
        "trajectory_conventions": TRAJECTORY_CONVENTIONS,
    }
    (folder / "case.json").write_text(json.dumps(meta, indent=1))


def read_case(folder: Path) -> Case:
    """Loads a case folder written by :func:`write_case`.

    Raises:
        DatasetError: naming the missing or unreadable file.
    """
    try:
        meta = json.loads((folder / "case.json").read_text())
        traj = json.loads((folder / "trajectory.json").read_text())
    except FileNotFoundError as exc:
        raise DatasetError(f"{exc.filename} is missing") from None
    except ValueError as exc:
        raise DatasetError(f"{folder}: unreadable case JSON ({exc})") from exc
    rgb = read_png(folder / "first_frame.png")
    references = {"first_frame": rgb, "trajectory_3d": read_png(folder / "reference.png")}
    for name in VARIANTS:
        if name not in references:
            references[name] = read_png(folder / f"reference_{name}.png")
    return Case(
        case_id=meta["case_id"],
        env_id=meta["env_id"],
        first_rgb=rgb,
        first_depth_m=read_png(folder / "first_depth.png").astype(np.float32) / 1000.0,
        mask=read_png(folder / "mask.png") > 127,
        prompt=(folder / "prompt.txt").read_text().strip(),
        trajectory=np.asarray(traj["points"], dtype=np.float64),
        references=references,
        intrinsics=np.asarray(meta["intrinsics"], dtype=np.float64),
        n_frames=int(meta["n_frames"]),
        fps=float(meta["fps"]),
        depth_near_m=float(traj["depth_near_m"]),
        depth_far_m=float(traj["depth_far_m"]),
        object_name=meta["object_name"],
    )
