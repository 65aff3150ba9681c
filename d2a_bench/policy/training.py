"""Training the frame autoencoder and the policy, with resumable checkpoints.

``train_policy`` runs two stages: the autoencoder on single frames (RGB and
depth alike, L1 reconstruction; the loop is ``d2a_bench.autoencoder.training_autoencoder``'s,
shared with the generator), then the policy on clips with the
autoencoder frozen and the policy's copy of its encoder trained with the rest
(L1 on the head's joint targets + BCE on the gripper command).
A checkpoint is written every ``checkpoint_every`` steps; calling it again
with the same output resumes from the last one. Validation runs whole held-out
episodes and reports mean absolute joint error [rad] and gripper accuracy.

Under ``torchrun`` both stages are data-parallel (:mod:`d2a_bench.distributed`):
every process draws the whole batch from the shared generator and trains on
its slice, DDP averages the gradients, and rank 0 validates and writes.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from d2a_bench import distributed
from d2a_bench.autoencoder.training_autoencoder import AutoencoderSchedule, fit_autoencoder
from d2a_bench.checkpoint_io import half_floats, load_checkpoint, save_checkpoint
from d2a_bench.config import DepthConfig
from d2a_bench.errors import InvalidArgumentError
from d2a_bench.policy.configuration_policy import PolicyConfig, TrainConfig
from d2a_bench.policy.data import EpisodeArrays, augment_clip, load_episodes, sample_clips
from d2a_bench.policy.modeling_policy import GRIPPER, HAND, MultimodalPolicy
from d2a_bench.precision import record_sitting, resolve_precision
from d2a_bench.training_loop import cosine_lr, optimizer_step, run_steps

CHECKPOINT_SCHEMA = "d2a-bench/policy/2"
"""2: the head predicts (cos 2q7, sin 2q7) for the wrist (``modeling_policy``)."""


def evaluate(
    model: MultimodalPolicy,
    data: EpisodeArrays,
    episodes: int | None = None,
    replays: int = 0,
    env: Any = None,
) -> dict[str, float]:
    """Mean absolute joint error [rad] and gripper accuracy on whole episodes; with ``replays``
    and the episodes' ``env``, also the success rate of replaying that many of them
    (``val_success``: ground-truth video -> policy -> the evaluator's replay)."""
    from d2a_bench.replay import EVALUATOR_REPLAY, replay

    model.eval()
    device = model.joint_mean.device
    errs, hits, wins = [], [], []
    total = data.rgb.shape[0]
    n = total if episodes is None else min(episodes, total)
    with torch.no_grad():
        for e in range(max(n, min(replays, total))):  # one forward pass an episode serves both
            rgb = torch.from_numpy(data.rgb[e : e + 1]).permute(0, 1, 4, 2, 3).float() / 255.0
            depth = torch.from_numpy(data.depth[e : e + 1].astype(np.float32))[:, :, None]
            out = model.forward_windows(rgb.to(device), depth.to(device) if model.config.uses_depth else None)
            joints = model.joints(out)[0].cpu()
            if e < n:
                errs.append(np.abs(joints.numpy() - data.joints[e]).mean(axis=0))
                hits.append(
                    ((model.gripper_logit(out)[0] > 0).cpu().numpy() == (data.gripper[e] > 0.5)).mean()
                )
            if e < replays:
                grip = torch.sigmoid(model.gripper_logit(out)[0]).cpu().double().numpy()
                outcome = replay(env, data.seeds[e], joints.double().numpy(), grip, EVALUATOR_REPLAY)
                wins.append(outcome.success)
    model.train()
    per_joint = np.mean(errs, axis=0)
    return {
        "joint_mae_rad": float(per_joint.mean()),
        "gripper_acc": float(np.mean(hits)),
        **{f"joint{k + 1}_mae_rad": float(v) for k, v in enumerate(per_joint)},
        **({"val_success": float(np.mean(wins))} if wins else {}),
    }


def policy_loss(
    net: torch.nn.Module,
    model: MultimodalPolicy,
    batch: tuple[torch.Tensor, ...],
    gripper_weight: float,
) -> torch.Tensor:
    """The policy stage's loss on a batch of clips (see :func:`d2a_bench.policy.data.sample_clips`).

    ``net`` runs the forward pass (``model`` itself, or ``model`` in DDP); L1 on the
    head's joint targets plus ``gripper_weight`` times BCE on the gripper command.
    """
    rgb, dep, joints, grip, t0, *hand = batch
    out = net(rgb, dep if model.config.uses_depth else None, t0, *hand)
    loss = F.l1_loss(out[..., :GRIPPER], model.targets(joints))
    loss = loss + gripper_weight * F.binary_cross_entropy_with_logits(model.gripper_logit(out), grip)
    if hand:  # wrist_from="crop": the crop is cut at the true hand, whose position is learned too
        loss = loss + F.l1_loss(out[..., HAND], hand[0])
    return loss


def train_policy(
    data_dir: Path | Sequence[Path],
    out: Path,
    variant: str = "rgbd",
    val_dir: Path | None = None,
    train: TrainConfig | None = None,
    policy: PolicyConfig | None = None,
    autoencoder_from: Path | None = None,
    progress: bool = True,
    device: str = "auto",
    max_episodes: int | None = None,
) -> dict[str, Any]:
    """Trains (or resumes training of) a policy checkpoint at ``out``; data-parallel under ``torchrun``.

    Args:
        data_dir: A dataset from ``d2a-bench generate`` (training episodes), or several (of one
            frame count and size), read in that order.
        max_episodes: At most this many episodes of each training dataset (default all).
        out: Checkpoint file; an unfinished one there is resumed, and a finished
            one is trained further when ``train.steps`` exceeds its steps.
        variant: ``rgbd`` or ``rgb``.
        val_dir: A dataset of held-out episodes (never trained on).
        train: Training settings.
        policy: Network settings (``variant`` overrides its variant).
        autoencoder_from: Reuse the autoencoder of this checkpoint and skip stage 1.
        device: ``auto`` (this process's GPU if torch sees one, else the CPU), ``cpu`` or ``cuda``.

    Returns:
        The final log: settings, steps, wall time and validation figures.
    """
    from d2a_bench.checkpoint_io import check_checkpoint_target

    out = check_checkpoint_target(out)
    workers = distributed.start(device)
    try:
        return _train(
            data_dir,
            out,
            variant,
            val_dir,
            train,
            policy,
            autoencoder_from,
            progress,
            workers,
            max_episodes,
        )
    finally:
        distributed.stop(workers)


def _train(
    data_dir: Path | Sequence[Path],  # load_episodes takes one or several
    out: Path,
    variant: str,
    val_dir: Path | None,
    train: TrainConfig | None,
    policy: PolicyConfig | None,
    autoencoder_from: Path | None,
    progress: bool,
    workers: distributed.Workers,
    max_episodes: int | None,
) -> dict[str, Any]:
    train = train or TrainConfig()
    # Uneven splits fail before any work.
    mine_ae, mine = workers.share(train.ae_batch), workers.share(train.batch)
    progress = progress and workers.is_main
    base_cfg = policy or PolicyConfig()
    cfg = PolicyConfig.from_dict({**base_cfg.to_dict(), "variant": variant})
    torch.set_num_threads(train.threads)
    torch.manual_seed(train.seed)
    rng = np.random.default_rng(train.seed)
    depth = DepthConfig(cfg.depth_near_m, cfg.depth_far_m)
    size = cfg.autoencoder.image_size
    data = load_episodes(data_dir, depth, limit=max_episodes, size=size)
    val = load_episodes(Path(val_dir), depth, size=size) if val_dir else None
    # The temporal positions cover the dataset's videos, and whole videos are read in windows of
    # the clips it trains on (MultimodalPolicy.forward_windows).
    frames = max(cfg.max_frames, int(data.rgb.shape[1]))
    cfg = PolicyConfig.from_dict({**cfg.to_dict(), "max_frames": frames, "window": train.clip_frames})
    if set(val.seeds if val else ()) & set(data.seeds):
        raise InvalidArgumentError("the validation dataset shares seeds with the training dataset")

    model = MultimodalPolicy(cfg).to(workers.device)
    flat = data.joints.reshape(-1, 7)
    model.joint_mean.copy_(torch.from_numpy(flat.mean(axis=0)))
    model.joint_std.copy_(torch.from_numpy(flat.std(axis=0) + 1e-3))
    state: dict[str, Any] = {"stage": "autoencoder", "step": 0, "log": [], "wall_s": 0.0}
    ae_opt = torch.optim.AdamW(model.autoencoder.parameters(), lr=train.ae_lr)
    params = [p for n, p in model.named_parameters() if not n.startswith("autoencoder.")]
    opt = torch.optim.AdamW(params, lr=train.lr, weight_decay=train.weight_decay)

    if out.is_file():
        ckpt = load_checkpoint(out)
        # Compared as configs, so that a field added since (at its default) does not count as a change.
        same = (
            ckpt.get("schema") == CHECKPOINT_SCHEMA and PolicyConfig.from_dict(ckpt["policy_config"]) == cfg
        )
        if not same:
            raise InvalidArgumentError(f"{out} was trained with another config; choose a new --out")
        model.load_state_dict(ckpt["model"])
        state = ckpt["state"]
        if "optimizer" in ckpt:
            ae_opt.load_state_dict(ckpt["ae_optimizer"])
            opt.load_state_dict(ckpt["optimizer"])
        else:  # a release copy (export_release drops the optimizers): go on with fresh ones
            state.setdefault("fresh_optimizer_at", []).append(state["step"])
        rng = np.random.default_rng(train.seed + 7919 * (state["step"] + 1))
        torch.manual_seed(train.seed + state["step"])
    elif autoencoder_from is not None:
        other = load_checkpoint(autoencoder_from)
        model.autoencoder.load_state_dict(
            {k[len("autoencoder.") :]: v for k, v in other["model"].items() if k.startswith("autoencoder.")}
        )
        state["stage"] = "policy"
        state["autoencoder_from"] = str(autoencoder_from)
        model.init_encoder()

    def checkpoint() -> None:
        if not workers.is_main:
            return
        save_checkpoint(
            out,
            {
                "schema": CHECKPOINT_SCHEMA,
                "policy_config": cfg.to_dict(),
                "train_config": train.to_dict(),
                "model": model.state_dict(),
                "ae_optimizer": ae_opt.state_dict(),
                "optimizer": opt.state_dict(),
                "state": {**state, "complete": bool(state.get("complete"))},
                "train_seeds": list(data.seeds),
                "val_seeds": list(val.seeds) if val else [],
            },
        )

    if state.get("complete") and state["stage"] == "policy" and state["step"] < train.steps:
        state["complete"] = False  # asked for more steps: extend the finished run
    if state.get("complete"):
        return state
    # The policy trains without autocast, on every CPU (its figures were measured so); the
    # record says so, with the CPU it ran on (d2a_bench.precision).
    record_sitting(state, resolve_precision("float32", workers.device))
    if state["stage"] == "autoencoder":
        model.autoencoder.requires_grad_(True)
        frames = data.rgb.shape[0] * data.rgb.shape[1]

        def frame_batch() -> tuple[torch.Tensor, None]:
            pick = rng.integers(0, frames, train.ae_batch)[mine_ae]
            e, i = pick // data.rgb.shape[1], pick % data.rgb.shape[1]
            rgb = torch.from_numpy(data.rgb[e, i]).permute(0, 3, 1, 2).float() / 255.0
            dep = torch.from_numpy(data.depth[e, i].astype(np.float32))[:, None].expand(-1, 3, -1, -1)
            return torch.cat([rgb, dep]).to(workers.device), None

        schedule = AutoencoderSchedule(
            train.ae_steps, train.ae_lr, train.warmup_steps, train.checkpoint_every
        )
        l1 = fit_autoencoder(
            workers.wrap(model.autoencoder),
            ae_opt,
            frame_batch,
            state,
            schedule,
            checkpoint,
            progress=progress,
            mean=workers.mean,
            extra={"stage": "autoencoder"},
            completes_run=False,  # the policy stage follows
        )
        if l1 is None:  # resumed after its last step: the figure is its last log line's
            l1 = next((e["l1"] for e in reversed(state["log"]) if e.get("stage") == "autoencoder"), None)
        state.update(stage="policy", step=0, autoencoder_l1=l1 if train.ae_steps else None)
        model.autoencoder.requires_grad_(False)
        model.init_encoder()

    net = workers.wrap(model)
    envs: list[Any] = []

    def replay_env() -> Any:
        """The validation episodes' env, made on the first replay (rank 0 only)."""
        if train.val_replays and not envs:
            from d2a_bench.dataset.reader import read_manifest
            from d2a_bench.registration import make_env

            assert val_dir is not None
            envs.append(make_env(read_manifest(Path(val_dir))["env_id"]))
        return envs[0] if envs else None

    def step() -> float:
        rgb, dep, joints, grip, *rest = sample_clips(
            data, train.batch, train.clip_frames, rng, hands=cfg.wrist_from == "crop"
        )
        if train.augment:  # on the whole batch, so the generator advances alike in every process
            rgb, dep, joints, grip = augment_clip(rgb, dep, joints, grip, rng)
        batch = (rgb, dep, joints, grip, *rest)
        loss = policy_loss(net, model, tuple(x[mine].to(workers.device) for x in batch), train.gripper_weight)
        lr = cosine_lr(state["step"], train.steps, train.lr, train.warmup_steps)
        optimizer_step(opt, loss, lr, clip=params)
        return workers.mean(loss.detach())

    run_steps(
        state,
        train.steps,
        step,
        checkpoint,
        desc=f"policy {variant}",
        checkpoint_every=train.checkpoint_every,
        progress=progress,
        validate=(lambda n: evaluate(model, val, train.val_episodes, train.val_replays, replay_env()))
        if val is not None and workers.is_main
        else None,
        val_every=train.val_every,
        extra=lambda: {"stage": "policy"},
    )
    if workers.is_main:
        (out.with_suffix(".log.json")).write_text(json.dumps(state["log"], indent=1))
    workers.barrier()  # nobody leaves the group while rank 0 still validates or writes
    return state


RELEASE_FLOAT32 = ("joint_mean", "joint_std")
"""Tensors a release keeps in float32: float16 would move the joints' de-normalisation by up to
2.4e-4 rad, 5 % of the judge's own error."""


def export_release(checkpoint: Path, release: Path) -> Path:
    """A small copy of a checkpoint for shipping: weights in float16 (but :data:`RELEASE_FLOAT32`),
    configs and logs, no optimizer. Training resumes from it with a fresh optimizer."""
    ckpt = load_checkpoint(checkpoint)
    keep = ("schema", "policy_config", "train_config", "state", "train_seeds", "val_seeds")
    release.parent.mkdir(parents=True, exist_ok=True)
    save_checkpoint(
        release, {**{k: ckpt[k] for k in keep}, "model": half_floats(ckpt["model"], RELEASE_FLOAT32)}
    )
    return release
