"""The ``d2a-bench`` command line. Each command parses, calls library code, prints."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from d2a_bench.errors import D2AError, InvalidArgumentError


def _generate(args: argparse.Namespace) -> int:
    from d2a_bench.dataset.generate import generate_dataset

    manifest = generate_dataset(
        args.env,
        args.episodes,
        args.seed,
        Path(args.out),
        args.workers or 1,
        executor=_executor_factory(args),
        shard_size=args.shard_size,
    )
    print(
        f"{args.out}: {manifest['n_episodes']} episodes, {manifest['n_success']} successful "
        f"({100 * manifest['expert_success_rate']:.1f} %), {manifest['n_failed']} failed (kept in failed/)"
    )
    return 0


def _validate(args: argparse.Namespace) -> int:
    from d2a_bench.dataset.validate import validate_dataset

    report = validate_dataset(Path(args.dir))
    for line in report.problems:
        print(f"BROKEN {line}")
    status = "OK" if report.ok else f"{len(report.problems)} problem(s)"
    print(f"{args.dir}: {report.n_checked} episodes checked, {status}")
    return 0 if report.ok else 1


def _preview(args: argparse.Namespace) -> int:
    from d2a_bench.preview import PREVIEW_EPISODES, write_preview

    out = Path(args.out) if args.out else Path(args.dir) / "preview"
    episodes = PREVIEW_EPISODES if args.episodes is None else args.episodes
    sheet, gif, refs = write_preview(Path(args.dir), out, episodes)
    print(f"wrote {sheet}, {gif} and {refs}")
    return 0


def _export_cases(args: argparse.Namespace) -> int:
    from d2a_bench.cases.export import export_cases

    env_id, episodes, seed = _cases_from(args)
    index = export_cases(
        env_id, episodes, seed, Path(args.out), args.format, suite=args.suite, workers=args.workers
    )
    formats = ", ".join(index["formats"]) or "d2a only"
    print(
        f"{args.out}: {index['n_cases']} cases of {env_id} (seeds {seed}..{seed + episodes - 1}; formats: "
        f"{formats}); layout in {args.out}/FORMAT.md"
    )
    return 0


def _export_dataset(args: argparse.Namespace) -> int:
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
    from d2a_bench.dataset.lerobot_export import check_lerobot_export, export_lerobot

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
        f"of {check.frames} frames, depth on {check.depth_mismatched_pixels} pixels, RGB by at most "
        f"{check.rgb_max_abs_vs_dataset}/255; replayed from the exported actions: "
        + (
            "every episode's success reproduced"
            if not check.replay_mismatches
            else f"{len(check.replay_mismatches)} differ: {', '.join(check.replay_mismatches)}"
        )
    )
    print(f"load it with LeRobot: LeRobotDataset({done.repo_id!r}, root={str(done.path)!r})")
    return 0 if check.ok else 1


def _train_policy(args: argparse.Namespace) -> int:
    from d2a_bench.policy.configuration_policy import PolicyConfig, TrainConfig
    from d2a_bench.policy.training import train_policy

    asked = (
        ("steps", args.steps),
        ("ae_steps", args.ae_steps),
        ("val_replays", args.val_replays),
        ("threads", args.threads),
    )
    train = TrainConfig(**{k: v for k, v in asked if v is not None})
    state = train_policy(
        Path(args.data),
        Path(args.out),
        args.variant,
        Path(args.val) if args.val else None,
        train,
        PolicyConfig(variant=args.variant, wrist_from=args.wrist_from, tokens_from=args.tokens_from),
        autoencoder_from=Path(args.autoencoder_from) if args.autoencoder_from else None,
        device=args.device,
    )
    from d2a_bench.distributed import launched_rank

    if launched_rank() != 0:
        return 0  # under torchrun, rank 0 reports
    last = next((e for e in reversed(state["log"]) if "joint_mae_rad" in e), None)
    figures = (
        f", val joint MAE {last['joint_mae_rad']:.4f} rad, gripper acc {last['gripper_acc']:.3f}"
        if last
        else ""
    )
    print(
        f"{args.out}: {args.variant} policy, {state['step']} steps, {state['wall_s'] / 60:.1f} min{figures}"
    )
    return 0


def _train_generator(args: argparse.Namespace) -> int:
    from d2a_bench.generator.configuration_generator import training_preset

    asked = (
        ("steps", args.steps),
        ("ae_steps", args.ae_steps),
        ("val_cases", args.val_cases),
        ("val_every", args.val_every),
        ("batch", args.batch),
        ("dtype", args.dtype),
        ("ema_decay", args.ema_decay),
        ("object_loss_weight", args.object_loss_weight),
        ("grasp_loss_weight", args.grasp_loss_weight),
        ("sampler_timesteps", args.sampler_timesteps or None),
        ("threads", args.threads),
    )
    config, train = training_preset(
        args.config,
        args.variant,
        pretrained=args.pretrained or "",
        lora_rank=args.lora_rank,
        frames=args.frames,
        image_size=args.image_size,
        object_encoder=args.object_encoder,
        widths=tuple(int(w) for w in args.widths.split(",")) if args.widths else None,
        blocks=args.blocks,
        decoder=args.decoder,
        sample_steps=args.sample_steps,
        **{k: v for k, v in asked if v is not None},
    )
    from d2a_bench.generator.factory import train_generator

    state = train_generator(
        Path(args.data),
        Path(args.out),
        config,
        train,
        val_dir=Path(args.val) if args.val else None,
        autoencoder_from=Path(args.autoencoder_from) if args.autoencoder_from else None,
        device=args.device,
        restart_from=Path(args.restart_from) if args.restart_from else None,
    )
    from d2a_bench.distributed import launched_rank

    if launched_rank() != 0:
        return 0  # under torchrun, rank 0 reports
    last = next((e for e in reversed(state["log"]) if "val_policy_joint_mae_rad" in e), None)
    figures = (
        f", val pixel L1 {last['val_pixel_l1']:.4f}, traj L1 {last['val_traj_l1_px']:.2f} px, "
        f"policy joint MAE {last['val_policy_joint_mae_rad']:.4f} rad"
        if last
        else ""
    )
    print(
        f"{args.out}: {args.variant} generator, {state['step']} steps, "
        f"{state['wall_s'] / 60:.1f} min{figures}"
    )
    return 0


def _method_options(pairs: list[str] | None) -> dict[str, str]:
    options = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise InvalidArgumentError(f"--method-option takes KEY=VALUE, got {pair!r}")
        options[key.replace("-", "_")] = value
    return options


def _cases_from(args: argparse.Namespace) -> tuple[str, int, int]:
    """(env id, episodes, seed) from --suite or --episodes/--seed/--env."""
    from d2a_bench.registration import DEFAULT_ENV_ID

    env_id, episodes, seed = _cases_asked(args)
    if episodes is None:
        raise InvalidArgumentError("give --suite NAME or --episodes N [--seed S]")
    return env_id or DEFAULT_ENV_ID, episodes, seed or 0


def _cases_asked(args: argparse.Namespace) -> tuple[str | None, int | None, int | None]:
    """(env id, episodes, seed) as --suite or --episodes/--seed/--env give them; None where not given."""
    from d2a_bench.suites import get_suite

    if args.suite:
        if args.episodes is not None or args.seed is not None:
            raise InvalidArgumentError("give either --suite or --episodes/--seed, not both")
        suite = get_suite(args.suite, args.benchmarks)
        return suite.env_id, suite.episodes, suite.seed
    if args.episodes is None and args.seed is not None:
        raise InvalidArgumentError("--seed needs --episodes N")
    return args.env, args.episodes, args.seed


def _evaluate(args: argparse.Namespace) -> int:
    from d2a_bench.evaluation.runner import evaluate

    # Without --suite/--episodes, the method's own cases (external: the videos' cases.json).
    env_id, episodes, seed = _cases_asked(args)
    options = _method_options(args.method_option)
    if args.videos:
        options["videos"] = args.videos
    if args.resample or args.resample_aspect:
        if args.method != "external":
            raise InvalidArgumentError("--resample and --resample-aspect are for --method external")
        options["resample"] = "yes" if args.resample else "no"
        if args.resample_aspect:
            options["aspect"] = args.resample_aspect
    if args.variant:
        options["variant"] = args.variant
    doc = evaluate(
        args.method,
        Path(args.out),
        env_id=env_id,
        episodes=episodes,
        seed=seed,
        suite=args.suite,
        method_options=options,
        policy=args.policy,
        workers=args.workers or 1,
        force=args.force,
        executor=_executor_factory(args),
        shard_size=args.shard_size,
        generation_gpus=args.generation_gpus,
        videos=not args.no_videos,
    )
    print((Path(args.out) / "results.md").read_text())
    errors = f"; {doc['n_errors']} case(s) errored (see results.json)" if doc["n_errors"] else ""
    print(f"wrote {args.out}/results.json, results.md, results.png{errors}")
    return 0


def _report(args: argparse.Namespace) -> int:
    from d2a_bench.evaluation.paper_table import paper_tables
    from d2a_bench.evaluation.report import merge_report

    folders = [Path(d) for d in args.dirs]
    out = Path(args.out) if args.out else None
    if args.table:
        print(paper_tables(folders, out, reference=Path(args.reference) if args.reference else None))
        return 0
    print(merge_report(folders, out))
    return 0


def _check(args: argparse.Namespace) -> int:
    from d2a_bench.evaluation.check import run_check

    out = Path(args.out) if args.out else Path("d2a_check") / args.suite
    results = run_check(args.suite, out, benchmarks=args.benchmarks, workers=args.workers)
    broken = [r for r in results if r.broken]
    for r in results:
        status = f"BROKEN ({r.broken})" if r.broken else "ok"
        others = "".join(f", {k} {'n/a' if v is None else format(v, '.3f')}" for k, v in r.figures.items())
        print(
            f"{args.suite} {r.method}: success {100 * r.success_rate:.1f} % over {r.n_cases} cases "
            f"({r.n_errors} errored){others}: {status}"
        )
    return 1 if broken else 0


def _envs(args: argparse.Namespace) -> int:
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


def _executor_factory(args: argparse.Namespace) -> Callable[[], Any]:
    """Makes the executor when the command has checked its other arguments."""
    from d2a_bench.executors import make_executor

    def factory() -> Any:
        return make_executor(
            args.executor, args.workers, address=args.address, connect_timeout_s=args.connect_timeout
        )

    return factory


def _add_executor_arguments(p: argparse.ArgumentParser) -> None:
    """Where the work runs: ``--executor local|ray`` and its settings (see ``d2a_bench.executors``)."""
    from d2a_bench.executors import EXECUTORS
    from d2a_bench.executors.ray_cluster import MAX_DEFAULT_SHARD

    p.add_argument(
        "--workers",
        type=int,
        help="local: worker processes (default 1); ray: shards in flight (default: as many as the "
        "cluster's CPUs allow; without --address also the CPUs of the Ray instance started here)",
    )
    p.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="local",
        help="local: spawned processes on this machine (default); ray: Ray tasks, needs d2a-bench[ray]",
    )
    p.add_argument(
        "--address",
        help="with --executor ray: a Ray head's HOST:PORT, ray://HOST:PORT or auto "
        "(default: start a Ray instance on this machine); --out must be on a filesystem every node sees",
    )
    p.add_argument(
        "--shard-size",
        type=int,
        help="episodes a task: what a lost worker costs and a re-run redoes "
        f"(default: 1 local; on ray about 8 shards a worker, at most {MAX_DEFAULT_SHARD})",
    )
    p.add_argument(
        "--connect-timeout",
        type=float,
        help="seconds a Ray head may take to answer (default 15)",
    )


def _add_device_argument(p: argparse.ArgumentParser, command: str) -> None:
    p.add_argument(
        "--device",
        choices=("auto", "cpu", "cuda"),
        default="auto",
        help="auto: this process's GPU when torch sees one, else the CPU. Several processes: launch with "
        f"torchrun --nproc-per-node N -m d2a_bench {command} ... (data parallel; gloo on CPUs)",
    )


def _add_case_arguments(p: argparse.ArgumentParser) -> None:
    """Which cases a command runs: ``--suite`` or ``--episodes/--seed/--env`` (see ``_cases_from``)."""
    p.add_argument("--suite", help="a suite of benchmarks.yaml (smoke, standard, ...)")
    p.add_argument("--benchmarks", help="benchmarks file (default: the shipped benchmarks.yaml)")
    p.add_argument("--env", help="env id, with --episodes (default D2A-PickPlace-v0)")
    p.add_argument("--episodes", type=int, help="number of cases N, instead of --suite")
    p.add_argument("--seed", type=int, help="case i replays seed S + i (default 0)")


Subcommands = argparse._SubParsersAction  # argparse names no public type for it


def _parser_generate(sub: Subcommands) -> None:
    """Adds ``d2a-bench generate`` and its arguments."""
    p = sub.add_parser("generate", help="record expert demonstrations into a dataset folder")
    p.add_argument("--env", default="D2A-PickPlace-v0", help="registered env id (see `d2a-bench envs`)")
    p.add_argument("--episodes", type=int, required=True, help="number of episodes N")
    p.add_argument("--seed", type=int, default=0, help="episode i uses seed S + i (default 0)")
    p.add_argument("--out", required=True, help="dataset folder (created; a re-run resumes it)")
    _add_executor_arguments(p)
    p.set_defaults(run=_generate)


def _parser_validate(sub: Subcommands) -> None:
    """Adds ``d2a-bench validate`` and its arguments."""
    p = sub.add_parser("validate", help="re-read a dataset completely; exit 1 if anything is broken")
    p.add_argument("dir")
    p.set_defaults(run=_validate)


def _parser_preview(sub: Subcommands) -> None:
    """Adds ``d2a-bench preview`` and its arguments."""
    p = sub.add_parser("preview", help="write a contact sheet PNG and a GIF of a few episodes")
    p.add_argument("dir")
    p.add_argument("--out", help="output folder (default DIR/preview)")
    p.add_argument("--episodes", type=int, help="episodes to show, one row each (default: the first 8)")
    p.set_defaults(run=_preview)


def _parser_export_cases(sub: Subcommands) -> None:
    """Adds ``d2a-bench export-cases`` and its arguments."""
    p = sub.add_parser("export-cases", help="write benchmark cases for any video model")
    _add_case_arguments(p)
    p.add_argument("--out", required=True, help="output folder (created; a re-run resumes it)")
    p.add_argument(
        "--format",
        action="append",
        help="also write a baseline's inputs: tora, draganything, motionctrl, "
        "levitor, or all (repeatable or comma-separated)",
    )
    p.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    p.set_defaults(run=_export_cases)


def _parser_export_dataset(sub: Subcommands) -> None:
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
    p.set_defaults(run=_export_dataset)


def _parser_train_policy(sub: Subcommands) -> None:
    """Adds ``d2a-bench train-policy`` and its arguments."""
    p = sub.add_parser("train-policy", help="train the video-to-joints policy (resumes an unfinished --out)")
    p.add_argument("--data", required=True, help="training dataset (d2a-bench generate)")
    p.add_argument("--val", help="held-out dataset for validation figures")
    p.add_argument("--out", required=True, help="checkpoint file")
    p.add_argument("--variant", choices=("rgbd", "rgb"), default="rgbd")
    p.add_argument("--steps", type=int, help="policy steps (default: TrainConfig.steps)")
    p.add_argument("--ae-steps", type=int, help="autoencoder steps (default: TrainConfig.ae_steps)")
    p.add_argument("--autoencoder-from", help="reuse the autoencoder of this checkpoint (skips stage 1)")
    p.add_argument(
        "--val-replays",
        type=int,
        help="at each validation also replay this many --val episodes and log the success rate (default 0)",
    )
    p.add_argument(
        "--wrist-from",
        choices=("fused", "rgb", "crop"),
        default="fused",
        help="read the wrist from the fused tokens, the RGB tokens alone (rgbd) or a crop around the hand "
        "(PolicyConfig.wrist_from)",
    )
    p.add_argument(
        "--tokens-from",
        choices=("latent", "features"),
        default="latent",
        help="embed the encoder's latent or its wider features before the bottleneck "
        "(PolicyConfig.tokens_from)",
    )
    p.add_argument(
        "--threads",
        type=int,
        help="torch threads of this process (default: TrainConfig.threads, 2); "
        "1 lets two trainings share 2 cores",
    )
    _add_device_argument(p, "train-policy")
    p.set_defaults(run=_train_policy)


def _parser_train_generator(sub: Subcommands) -> None:
    """Adds ``d2a-bench train-generator`` and its arguments."""
    from d2a_bench.autoencoder.configuration_autoencoder import DECODERS
    from d2a_bench.generator.variants import VARIANTS
    from d2a_bench.precision import DTYPES

    p = sub.add_parser("train-generator", help="train the Draw2Act generator (resumes an unfinished --out)")
    p.add_argument("--data", required=True, help="training dataset (d2a-bench generate)")
    p.add_argument("--val", help="held-out dataset for validation samples and figures")
    p.add_argument("--out", required=True, help="checkpoint file")
    p.add_argument("--config", choices=("tiny", "paper"), default="tiny")
    p.add_argument("--variant", choices=tuple(VARIANTS), default="full", help="conditioning ablation")
    p.add_argument("--steps", type=int, help="denoiser steps (default: GeneratorTrainConfig.steps)")
    p.add_argument("--batch", type=int, help="videos a step, over all processes (default: the config's)")
    p.add_argument("--ae-steps", type=int, help="autoencoder steps (default: GeneratorTrainConfig.ae_steps)")
    p.add_argument("--val-cases", type=int, help="validation cases sampled (default 4)")
    p.add_argument("--val-every", type=int, help="steps between validations (default 500)")
    p.add_argument(
        "--ema-decay",
        type=float,
        help="--config tiny: keep a moving average of the denoiser's weights with this decay, "
        "validated and released in their place (default 0: none)",
    )
    p.add_argument(
        "--object-loss-weight",
        type=float,
        help="extra denoiser loss weight on the object's latent cells (default 0: none)",
    )
    p.add_argument(
        "--grasp-loss-weight",
        type=float,
        help="extra denoiser loss weight on the frames from 4 before the gripper closes to 2 after "
        "(default 0: none)",
    )
    p.add_argument(
        "--threads",
        type=int,
        help="torch threads of this process (default: GeneratorTrainConfig.threads, 2); "
        "1 lets two trainings share 2 cores",
    )
    p.add_argument(
        "--sampler-timesteps",
        action="store_true",
        help="train only at the timesteps its --sample-steps passes visit (default: drawn by timestep_bias)",
    )
    p.add_argument("--autoencoder-from", help="reuse this checkpoint's autoencoder (skips stage 1)")
    p.add_argument(
        "--restart-from",
        help="--config tiny, when --out does not exist: go on from this release of the same run "
        "(its weights, step and log) with a fresh optimizer, for a lost resumable checkpoint",
    )
    p.add_argument(
        "--widths", help="--config tiny: the U-Net's channels a level, comma-separated (default 64,128,192)"
    )
    p.add_argument("--blocks", type=int, help="--config tiny: the U-Net's residual blocks a level (2)")
    p.add_argument(
        "--decoder",
        choices=DECODERS,
        help="--config tiny: the frame autoencoder's last decoder stage (see AutoencoderConfig.decoder)",
    )
    p.add_argument(
        "--sample-steps",
        type=int,
        help="--config tiny: sampler passes the generator keeps as its default (validation samples with it)",
    )
    p.add_argument(
        "--pretrained",
        help="--config paper: the pretrained CogVideoX(-Fun) folder (default $D2A_COGVIDEOX_WEIGHTS)",
    )
    p.add_argument(
        "--lora-rank",
        type=int,
        default=0,
        help="--config paper: LoRA adapters of this rank (default 0: all weights)",
    )
    p.add_argument("--frames", type=int, help="--config paper: video length (default the paper's 69)")
    p.add_argument(
        "--object-encoder",
        choices=("dinov2", "patch-projection"),
        default="dinov2",
        help="--config paper: DINOv2 (the paper's; weights in D2A_DINOV2_WEIGHTS) or the offline stand-in",
    )
    p.add_argument(
        "--image-size", type=int, help="--config paper: square frame side (default the paper's 320)"
    )
    p.add_argument(
        "--dtype",
        choices=DTYPES,
        default="auto",
        help="the denoiser's compute type. auto: bfloat16 autocast where the device computes it "
        "natively (AMX or AVX-512 BF16 CPUs, bf16-capable GPUs), else float32; the checkpoint "
        "records what each sitting used",
    )
    _add_device_argument(p, "train-generator")
    p.set_defaults(run=_train_generator)


def _parser_evaluate(sub: Subcommands) -> None:
    """Adds ``d2a-bench evaluate`` and its arguments."""
    p = sub.add_parser("evaluate", help="score a method: generate, regress joints, replay, measure")
    p.add_argument("--method", required=True, help="oracle, first-frame, external, or an installed plugin")
    _add_case_arguments(p)
    p.add_argument("--out", required=True, help="results folder (created; a re-run resumes it)")
    _add_executor_arguments(p)
    p.add_argument(
        "--generation-gpus",
        type=float,
        default=0.0,
        help="with --executor ray: GPUs each video-generation task asks for (scoring stays on CPUs)",
    )
    p.add_argument(
        "--policy", help="rgbd, rgb or a checkpoint file (default: rgbd for methods with depth, else rgb)"
    )
    p.add_argument(
        "--videos",
        help="for --method external: one folder per case id, with the export's cases.json beside them "
        "(see FORMAT.md); without --suite/--episodes the run scores those cases",
    )
    p.add_argument(
        "--resample",
        action="store_true",
        help="for --method external: bring videos of other lengths and sizes to the case's N frames "
        "(linear in time) and resolution (bilinear); the first frame stays the model's own",
    )
    p.add_argument(
        "--resample-aspect",
        choices=("stretch", "crop", "letterbox"),
        help="with --resample, for videos of another aspect ratio (refused without it): stretch "
        "(the model's input was resized to its size: LeviTor, DragAnything), crop (it was padded), "
        "letterbox (it was centre-cropped)",
    )
    p.add_argument("--variant", help="for --method ours: the ablation (default full; see train-generator)")
    p.add_argument(
        "--method-option", action="append", metavar="KEY=VALUE", help="passed to the method (repeatable)"
    )
    p.add_argument(
        "--no-videos",
        action="store_true",
        help="skip the per-case reference image and MP4/GIF videos of index.html (the first 4 "
        "cases keep their side-by-side GIF)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="generate every video and score every case again (default: resume; a case whose "
        "external video changed is scored again anyway)",
    )
    p.set_defaults(run=_evaluate)


def _parser_report(sub: Subcommands) -> None:
    """Adds ``d2a-bench report`` and its arguments."""
    p = sub.add_parser("report", help="merge evaluation runs into one table, plot and paired comparison")
    p.add_argument(
        "dirs", nargs="+", help="results folders of d2a-bench evaluate, or their results.json files"
    )
    p.add_argument(
        "--out", help="write report.md, report.png and report.json here (with --table: table.md, table.tex)"
    )
    p.add_argument(
        "--table",
        action="store_true",
        help="print the runs as the paper's Table 1 (Markdown, then LaTeX), each row paired with --reference",
    )
    p.add_argument(
        "--reference", help="with --table: the run the rows are paired with (default: the first ours run)"
    )
    p.set_defaults(run=_report)


def _parser_check(sub: Subcommands) -> None:
    """Adds ``d2a-bench check`` and its arguments."""
    p = sub.add_parser("check", help="run a suite's methods; exit 1 when a bound on their figures is broken")
    p.add_argument("--suite", required=True)
    p.add_argument("--benchmarks", help="benchmarks file (default: the shipped benchmarks.yaml)")
    p.add_argument("--out", help="where the runs go (default d2a_check/SUITE); a re-run reuses them")
    p.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    p.set_defaults(run=_check)


def _parser_envs(sub: Subcommands) -> None:
    """Adds ``d2a-bench envs`` and its arguments."""
    p = sub.add_parser("envs", help="list the registered env ids")
    p.set_defaults(run=_envs)


COMMANDS = (
    _parser_generate,
    _parser_validate,
    _parser_preview,
    _parser_export_cases,
    _parser_export_dataset,
    _parser_train_policy,
    _parser_train_generator,
    _parser_evaluate,
    _parser_report,
    _parser_check,
    _parser_envs,
)
"""Every command's parser, in the order ``d2a-bench --help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="d2a-bench", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    for add in COMMANDS:
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    # Killed with kill -9, this process leaves its worker pool's semaphores to
    # multiprocessing's resource tracker, which removes them and warns about each
    # run; the tracker takes its warning filters from here when it starts.
    quiet = "ignore:resource_tracker:UserWarning"
    if quiet not in sys.warnoptions:
        sys.warnoptions.append(quiet)
    args = build_parser().parse_args(argv)
    from d2a_bench.allocator import keep_freed_memory

    keep_freed_memory()  # big tensors reuse freed memory instead of page-faulting fresh maps
    run: Callable[[argparse.Namespace], int] = args.run
    try:
        return run(args)
    except D2AError as exc:
        print(f"d2a-bench {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"d2a-bench {args.command}: interrupted; re-run the same command to resume",
            file=sys.stderr,
        )
        return 130


if __name__ == "__main__":
    sys.exit(main())
