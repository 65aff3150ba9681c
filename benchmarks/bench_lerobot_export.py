"""LeRobot export against our format and Minari's: time and size per episode, what the RGB and
depth keep, whether every replay reproduces, and (given a Python with LeRobot) what LeRobot's
own ``LeRobotDataset`` loads.

    python benchmarks/bench_lerobot_export.py --out runs/lerobot [--data DIR | --episodes 100] \\
        [--minari] [--lerobot-python SIDE/bin/python]

Without ``--data`` it first generates ``--episodes`` episodes (seeds 0..) under ``--out``.

Prints a Markdown table. ``--lerobot-python`` runs ``benchmarks/lerobot_side_check.py`` in that
interpreter (LeRobot pins an older torch, so it lives in its own environment) on the same export
and prints its JSON report: frames loaded, values differing, versions.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import time
from pathlib import Path

import numpy as np


def folder_bytes(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())


def write_expected(data: Path, path: Path) -> None:
    """Every frame of ``data``'s successful episodes in export order, from d2a-bench's own reader
    (what the side check compares LeRobot's loader with)."""
    from d2a_bench.dataset.lerobot_features import (
        DepthEncoding,
        depth_frames,
        state_and_action,
    )
    from d2a_bench.dataset.reader import episode_folders, read_episode

    keys = ("state", "action", "rgb", "depth", "mask", "tasks")
    parts: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    for folder in episode_folders(data):
        ep = read_episode(folder)
        encoding = DepthEncoding(ep.depth_near_m, ep.depth_far_m)
        n = ep.rgb.shape[0]
        state, action = state_and_action(ep)
        parts["state"].append(state)
        parts["action"].append(action)
        parts["rgb"].append(ep.rgb)
        parts["depth"].append(depth_frames(ep.depth_m, encoding))
        parts["mask"].append(ep.mask)
        parts["tasks"].append(np.array([ep.prompt] * n))
    np.savez(path, **{k: np.concatenate(v) for k, v in parts.items()})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", help="a dataset of d2a-bench generate (default: generate one)")
    parser.add_argument("--episodes", type=int, default=100, help="episodes to generate without --data")
    parser.add_argument("--out", required=True, help="the exports go here")
    parser.add_argument("--repo-id", default="d2a/pickplace-bench")
    parser.add_argument("--minari", action="store_true", help="also export to Minari and compare")
    parser.add_argument(
        "--lerobot-python", help="a Python with lerobot (or lerobot-dataset) to load the export"
    )
    args = parser.parse_args()

    from d2a_bench.dataset.lerobot_check import check_lerobot_export
    from d2a_bench.dataset.lerobot_export import export_lerobot
    from d2a_bench.dataset.reader import episode_folders

    out = Path(args.out)
    data = Path(args.data) if args.data else out / "dataset"
    if not args.data and not (data / "dataset.json").is_file():
        from d2a_bench.cli import main as cli

        cli(
            [
                "generate",
                "--episodes",
                str(args.episodes),
                "--seed",
                "0",
                "--out",
                str(data),
                "--workers",
                "2",
            ]
        )
    folders = episode_folders(data)
    ours = sum(folder_bytes(f) for f in folders)
    done = export_lerobot(data, args.repo_id, out, overwrite=True)
    start = time.monotonic()
    check = check_lerobot_export(done.path, data)
    check_s = time.monotonic() - start
    n = done.episodes
    rows = [
        ("d2a-bench (ours)", ours, None, "H.264 (crf 16)", "16-bit mm, lossless (npz)"),
        (
            "LeRobot v3.0",
            done.size_bytes,
            done.seconds,
            f"the same H.264 stream (remuxed: {check.rgb_max_abs_vs_dataset}/255 from ours)",
            f"8-bit over near..far, 3-channel PNG ({check.depth_mismatched_pixels} pixels differ from "
            "the encoded source)",
        ),
    ]
    if args.minari:
        from d2a_bench.dataset.minari_export import export_minari

        minari = export_minari(data, "d2a/pickplace/bench-v0", out / "minari", overwrite=True)
        rows.append(
            ("Minari (HDF5)", minari.size_bytes, minari.seconds, "JPEG (Minari's)", "float32 m, exact")
        )
    print(f"{n} episodes, {done.frames} frames, {data}\n")
    print("| format | size [MB] | per episode [kB] | export [s / episode] | RGB | depth |")
    print("|---|---|---|---|---|---|")
    for name, size, seconds, rgb, depth in rows:
        per = "" if seconds is None else f"{seconds / n:.2f}"
        print(f"| {name} | {size / 1e6:.1f} | {size / n / 1e3:.0f} | {per} | {rgb} | {depth} |")
    print(
        f"\nRGB against the frames the replay rendered (the dataset's codec error): PSNR "
        f"{done.rgb_codec_psnr_db:.2f} dB, largest error {done.rgb_codec_max_abs}/255. State and action "
        f"differ on {check.state_action_mismatches} of {check.frames} frames; replaying the exported "
        f"actions, {len(check.replay_mismatches)} episodes' success differs; check {check_s / n:.2f} s "
        "an episode."
    )
    if args.lerobot_python:
        expected = out / "expected.npz"
        write_expected(data, expected)
        side = Path(__file__).with_name("lerobot_side_check.py")
        argv = [args.lerobot_python, str(side), "--root", str(done.path), "--repo-id", args.repo_id]
        report = subprocess.run(
            [*argv, "--expected", str(expected)], check=True, capture_output=True, text=True
        )
        print("\nLeRobot's own loader (" + args.lerobot_python + "):\n")
        print(json.dumps(json.loads(report.stdout), indent=1))


if __name__ == "__main__":
    main()
