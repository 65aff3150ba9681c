"""Which depth encoding LeRobot's tools take: the export's 3-channel 8-bit image against float32
metres in one channel, each through LeRobot's loader, ``lerobot-dataset-viz`` and a few CPU
steps of ``lerobot-train --policy.type=act`` (normalised by ImageNet's statistics, LeRobot's
default for cameras, and by the dataset's own).

    python benchmarks/lerobot_depth_encodings.py --export EXPORT --repo-id d2a/pp \\
        --lerobot-bin SIDE/bin --work runs/depth-encodings

``EXPORT`` is a d2a-bench LeRobot export (``export-dataset --format lerobot``); the float32
variant is a copy of it whose depth column is rewritten as 32-bit float TIFFs of planar metres
(no return: 65.535 m), with its feature and statistics to match. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import io
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np

DEPTH = "observation.images.depth"


def _failure(stderr: str) -> str:
    """The line of a failed tool's output that says why (its last error, else its last line)."""
    lines = [line.strip() for line in stderr.splitlines() if line.strip()]
    errors = [line for line in lines if "Error" in line]
    return "fails: " + ((errors or lines or ["no output"])[-1])[:160]


def float32_variant(export: Path, out: Path) -> Path:
    """A copy of ``export`` with depth as one float32 channel of metres (TIFF, mode F)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    from PIL import Image

    from d2a_bench.dataset.lerobot_stats import feature_stats, jsonable

    shutil.rmtree(out, ignore_errors=True)
    shutil.copytree(export, out)
    info = json.loads((out / "meta/info.json").read_text())
    enc = info["features"][DEPTH]["info"]
    values = []
    for path in sorted((out / "data").rglob("*.parquet")):
        table = pq.read_table(path)
        rows = table.to_pylist()
        for row in rows:
            level = np.asarray(Image.open(io.BytesIO(row[DEPTH]["bytes"])))[..., 0].astype(np.float32)
            metres = enc["near_m"] + level / 255.0 * (enc["far_m"] - enc["near_m"])
            buffer = io.BytesIO()
            Image.fromarray(metres.astype(np.float32)).save(buffer, format="TIFF")  # mode F
            row[DEPTH] = {"bytes": buffer.getvalue(), "path": None}
            values.append(metres)
        pq.write_table(pa.Table.from_pylist(rows, schema=table.schema), path)
    info["features"][DEPTH] = {
        "dtype": "image",
        "shape": [*info["features"][DEPTH]["shape"][:2], 1],
        "names": ["height", "width", "channels"],
        "info": {"unit": "m", "encoding": "32-bit float TIFF"},
    }
    (out / "meta/info.json").write_text(json.dumps(info, indent=4))
    stats = json.loads((out / "meta/stats.json").read_text())
    stats[DEPTH] = jsonable({DEPTH: feature_stats(np.stack(values)[:, None], visual=True)})[DEPTH]
    (out / "meta/stats.json").write_text(json.dumps(stats, indent=1))
    return out


def loads_as(python: Path, root: Path, repo_id: str) -> str:
    code = (
        "import sys; from lerobot.datasets.lerobot_dataset import LeRobotDataset as D; "
        f"x = D({repo_id!r}, root={str(root)!r}, video_backend='pyav')[0][{DEPTH!r}]; "
        "print(x.dtype, tuple(x.shape), round(float(x.min()), 3), round(float(x.max()), 3))"
    )
    run = subprocess.run([str(python), "-c", code], capture_output=True, text=True)
    return run.stdout.strip() if run.returncode == 0 else _failure(run.stderr)


def viz(bin_dir: Path, root: Path, repo_id: str, out: Path) -> str:
    shutil.rmtree(out, ignore_errors=True)
    argv = [str(bin_dir / "lerobot-dataset-viz"), "--repo-id", repo_id, "--root", str(root)]
    run = subprocess.run(
        [*argv, "--episode-index", "0", "--save", "1", "--output-dir", str(out)],
        capture_output=True,
        text=True,
    )
    files = list(out.glob("*.rrd")) if out.is_dir() else []
    if run.returncode == 0 and files:
        return f"writes {files[0].name} ({files[0].stat().st_size / 1e6:.1f} MB)"
    return _failure(run.stderr)


def act(bin_dir: Path, root: Path, repo_id: str, out: Path, steps: int, imagenet: bool = True) -> str:
    shutil.rmtree(out, ignore_errors=True)
    argv = [
        str(bin_dir / "lerobot-train"),
        f"--dataset.repo_id={repo_id}",
        f"--dataset.root={root}",
        "--dataset.video_backend=pyav",
        "--policy.type=act",
        "--policy.device=cpu",
        "--policy.push_to_hub=false",
        "--policy.pretrained_backbone_weights=null",
        f"--steps={steps}",
        "--batch_size=4",
        "--num_workers=0",
        "--log_freq=1",
        "--save_checkpoint=false",
        "--wandb.enable=false",
        "--eval_freq=0",
        f"--output_dir={out}",
        f"--dataset.use_imagenet_stats={str(imagenet).lower()}",
    ]
    run = subprocess.run(argv, capture_output=True, text=True)
    losses = [float(x) for x in re.findall(r"\bloss:([0-9.eE+-]+)", run.stdout + run.stderr)]
    if run.returncode == 0 and losses:
        return f"{len(losses)} steps, loss {losses[0]:.1f} -> {losses[-1]:.1f}"
    return _failure(run.stderr)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--export", required=True, help="a d2a-bench LeRobot export (OUT/REPO_ID)")
    parser.add_argument("--repo-id", required=True)
    parser.add_argument("--lerobot-bin", required=True, help="the bin folder of a venv with lerobot==0.4.4")
    parser.add_argument("--work", required=True, help="the float32 copy and the tools' outputs go here")
    parser.add_argument("--steps", type=int, default=4, help="ACT steps (default 4)")
    args = parser.parse_args()
    bin_dir, work = Path(args.lerobot_bin), Path(args.work)
    variants = {
        "3-channel 8-bit over near..far (the export)": Path(args.export),
        "float32 metres, 1 channel (TIFF)": float32_variant(
            Path(args.export), work / "float32" / args.repo_id
        ),
    }
    print(
        "| depth encoding | LeRobotDataset loads it as | lerobot-dataset-viz | lerobot-train ACT (CPU), "
        "ImageNet statistics (the default) | the same, the dataset's statistics |"
    )
    print("|---|---|---|---|---|")
    for i, (name, root) in enumerate(variants.items()):
        print(
            f"| {name} | {loads_as(bin_dir / 'python', root, args.repo_id)} | "
            f"{viz(bin_dir, root, args.repo_id, work / f'viz{i}')} | "
            f"{act(bin_dir, root, args.repo_id, work / f'act{i}', args.steps)} | "
            f"{act(bin_dir, root, args.repo_id, work / f'act{i}s', args.steps, imagenet=False)} |"
        )


if __name__ == "__main__":
    main()
