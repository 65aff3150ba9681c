"""Model cards for generator checkpoints, written from what the checkpoint recorded."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from d2a_bench.generator.checkpoint import read_checkpoint
from d2a_bench.generator.variants import get_variant
from d2a_bench.policy.card import seed_ranges
from d2a_bench.precision import describe_sittings


def model_card(checkpoint: Path, command: str, extra: dict[str, Any] | None = None) -> str:
    """Markdown: command, data seeds, steps, wall time and the validation figures of the run."""
    ckpt = read_checkpoint(checkpoint)
    state, cfg, train = ckpt["state"], ckpt["generator_config"], ckpt["train_config"]
    params = sum(v.numel() for v in ckpt["model"].values())
    ae_params = sum(v.numel() for v in ckpt["autoencoder"].values())
    ae = state.get("autoencoder", {})
    ae_log = (ae.get("log") or [{}])[-1]
    vals = [e for e in state["log"] if "val_policy_joint_mae_rad" in e]
    lines = [
        f"# Generator checkpoint `{checkpoint.name}` ({get_variant(cfg['variant']).label})",
        "",
        f"- command: `{command}`",
        f"- training episodes: {len(ckpt['train_seeds'])} (seeds {seed_ranges(ckpt['train_seeds'])})",
        f"- validation cases (held out): {len(ckpt['val_seeds'])} (seeds {seed_ranges(ckpt['val_seeds'])})",
        f"- autoencoder: {ae.get('step', '?')} steps (batch {train['ae_batch']} frames, half of them depth, "
        f"object pixels x{1 + train.get('object_weight', 0):g}), "
        f"{cfg['autoencoder'].get('decoder', 'upsample')} decoder, {ae.get('wall_s', 0) / 60:.1f} min"
        + (f" ({ae_log['cpu_s'] / 60:.1f} CPU-min)" if ae_log.get("cpu_s") else "")
        + f", L1 {ae_log.get('l1', float('nan')):.4f}, "
        f"on the object {ae_log.get('object_l1', float('nan')):.4f}"
        + (f"; reused from `{ae['from']}`" if "from" in ae else ""),
        f"- denoiser steps: {state['step']} of {train['steps']} (batch {train['batch']} videos), "
        f"complete: {state.get('complete', False)}",
        f"- denoiser wall time: {state['wall_s'] / 60:.1f} min on 2 CPU cores{_cpu(state)}",
        *(
            [f"- weight average: decay {train['ema_decay']:g}, released in place of the weights"]
            if train.get("ema_decay")
            else []
        ),
        f"- denoiser computed in: {_precision(state, cfg)}",
        *[_restart(r) for r in state.get("restarts", [])],
        f"- parameters: denoiser {params / 1e6:.2f} M, autoencoder {ae_params / 1e6:.2f} M",
        f"- {_backbone(cfg)}, {cfg['sample_steps']} sampler steps",
        f"- objective: x0 prediction, weight min(SNR + 1, {train['min_snr_gamma']:g}), "
        f"{_timesteps(train, cfg)}, x{train.get('change_weight', 1):g} where the target moves"
        + (f", x{1 + train['object_loss_weight']:g} on the object" if train.get("object_loss_weight") else "")
        + (
            f", x{1 + train['grasp_loss_weight']:g} on the frames from {train['grasp_frames_before']} "
            f"before the gripper closes to {train['grasp_frames_after']} after"
            if train.get("grasp_loss_weight")
            else ""
        )
        + f"; noise shared across frames: {cfg.get('noise_sharing', 0):g}",
        "",
        "## Validation during training (held-out cases, sampled)",
        "",
        "| step | CPU time [min] | loss | pixel L1 | trajectory L1 [px] | policy joint MAE, joints 1-6 [rad] "
        "| replay success | sampling [s] |",
        "|---|---|---|---|---|---|---|---|",
        *[
            f"| {e['step']} | {_minutes(e.get('cpu_s'))} | {e['loss']:.4f} | {e['val_pixel_l1']:.4f} "
            f"| {e['val_traj_l1_px']:.2f} | {e['val_policy_joint_mae_rad']:.4f} "
            f"| {_fraction(e.get('val_success'))} | {_seconds(e.get('val_sample_s'))} |"
            for e in vals
        ],
        "",
    ]
    for key, value in (extra or {}).items():
        lines += [f"## {key}", "", str(value), ""]
    return "\n".join(lines)


def _backbone(cfg: dict[str, Any]) -> str:
    if cfg.get("backbone") == "cogvideox":
        c = cfg["cogvideox"]
        folder = c["pretrained"] or "$D2A_COGVIDEOX_WEIGHTS"
        return f"pretrained CogVideoX ({folder}), LoRA rank {c['lora_rank']}"
    u = cfg["unet"]
    return (
        f"video U-Net: widths {'/'.join(map(str, u['widths']))}, {u['blocks']} residual block(s) a level, "
        f"temporal attention at levels {u['temporal_levels']} (reach {u['temporal_reach']} frames), "
        f"spatial and prompt attention at levels {u['attention_levels']}, trained on windows of "
        f"{u['train_window']} frames"
    )


_BOOKKEEPING = {"steps", "val_every", "val_cases", "checkpoint_every", "threads", "dtype"}
"""Training settings a run may change on resuming without changing what it learns."""


def _restart(restart: dict[str, Any]) -> str:
    """A restart from a release: to go on after losing the resumable checkpoint, or a later stage
    that trains on with other settings (what changed, old -> new)."""
    head = (
        f"- restarted at step {restart['step']} from the release `{restart['from']}` ({restart['weights']}, "
        f"{restart['optimizer']} optimizer)"
    )
    changed = restart.get("changed", {})
    learned = [k for k in changed if k not in _BOOKKEEPING]
    if not learned:
        return head + ": its resumable checkpoint was lost"
    shown = learned + [k for k in ("steps",) if k in changed]
    steps = ", ".join(f"{k} {changed[k][0]!r} -> {changed[k][1]!r}" for k in shown)
    return f"{head}, trained on with {steps}"


def _precision(state: dict[str, Any], cfg: dict[str, Any]) -> str:
    """The run's recorded dtypes; for runs made before they were recorded, what its config ordered."""
    if state.get("precision"):
        return describe_sittings(state["precision"])
    ordered = "bfloat16 autocast" if cfg.get("bf16") else "float32"
    return f"{ordered} (its config's order; trained before d2a-bench recorded the dtype and CPU)"


def _timesteps(train: dict[str, Any], cfg: dict[str, Any]) -> str:
    if train.get("sampler_timesteps"):
        return f"trained only at the timesteps of its {cfg['sample_steps']} sampler passes"
    return f"timesteps drawn with density t^{train.get('timestep_bias', 0):g}"


def _cpu(state: dict[str, Any]) -> str:
    """`` (N CPU-min, of which validating M)`` as far as the run recorded them."""
    if not state.get("cpu_s"):
        return ""
    validating = f", of which validating {state['val_cpu_s'] / 60:.1f}" if state.get("val_cpu_s") else ""
    return f" ({state['cpu_s'] / 60:.0f} CPU-min{validating})"


def _minutes(seconds: float | None) -> str:
    return "n/a" if seconds is None else f"{seconds / 60:.0f}"


def _fraction(value: float | None) -> str:
    return "n/a" if value is None else f"{100 * value:.0f} %"


def _seconds(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.1f}"
