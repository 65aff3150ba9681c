"""Model cards for policy checkpoints, written from what the checkpoint recorded."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from d2a_bench.checkpoint_io import load_checkpoint
from d2a_bench.policy.configuration_policy import PolicyConfig
from d2a_bench.precision import describe_sittings


def seed_ranges(seeds: list[int]) -> str:
    """Seeds as runs of consecutive values: "0..299, 500000..500099"."""
    runs: list[list[int]] = []
    for s in sorted(seeds):
        if runs and s == runs[-1][1] + 1:
            runs[-1][1] = s
        else:
            runs.append([s, s])
    return ", ".join(f"{a}..{b}" if a != b else f"{a}" for a, b in runs) or "none"


def _minutes(seconds: float | None, unit: str = " min") -> str:
    return "not recorded" if seconds is None else f"{seconds / 60:.1f}{unit}"


def model_card(checkpoint: Path, command: str, extra: dict[str, Any] | None = None) -> str:
    """Markdown: the training command, data seeds, steps, wall time and validation figures."""
    ckpt = load_checkpoint(checkpoint)
    state, cfg, train = ckpt["state"], ckpt["policy_config"], ckpt["train_config"]
    params = sum(v.numel() for v in ckpt["model"].values())
    vals = [e for e in state["log"] if "joint_mae_rad" in e]
    # A checkpoint from before the windows records no "window": it loads with the default's.
    window = cfg.get("window", PolicyConfig().window)
    lines = [
        f"# Policy checkpoint `{checkpoint.name}` ({cfg['variant']})",
        "",
        f"- command: `{command}`",
        f"- training episodes: {len(ckpt['train_seeds'])} (seeds {seed_ranges(ckpt['train_seeds'])})",
        f"- validation episodes (held out): {len(ckpt['val_seeds'])} "
        f"(seeds {seed_ranges(ckpt['val_seeds'])})",
        f"- autoencoder steps: {train['ae_steps']} (batch {train['ae_batch']} frames of each modality)",
        f"- policy steps: {state['step']} of {train['steps']} (batch {train['batch']} clips of "
        f"{train['clip_frames']} frames), complete: {state.get('complete', False)}",
        f"- network: wrist from `{cfg.get('wrist_from', 'fused')}`, tokens from "
        f"`{cfg.get('tokens_from', 'latent')}`, dim {cfg['dim']}, {cfg['spatial_layers']} spatial + "
        f"{cfg['temporal_layers']} temporal layers; whole videos read "
        + (f"in windows of {window} frames" if window else "in one pass"),
        f"- wall time: {state['wall_s'] / 60:.1f} min with {train.get('threads', 2)} torch thread(s) on a "
        "2-core machine; process CPU time "
        f"{_minutes(state.get('cpu_s'))}"
        + (
            f", of which validating {_minutes(state['val_cpu_s'])} (training alone "
            f"{_minutes(state['cpu_s'] - state['val_cpu_s'])})"
            if state.get("val_cpu_s") is not None and state.get("cpu_s") is not None
            else ""
        ),
        f"- computed in: {describe_sittings(state.get('precision'))}",
        *(
            [f"- resumed from a release copy with a fresh optimizer at step(s) {state['fresh_optimizer_at']}"]
            if state.get("fresh_optimizer_at")
            else []
        ),
        f"- parameters: {params / 1e6:.2f} M",
        "",
        f"## Validation during training (the first {train['val_episodes']} held-out episodes, whole videos"
        # Trained before windowed reading (no "window" recorded): validated in one pass per video.
        + (", read in one pass)" if "window" not in cfg else ")"),
        "",
        "| step | CPU time [min] | joint MAE [rad] | wrist MAE [rad] | gripper accuracy | replayed |",
        "|---|---|---|---|---|---|",
        *[
            f"| {e['step']} | {_minutes(e.get('cpu_s'), '')} | {e['joint_mae_rad']:.4f} | "
            f"{e.get('joint7_mae_rad', float('nan')):.4f} | {e['gripper_acc']:.3f} | "
            + (f"{100 * e['val_success']:.0f} %" if "val_success" in e else "-")
            + " |"
            for e in vals
        ],
        "",
    ]
    for key, value in (extra or {}).items():
        lines += [f"## {key}", "", str(value), ""]
    return "\n".join(lines)
