"""The data commands: ``generate``, ``validate``, ``preview``, ``export-dataset`` and ``envs``."""

from __future__ import annotations

import argparse
from pathlib import Path

from d2a_bench.cli.common import Subcommands, add_executor_arguments, executor_factory, positive_int
from d2a_bench.errors import InvalidArgumentError


def run_generate(args: argparse.Namespace) -> int:
    from d2a_bench.dataset.generate import generate_dataset

    manifest = generate_dataset(
        args.env,
        args.episodes,
        args.seed,
        Path(args.out),
        args.workers or 1,
        executor=executor_factory(args),
        shard_size=args.shard_size,
    )
    print(
        f"{args.out}: {manifest['n_episodes']} episodes, {manifest['n_success']} successful "
        f"({100 * manifest['expert_success_rate']:.1f} %), {manifest['n_failed']} failed (kept in failed/)"
    )
    return 0


def run_validate(args: argparse.Namespace) -> int:
    from d2a_bench.dataset.validate import validate_dataset

    report = validate_dataset(Path(args.dir))
    for line in report.problems:
        print(f"BROKEN {line}")
    status = "OK" if report.ok else f"{len(report.problems)} problem(s)"
    print(f"{args.dir}: {report.n_checked} episodes checked, {status}")
    return 0 if report.ok else 1


def run_preview(args: argparse.Namespace) -> int:
    from d2a_bench.preview import PREVIEW_EPISODES, write_preview

    out = Path(args.out) if args.out else Path(args.dir) / "preview"
    episodes = PREVIEW_EPISODES if args.episodes is None else args.episodes
    sheet, gif, refs = write_preview(Path(args.dir), out, episodes)
    print(f"wrote {sheet}, {gif} and {refs}")
    return 0


def run_export_dataset(args: argparse.Namespace) -> int:
    if args.format == "lerobot":
        return _export_lerobot(args)
    from d2a_bench.dataset.minari_export import check_minari_dataset, export_minari

    if not args.name:
        raise InvalidArgumentError("--format minari needs --name (the Minari dataset id)")
    done = export_minari(
        Path(args.dir), args.name, Path(args.out) if args.out else None, overwrite=args.overwrite
    )
    bad = check_minari_dataset(args.name)
    print(
        f"{done.name}: {done.episodes} episodes in {done.path} ({done.size_bytes / 1e6:.1f} MB, "
        f"{done.seconds / done.episodes:.2f} s an episode); replayed in the recovered env: "
        + ("every episode's success reproduced" if not bad else f"{len(bad)} differ: {', '.join(bad)}")
    )
    return 0 if not bad else 1


def _export_lerobot(args: argparse.Namespace) -> int:
    from d2a_bench.dataset.lerobot_check import check_lerobot_export
    from d2a_bench.dataset.lerobot_export import export_lerobot, load_line

    if not args.repo_id:
        raise InvalidArgumentError("--format lerobot needs --repo-id (NAME or OWNER/NAME)")
    done = export_lerobot(
        Path(args.dir), args.repo_id, Path(args.out) if args.out else None, overwrite=args.overwrite
    )
    print(
        f"{done.repo_id}: {done.episodes} episodes, {done.frames} frames in {done.path} "
        f"({done.size_bytes / 1e6:.1f} MB, {done.seconds / done.episodes:.2f} s an episode); RGB is the "
        f"dataset's own H.264 stream (against the rendered frames: PSNR {done.rgb_codec_psnr_db:.1f} dB, "
        f"largest error {done.rgb_codec_max_abs}/255)"
    )
    check = check_lerobot_export(done.path, Path(args.dir))
    print(
        f"read back against {args.dir}: state and action differ on {check.state_action_mismatches} "
        f"of {check.frames} frames, depth on {check.depth_mismatched_pixels} pixels, the object mask on "
        f"{check.mask_mismatched_pixels}, RGB by at most "
        f"{check.rgb_max_abs_vs_dataset}/255; replayed from the exported actions: "
        + (
            "every episode's success reproduced"
            if not check.replay_mismatches
            else f"{len(check.replay_mismatches)} differ: {', '.join(check.replay_mismatches)}"
        )
    )
    print(f"load it with LeRobot: {load_line(done)}")
    return 0 if check.ok else 1


def run_envs(args: argparse.Namespace) -> int:
    from d2a_bench.registration import get_env_config, known_env_ids, unavailable_envs

    for env_id in known_env_ids():
        c = get_env_config(env_id)
        print(
            f"{env_id}: {c.camera.width}x{c.camera.height}, {c.episode.frames} frames at "
            f"{c.episode.fps:g} fps ({c.source})"
        )
    for env_id, reason in unavailable_envs().items():
        print(f"{env_id}: UNAVAILABLE: {reason}")
    return 0


def add_generate(sub: Subcommands) -> None:
    """Adds ``d2a-bench generate`` and its arguments."""
    p = sub.add_parser("generate", help="record expert demonstrations into a dataset folder")
    p.add_argument("--env", default="D2A-PickPlace-v0", help="registered env id (see `d2a-bench envs`)")
    p.add_argument("--episodes", type=int, required=True, help="number of episodes N")
    p.add_argument("--seed", type=int, default=0, help="episode i uses seed S + i (default 0)")
    p.add_argument("--out", required=True, help="dataset folder (created; a re-run resumes it)")
    add_executor_arguments(p)
    p.set_defaults(run=run_generate)


def add_validate(sub: Subcommands) -> None:
    """Adds ``d2a-bench validate`` and its arguments."""
    p = sub.add_parser("validate", help="re-read a dataset completely; exit 1 if anything is broken")
    p.add_argument("dir")
    p.set_defaults(run=run_validate)


def add_preview(sub: Subcommands) -> None:
    """Adds ``d2a-bench preview`` and its arguments."""
    p = sub.add_parser("preview", help="write a contact sheet PNG and a GIF of a few episodes")
    p.add_argument("dir")
    p.add_argument("--out", help="output folder (default DIR/preview)")
    p.add_argument(
        "--episodes", type=positive_int, help="episodes to show, one row each (default: the first 8)"
    )
    p.set_defaults(run=run_preview)


def add_export_dataset(sub: Subcommands) -> None:
    """Adds ``d2a-bench export-dataset`` and its arguments."""
    p = sub.add_parser("export-dataset", help="write a dataset in another format (Minari, LeRobot)")
    p.add_argument("dir", help="a dataset of d2a-bench generate")
    p.add_argument("--format", choices=("minari", "lerobot"), required=True)
    p.add_argument("--name", help="with minari: the Minari dataset id, e.g. d2a/pickplace/expert-v0")
    p.add_argument(
        "--repo-id",
        help="with lerobot: the LeRobot dataset's repo id, e.g. d2a/pickplace (NAME or OWNER/NAME)",
    )
    p.add_argument(
        "--out",
        help="minari: Minari's datasets folder (default $MINARI_DATASETS_PATH or ~/.minari/datasets); "
        "lerobot: the folder the dataset goes under as OUT/REPO_ID (default $HF_LEROBOT_HOME or "
        "~/.cache/huggingface/lerobot, where LeRobotDataset(REPO_ID) looks)",
    )
    p.add_argument("--overwrite", action="store_true", help="replace an exported dataset of that name")
    p.set_defaults(run=run_export_dataset)


def add_envs(sub: Subcommands) -> None:
    """Adds ``d2a-bench envs`` and its arguments."""
    p = sub.add_parser("envs", help="list the registered env ids")
    p.set_defaults(run=run_envs)
